// FFTW-based Fourier analysis (Moon, Swift & Swinney 2004, Sec. IV A, Fig. 1). Conventions and
// normalisation are documented in fourier.hpp.
#include "analysis/fourier.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <mutex>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace osc::analysis {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// FFTW's planner is not thread-safe (only fftw_execute is); serialise plan creation and
// destruction so that analysis may run on several threads.
std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

// The r2c half spectrum: c[my * nkx + mx] for mx in [0, nx/2], my in [0, ny), FFTW's forward
// sign and no normalisation (samples indexed from 0, i.e. phases relative to x = 0 at the
// first sample; fourier_mode() shifts them to the cell centres).
struct HalfSpectrum {
  int nx = 0, ny = 0, nkx = 0;
  std::vector<std::complex<double>> c;

  // Coefficient of (mx, my) modulo (nx, ny), using F(-k) = conj(F(k)).
  std::complex<double> at(int mx, int my) const {
    mx = ((mx % nx) + nx) % nx;
    my = ((my % ny) + ny) % ny;
    if (mx < nkx) return c[static_cast<std::size_t>(my) * nkx + mx];
    return std::conj(c[static_cast<std::size_t>((ny - my) % ny) * nkx + (nx - mx)]);
  }
};

void check_field(std::span<const double> field, const Grid2D& g) {
  if (g.nx <= 0 || g.ny <= 0 || !(g.dx > 0) || !(g.dy > 0))
    throw std::invalid_argument("analysis: grid needs nx, ny >= 1 and dx, dy > 0");
  if (field.size() != g.size())
    throw std::invalid_argument("analysis: field size does not match its grid");
}

// One FFTW transform on buffers of its own: `nin` In and `nout` Out elements, planned with
// plan_of(in, out) and destroyed under the planner lock (FFTW's planner is not thread-safe),
// fill(in) before and read(out) after the one execution. The buffers are freed on every path.
template <class In, class Out, class PlanOf, class Fill, class Read>
void transform(std::size_t nin, std::size_t nout, PlanOf plan_of, Fill fill, Read read) {
  struct Buffer {
    void* p;
    ~Buffer() { fftw_free(p); }
  };
  const Buffer in{fftw_malloc(sizeof(In) * nin)}, out{fftw_malloc(sizeof(Out) * nout)};
  if (!in.p || !out.p) throw std::bad_alloc();
  In* const x = static_cast<In*>(in.p);
  Out* const y = static_cast<Out*>(out.p);
  fftw_plan plan;
  {
    std::lock_guard lock(fftw_planner_mutex());
    plan = plan_of(x, y);
  }
  fill(x);  // after planning: FFTW_ESTIMATE does not touch the arrays, but plans may
  fftw_execute(plan);
  read(static_cast<const Out*>(y));
  std::lock_guard lock(fftw_planner_mutex());
  fftw_destroy_plan(plan);
}

HalfSpectrum r2c(std::span<const double> field, const Grid2D& g) {
  check_field(field, g);
  HalfSpectrum h;
  h.nx = g.nx;
  h.ny = g.ny;
  h.nkx = g.nx / 2 + 1;
  const std::size_t nout = static_cast<std::size_t>(h.nkx) * static_cast<std::size_t>(g.ny);
  h.c.resize(nout);
  transform<double, fftw_complex>(
      g.size(), nout,
      [&](double* in, fftw_complex* out) {
        return g.ny == 1 ? fftw_plan_dft_r2c_1d(g.nx, in, out, FFTW_ESTIMATE)
                         : fftw_plan_dft_r2c_2d(g.ny, g.nx, in, out, FFTW_ESTIMATE);  // x contiguous
      },
      [&](double* in) { std::copy(field.begin(), field.end(), in); },
      [&](const fftw_complex* out) {
        for (std::size_t i = 0; i < nout; ++i) h.c[i] = {out[i][0], out[i][1]};
      });
  return h;
}

int signed_index(int m, int n) {
  m = ((m % n) + n) % n;
  return m > n / 2 ? m - n : m;
}

bool self_conjugate(int mx, int my, int nx, int ny) {
  mx = ((mx % nx) + nx) % nx;
  my = ((my % ny) + ny) % ny;
  return (mx == 0 || 2 * mx == nx) && (my == 0 || 2 * my == ny);
}

FourierMode make_mode(const HalfSpectrum& h, const Grid2D& g, int mx, int my) {
  FourierMode m;
  m.mx = signed_index(mx, g.nx);
  m.my = signed_index(my, g.ny);
  m.kx = kTwoPi * m.mx / g.Lx();
  m.ky = kTwoPi * m.my / g.Ly();
  m.k = std::hypot(m.kx, m.ky);
  m.wavelength = m.k > 0 ? kTwoPi / m.k : 0.0;
  const double N = static_cast<double>(g.size());
  // Shift the phase origin from the first sample to x = 0 (samples sit at cell centres).
  const std::complex<double> F =
      h.at(mx, my) * std::polar(1.0, -0.5 * (m.kx * g.dx + m.ky * g.dy));
  m.amplitude = (self_conjugate(mx, my, g.nx, g.ny) ? 1.0 : 2.0) * std::abs(F) / N;
  m.phase = std::arg(F);
  return m;
}

double mean_of(const std::vector<double>& v) {
  return v.empty() ? std::numeric_limits<double>::quiet_NaN()
                   : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double stddev_of(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

}  // namespace

FourierMode dominant_mode(std::span<const double> field, const Grid2D& grid) {
  if (grid.size() < 2) throw std::invalid_argument("analysis: dominant_mode needs >= 2 cells");
  const HalfSpectrum h = r2c(field, grid);
  FourierMode best;
  bool have = false;
  for (int my = 0; my < grid.ny; ++my) {
    for (int mx = 0; mx < h.nkx; ++mx) {
      if (mx == 0 && my == 0) continue;
      // In the columns mx = 0 and mx = nx/2, (mx, my) and (mx, ny - my) are the pair +-k.
      const bool edge_column = (mx == 0 || 2 * mx == grid.nx);
      if (edge_column && 2 * my > grid.ny) continue;
      const FourierMode m = make_mode(h, grid, mx, my);
      const double tol = 1e-12 * std::max(best.amplitude, m.amplitude);
      if (!have || m.amplitude > best.amplitude + tol ||
          (std::abs(m.amplitude - best.amplitude) <= tol && m.k < best.k)) {
        best = m;
        have = true;
      }
    }
  }
  return best;
}

FourierMode fourier_mode(std::span<const double> field, const Grid2D& grid, int mx, int my) {
  return make_mode(r2c(field, grid), grid, mx, my);
}

double PowerSpectrum::kx(int mx) const { return kTwoPi * signed_mx(mx) / grid.Lx(); }
double PowerSpectrum::ky(int my) const { return kTwoPi * signed_my(my) / grid.Ly(); }

PowerSpectrum power_spectrum(std::span<const double> field, const Grid2D& grid) {
  const HalfSpectrum h = r2c(field, grid);
  PowerSpectrum p{grid, std::vector<double>(grid.size())};
  const double N = static_cast<double>(grid.size());
  for (int my = 0; my < grid.ny; ++my)
    for (int mx = 0; mx < grid.nx; ++mx) p.power[grid.index(mx, my)] = std::norm(h.at(mx, my)) / (N * N);
  return p;
}

std::vector<double> band_pass(std::span<const double> field, const Grid2D& grid, double k_lo, double k_hi) {
  HalfSpectrum h = r2c(field, grid);
  for (int my = 0; my < grid.ny; ++my)
    for (int mx = 0; mx < h.nkx; ++mx) {
      const double kx = kTwoPi * mx / grid.Lx(), ky = kTwoPi * signed_index(my, grid.ny) / grid.Ly();
      const double k = std::hypot(kx, ky);
      if (!(k >= k_lo && k <= k_hi)) h.c[static_cast<std::size_t>(my) * h.nkx + mx] = 0;
    }
  const std::size_t nin = static_cast<std::size_t>(h.nkx) * static_cast<std::size_t>(grid.ny);
  std::vector<double> b(grid.size());
  const double N = static_cast<double>(grid.size());
  transform<fftw_complex, double>(
      nin, grid.size(),
      [&](fftw_complex* in, double* out) {
        return grid.ny == 1 ? fftw_plan_dft_c2r_1d(grid.nx, in, out, FFTW_ESTIMATE)
                            : fftw_plan_dft_c2r_2d(grid.ny, grid.nx, in, out, FFTW_ESTIMATE);
      },
      [&](fftw_complex* in) {
        for (std::size_t i = 0; i < nin; ++i) in[i][0] = h.c[i].real(), in[i][1] = h.c[i].imag();
      },
      [&](const double* out) {  // c2r: unnormalised (and it destroys its input)
        for (std::size_t i = 0; i < b.size(); ++i) b[i] = out[i] / N;
      });
  return b;
}

double radial_bin_width(const Grid2D& g) {
  double L = 0;
  if (g.nx > 1) L = std::max(L, g.Lx());
  if (g.ny > 1) L = std::max(L, g.Ly());
  if (L == 0) L = g.Lx();
  return kTwoPi / L;
}

RadialSpectrum azimuthal_average(const PowerSpectrum& p) {
  const Grid2D& g = p.grid;
  RadialSpectrum r;
  r.dk = radial_bin_width(g);
  for (int my = 0; my < g.ny; ++my) {
    for (int mx = 0; mx < g.nx; ++mx) {
      const double k = std::hypot(p.kx(mx), p.ky(my));
      const auto b = static_cast<std::size_t>(std::lround(k / r.dk));
      if (b >= r.S.size()) {
        r.S.resize(b + 1, 0.0);
        r.count.resize(b + 1, 0);
      }
      r.S[b] += p.at(mx, my);
      r.count[b] += 1;
    }
  }
  for (std::size_t b = 0; b < r.S.size(); ++b)
    if (r.count[b] > 0) r.S[b] /= r.count[b];
  return r;
}

FourierMode PatternAmplitude::add(std::span<const double> field, const Grid2D& grid) {
  const FourierMode m = dominant_mode(field, grid);
  add(m.amplitude, m.wavelength);
  return m;
}

void PatternAmplitude::add(double amplitude, double wavelength) {
  amplitudes_.push_back(amplitude);
  wavelengths_.push_back(wavelength);
}

double PatternAmplitude::mean() const { return mean_of(amplitudes_); }
double PatternAmplitude::stddev() const { return stddev_of(amplitudes_); }
double PatternAmplitude::mean_wavelength() const { return mean_of(wavelengths_); }
double PatternAmplitude::stddev_wavelength() const { return stddev_of(wavelengths_); }

}  // namespace osc::analysis
