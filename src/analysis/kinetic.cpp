// Kinetic energies of a snapshot (Moon, Swift & Swinney 2004, Secs. IV C and V). See kinetic.hpp.
#include "analysis/kinetic.hpp"

namespace osc::analysis {

KineticEnergies kinetic_energies(const Snapshot& s) {
  KineticEnergies e;
  e.n = s.r.size();
  const double inertia = s.K * s.diameter * s.diameter / 4.0;  // m = 1
  for (const Vec3& v : s.v) e.translational += 0.5 * norm2(v);
  for (const Vec3& w : s.w) e.rotational += 0.5 * inertia * norm2(w);
  for (const Vec3& r : s.r) e.potential += r.z;  // m g z with m = g = 1
  e.ratio = e.translational > 0 ? e.rotational / e.translational : 0.0;
  return e;
}

void EnergyRatio::add(const Snapshot& s) { add(kinetic_energies(s)); }

void EnergyRatio::add(const KineticEnergies& e) {
  ++count_;
  translational_ += e.translational;
  rotational_ += e.rotational;
}

double EnergyRatio::mean_translational() const {
  return count_ ? translational_ / static_cast<double>(count_) : 0.0;
}
double EnergyRatio::mean_rotational() const {
  return count_ ? rotational_ / static_cast<double>(count_) : 0.0;
}
double EnergyRatio::ratio() const { return translational_ > 0 ? rotational_ / translational_ : 0.0; }

}  // namespace osc::analysis
