#pragma once
// Kinetic statistics of a snapshot (Moon, Swift & Swinney 2004, Sec. IV C and Sec. V: "the
// ratio of the average rotational kinetic energy per particle to its translational counterpart
// during a cycle was 0.029 and 0.044"; "typically 30 times smaller").
//
// Units: m = 1, sigma = 1, g = 1; energies in m g sigma. The moment of inertia is
// I = K m d^2 / 4 (K = 2/5 for a uniform sphere), so E_rot = sum I |w|^2 / 2.
// Velocities are the lab-frame ones stored in the snapshot.
#include <cstddef>

#include "core/snapshot.hpp"

namespace osc::analysis {

struct KineticEnergies {
  std::size_t n = 0;         // number of grains
  double translational = 0;  // sum |v|^2 / 2
  double rotational = 0;     // sum I |w|^2 / 2
  double potential = 0;      // sum g z, with z the lab height (0 at the plate's mid-position)
  double ratio = 0;          // rotational / translational (0 if translational = 0)
};
KineticEnergies kinetic_energies(const Snapshot& s);

// Cycle (or run) average of the rotational-to-translational ratio as the paper quotes it: the
// ratio of the averages, <E_rot> / <E_trans>, over the snapshots added (not the mean of the
// per-snapshot ratios, which over-weights the nearly motionless instants).
class EnergyRatio {
 public:
  void add(const Snapshot& s);
  void add(const KineticEnergies& e);
  std::size_t count() const { return count_; }
  double mean_translational() const;  // per snapshot
  double mean_rotational() const;
  double ratio() const;  // <E_rot> / <E_trans>; 0 if nothing was added

 private:
  std::size_t count_ = 0;
  double translational_ = 0, rotational_ = 0;
};

}  // namespace osc::analysis
