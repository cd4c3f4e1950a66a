#pragma once
// Hydrodynamic fields of a vibrated layer binned in height and drive phase, and the phase at
// which the layer strikes the plate (Moon, Swift & Swinney 2004, Sec. IV D and Fig. 5,
// following Bougie et al., Phys. Rev. E 66, 051301 (2002)).
//
// Units: sigma = 1, m = 1, g = 1; velocities in sqrt(g sigma), temperature in g sigma (Fig. 5
// plots T_g in units of g sigma / 50: multiply by 50 to compare).
// Phase convention: the snapshot's phase is 0 with the plate at its mid-point moving up and
// plate_z = A sin(phase); Fig. 5 measures time from the plate's LOWEST point, so
//   ft = (phase / (2 pi) + 1/4) mod 1        (ft = 0: plate at z = -A).
// Heights are measured above the plate's lowest position: zeta = z + A.
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/snapshot.hpp"
#include "core/vec3.hpp"

namespace osc::analysis {

// ft in [0, 1) of a drive phase (see above).
double drive_ft(double phase);

// Horizontally averaged volume fraction nu(z) and granular temperature T_g(z) = <|v - u|^2>/3,
// accumulated over many snapshots in n_phase bins of ft over a cycle and bins of height
// zeta = z + A of width dz (bin k: zeta in [k dz, (k+1) dz); zeta >= z_max is not binned and
// counted as dropped; zeta < 0 from round-off goes to bin 0).
//   nu[p][k] = (sum over the bin's samples of pi d^3 / 6) / (sum over phase-p snapshots of
//              Lx Ly dz), i.e. the time-averaged volume fraction of the slab;
//   u[p][k]  = mean velocity of all samples in the bin (all snapshots together);
//   T[p][k]  = sum_samples |v - u[p][k]|^2 / (3 n[p][k]) = (sum |v|^2 - n |u|^2) / (3 n),
//              accumulated with Welford's update so that a large drift costs no precision.
//              (The 1/n normalisation has a relative bias -1/n; bins with n = 0 give T = 0.)
// Bin edges: ft bin p covers [p, p+1) / n_phase; the z range grows with the highest grain seen.
class HydroProfiles {
 public:
  // dz [sigma] > 0, n_phase >= 1, z_max [sigma] > 0 (a guard against runaway grains).
  explicit HydroProfiles(double dz = 0.5, int n_phase = 20, double z_max = 200.0);

  void add(const Snapshot& s);

  int n_phase() const { return n_phase_; }
  int n_z() const { return n_z_; }
  double dz() const { return dz_; }
  double ft_centre(int p) const { return (p + 0.5) / n_phase_; }
  double z_centre(int k) const { return (k + 0.5) * dz_; }  // above the plate's lowest point
  int phase_bin(double ft) const;

  std::vector<std::vector<double>> nu() const;                // [phase][z]
  std::vector<std::vector<double>> T() const;                 // [phase][z], [g sigma]
  std::vector<std::vector<Vec3>> u() const;                   // [phase][z], [sqrt(g sigma)]
  std::vector<std::vector<std::int64_t>> counts() const;      // samples per bin
  const std::vector<std::int64_t>& snapshots() const { return snapshots_; }  // per phase bin
  std::int64_t dropped() const { return dropped_; }

  // The accumulated sums as bytes and back (checkpoints); restore() requires the same dz,
  // n_phase and z_max.
  std::string save() const;
  void restore(std::string_view bytes);

 private:
  struct Bin {
    std::int64_t n = 0;
    double volume = 0;  // sum of grain volumes
    Vec3 mean;          // running mean velocity
    double m2 = 0;      // running sum of |v - mean|^2
  };
  Bin& bin(int p, int k) { return bins_[static_cast<std::size_t>(p) * n_z_ + k]; }
  const Bin& bin(int p, int k) const { return bins_[static_cast<std::size_t>(p) * n_z_ + k]; }
  void grow(int n_z);

  double dz_, z_max_;
  int n_phase_, n_z_ = 0;
  std::vector<Bin> bins_;            // [p * n_z + k]
  std::vector<double> area_;         // sum of Lx Ly over the snapshots of each phase bin
  std::vector<std::int64_t> snapshots_;
  std::int64_t dropped_ = 0;
};

// The phase at which the layer strikes the plate (Fig. 5: "begins to happen at ft ~ 0.15
// (0.23) for the frictionless (frictional) particles"), from a time series of samples
// (ft_i, c_i) with c_i the number of grain-plate collisions counted at / since sample i.
// Rule:
//   1. rate[p] = mean of c_i over the samples with ft_i in bin p of n_phase equal bins over
//      [0, 1) (so uneven sampling does not bias it); empty bins are filled by linear, cyclic
//      interpolation between the nearest non-empty bins;
//   2. threshold = fraction * max_p rate[p];
//   3. the flight is the longest cyclic run of bins with rate < threshold (ties: the first
//      found scanning from bin 0);
//   4. the impact bin is the first bin after the flight (its rate >= threshold), and ft is the
//      upward crossing of the threshold interpolated linearly between the centres of the last
//      flight bin and the impact bin, in [0, 1).
// found = false (ft = NaN) when there are no collisions or no bin is below the threshold (the
// layer never leaves the plate).
struct ImpactPhase {
  bool found = false;
  double ft = std::numeric_limits<double>::quiet_NaN();  // impact phase in [0, 1); NaN if none
  int bin = -1;           // impact bin
  double threshold = 0;   // fraction * maximum rate
  std::vector<double> rate;  // mean collisions per sample, per ft bin
};
ImpactPhase impact_phase(std::span<const double> ft, std::span<const double> collisions,
                         int n_phase = 50, double fraction = 0.5);
// The same rule applied to an already binned rate over a cycle (bin p = ft in [p, p+1)/n).
ImpactPhase impact_phase_from_rate(std::span<const double> rate, double fraction = 0.5);

}  // namespace osc::analysis
