// Phase- and height-binned hydrodynamic fields and the impact phase (Moon, Swift & Swinney
// 2004, Sec. IV D, Fig. 5). Definitions in hydro.hpp.
#include "analysis/hydro.hpp"

#include <cstring>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace osc::analysis {

double drive_ft(double phase) {
  double ft = std::fmod(phase / (2.0 * std::numbers::pi) + 0.25, 1.0);
  if (ft < 0) ft += 1.0;
  if (ft >= 1.0) ft = 0.0;  // round-off
  return ft;
}

HydroProfiles::HydroProfiles(double dz, int n_phase, double z_max)
    : dz_(dz), z_max_(z_max), n_phase_(n_phase) {
  if (!(dz > 0) || n_phase < 1 || !(z_max > 0))
    throw std::invalid_argument("HydroProfiles: needs dz > 0, n_phase >= 1 and z_max > 0");
  area_.assign(n_phase_, 0.0);
  snapshots_.assign(n_phase_, 0);
}

namespace {
template <class T>
void put(std::string& b, const T& v) { b.append(reinterpret_cast<const char*>(&v), sizeof(T)); }
template <class T>
T take(std::string_view& b) {
  if (b.size() < sizeof(T)) throw std::invalid_argument("HydroProfiles: truncated saved state");
  T v;
  std::memcpy(&v, b.data(), sizeof(T));
  b.remove_prefix(sizeof(T));
  return v;
}
}  // namespace

std::string HydroProfiles::save() const {
  std::string b;
  put(b, dz_); put(b, z_max_); put(b, n_phase_); put(b, n_z_); put(b, dropped_);
  for (const Bin& x : bins_) { put(b, x.n); put(b, x.volume); put(b, x.mean); put(b, x.m2); }
  for (double a : area_) put(b, a);
  for (std::int64_t n : snapshots_) put(b, n);
  return b;
}

void HydroProfiles::restore(std::string_view b) {
  const auto dz = take<double>(b), z_max = take<double>(b);
  const auto n_phase = take<int>(b), n_z = take<int>(b);
  if (dz != dz_ || z_max != z_max_ || n_phase != n_phase_)
    throw std::invalid_argument("HydroProfiles: saved state has a different binning");
  dropped_ = take<std::int64_t>(b);
  n_z_ = n_z;
  bins_.assign(static_cast<std::size_t>(n_phase_) * n_z_, Bin{});
  for (Bin& x : bins_) {
    x.n = take<std::int64_t>(b); x.volume = take<double>(b); x.mean = take<Vec3>(b); x.m2 = take<double>(b);
  }
  for (double& a : area_) a = take<double>(b);
  for (std::int64_t& n : snapshots_) n = take<std::int64_t>(b);
}

int HydroProfiles::phase_bin(double ft) const {
  return std::clamp(static_cast<int>(std::floor(ft * n_phase_)), 0, n_phase_ - 1);
}

void HydroProfiles::grow(int n_z) {
  if (n_z <= n_z_) return;
  std::vector<Bin> bins(static_cast<std::size_t>(n_phase_) * n_z);
  for (int p = 0; p < n_phase_; ++p)
    for (int k = 0; k < n_z_; ++k) bins[static_cast<std::size_t>(p) * n_z + k] = bin(p, k);
  bins_ = std::move(bins);
  n_z_ = n_z;
}

void HydroProfiles::add(const Snapshot& s) {
  if (s.v.size() != s.r.size())
    throw std::invalid_argument("HydroProfiles: snapshot has different numbers of r and v");
  const int p = phase_bin(drive_ft(s.phase));
  area_[p] += s.Lx * s.Ly;
  snapshots_[p] += 1;
  const double grain_volume = std::numbers::pi * s.diameter * s.diameter * s.diameter / 6.0;
  // Size the z range first so that bins are not reallocated inside the loop.
  double top = 0;
  for (const Vec3& r : s.r) {
    const double zeta = r.z + s.amplitude;
    if (zeta < z_max_) top = std::max(top, zeta);
  }
  grow(static_cast<int>(std::floor(top / dz_)) + 1);
  for (std::size_t i = 0; i < s.r.size(); ++i) {
    const double zeta = s.r[i].z + s.amplitude;
    if (!(zeta < z_max_)) {
      ++dropped_;
      continue;
    }
    const int k = std::clamp(static_cast<int>(std::floor(zeta / dz_)), 0, n_z_ - 1);
    Bin& b = bin(p, k);
    const Vec3& v = s.v[i];
    b.n += 1;
    b.volume += grain_volume;
    const Vec3 delta = v - b.mean;
    b.mean += delta * (1.0 / static_cast<double>(b.n));
    b.m2 += dot(delta, v - b.mean);
  }
}

std::vector<std::vector<double>> HydroProfiles::nu() const {
  std::vector<std::vector<double>> out(n_phase_, std::vector<double>(n_z_, 0.0));
  for (int p = 0; p < n_phase_; ++p) {
    if (area_[p] <= 0) continue;
    for (int k = 0; k < n_z_; ++k) out[p][k] = bin(p, k).volume / (area_[p] * dz_);
  }
  return out;
}

std::vector<std::vector<double>> HydroProfiles::T() const {
  std::vector<std::vector<double>> out(n_phase_, std::vector<double>(n_z_, 0.0));
  for (int p = 0; p < n_phase_; ++p)
    for (int k = 0; k < n_z_; ++k) {
      const Bin& b = bin(p, k);
      if (b.n > 0) out[p][k] = b.m2 / (3.0 * static_cast<double>(b.n));
    }
  return out;
}

std::vector<std::vector<Vec3>> HydroProfiles::u() const {
  std::vector<std::vector<Vec3>> out(n_phase_, std::vector<Vec3>(n_z_));
  for (int p = 0; p < n_phase_; ++p)
    for (int k = 0; k < n_z_; ++k) out[p][k] = bin(p, k).mean;
  return out;
}

std::vector<std::vector<std::int64_t>> HydroProfiles::counts() const {
  std::vector<std::vector<std::int64_t>> out(n_phase_, std::vector<std::int64_t>(n_z_, 0));
  for (int p = 0; p < n_phase_; ++p)
    for (int k = 0; k < n_z_; ++k) out[p][k] = bin(p, k).n;
  return out;
}

ImpactPhase impact_phase(std::span<const double> ft, std::span<const double> collisions,
                         int n_phase, double fraction) {
  if (ft.size() != collisions.size())
    throw std::invalid_argument("impact_phase: ft and collisions differ in length");
  if (n_phase < 2) throw std::invalid_argument("impact_phase: needs n_phase >= 2");
  std::vector<double> sum(n_phase, 0.0);
  std::vector<int> n(n_phase, 0);
  for (std::size_t i = 0; i < ft.size(); ++i) {
    double f = std::fmod(ft[i], 1.0);
    if (f < 0) f += 1.0;
    const int p = std::clamp(static_cast<int>(std::floor(f * n_phase)), 0, n_phase - 1);
    sum[p] += collisions[i];
    n[p] += 1;
  }
  std::vector<double> rate(n_phase, 0.0);
  std::vector<int> filled;
  for (int p = 0; p < n_phase; ++p)
    if (n[p] > 0) {
      rate[p] = sum[p] / n[p];
      filled.push_back(p);
    }
  if (filled.empty()) return impact_phase_from_rate(rate, fraction);
  // Fill empty bins by cyclic linear interpolation between the nearest filled bins.
  for (std::size_t j = 0; j < filled.size(); ++j) {
    const int a = filled[j];
    const int b = filled[(j + 1) % filled.size()];
    const int gap = ((b - a) % n_phase + n_phase) % n_phase;
    const int len = gap == 0 ? n_phase : gap;  // a single filled bin spans the whole cycle
    for (int s = 1; s < len; ++s) {
      const double w = static_cast<double>(s) / len;
      rate[(a + s) % n_phase] = (1 - w) * rate[a] + w * rate[b];
    }
  }
  return impact_phase_from_rate(rate, fraction);
}

ImpactPhase impact_phase_from_rate(std::span<const double> rate, double fraction) {
  if (!(fraction > 0 && fraction <= 1))
    throw std::invalid_argument("impact_phase: fraction must lie in (0, 1]");
  ImpactPhase out;
  out.rate.assign(rate.begin(), rate.end());
  const int n = static_cast<int>(rate.size());
  if (n == 0) return out;
  const double rmax = *std::max_element(rate.begin(), rate.end());
  if (!(rmax > 0)) return out;
  out.threshold = fraction * rmax;
  auto below = [&](int p) { return rate[((p % n) + n) % n] < out.threshold; };
  // Longest cyclic run of bins below the threshold; runs are started only at a bin whose
  // predecessor is not below (there is one: the maximum's bin is not below).
  int best_start = -1, best_len = 0;
  for (int p = 0; p < n; ++p) {
    if (!below(p) || below(p - 1)) continue;
    int len = 0;
    while (len < n && below(p + len)) ++len;
    if (len > best_len) {
      best_len = len;
      best_start = p;
    }
  }
  if (best_start < 0) return out;  // never below: the layer does not take off
  const int last = (best_start + best_len - 1) % n;
  const int hit = (last + 1) % n;
  const double r0 = rate[last], r1 = rate[hit];
  const double t = (out.threshold - r0) / (r1 - r0);  // r1 >= threshold > r0
  double ft = (last + 0.5 + t) / n;
  ft -= std::floor(ft);
  out.found = true;
  out.bin = hit;
  out.ft = ft;
  return out;
}

}  // namespace osc::analysis
