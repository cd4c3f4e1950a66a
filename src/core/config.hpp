#pragma once
// The run's description: one plain struct with units and defaults (LevelDB's Options).
// Units throughout oscillon: grain diameter sigma = 1, grain mass m = 1, gravity g = 1, so the
// time unit is sqrt(sigma/g) and velocities are in sqrt(g sigma). z points up.
//
// Physics classes never parse text; io/run_file.cpp fills this struct from TOML.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace osc {

// Normal restitution law, Moon, Swift & Swinney (2004) Eq. (7), or a constant e = e0.
enum class RestitutionLaw { VelocityDependent, Constant };

// Walton's collision model parameters for one kind of contact (paper Sec. III).
struct Material {
  double e0 = 0.7;      // normal coefficient of restitution (Eq. 7), in [0, 1]
  double beta0 = 0.35;  // maximum tangential coefficient of restitution (Eq. 8), in [-1, 1]
  double mu = 0.5;      // Coulomb sliding-friction coefficient (Eq. 8), >= 0
  RestitutionLaw law = RestitutionLaw::VelocityDependent;
  // TC model (Luding & McNamara 1998): a collision of a grain that already collided less than
  // tc ago is elastic and smooth. 0 disables it (the paper's model).  [sqrt(sigma/g)]
  double tc = 0.0;
};

// Sinusoidal drive of the container, z_plate(t) = A sin(phase), phase = 0 at the plate's
// mid-point moving up. Given either as (Gamma, fstar) or as (A, f).
struct DriveSpec {
  bool by_amplitude = false;  // true: A and f are given; false: Gamma and fstar are given
  double Gamma = 3.0;         // A (2 pi f)^2 / g
  double fstar = 0.3;         // f sqrt(H / g)
  double A = 0.0;             // amplitude [sigma]
  double f = 0.0;             // frequency [sqrt(g/sigma)]
};

// The container and the grains.
struct SystemSpec {
  std::int64_t N = 8900;       // number of grains
  double depth = 0.0;          // layer depth at rest H [sigma]; 0 = N (pi/6) / (0.58 Lx Ly)
  double Lx = 200.0;           // box length in x [sigma]
  double Ly = 10.0;            // box length in y [sigma]
  std::uint64_t seed = 1;      // seed of the initial state
  bool walls_x = false;        // rigid sidewalls at x = 0 and x = Lx instead of periodic
  bool walls_y = false;        // rigid sidewalls at y = 0 and y = Ly instead of periodic
  double lid = 0.0;            // lid height above the plate's mid-position [sigma]; 0 = no lid
  double diameter = 1.0;       // grain diameter [sigma]
  double K = 0.4;              // 4 I / (m sigma^2); 2/5 for a uniform sphere
  double gravity = 1.0;        // [g]
  // rms speed of the initial random velocities [sqrt(g sigma)]: a hot gas that settles by the
  // dynamics; a cold lattice would land as one compact slab, a costly first impact.
  double initial_speed = 5.0;
  std::string initial_state;   // path of a saved state (checkpoint) to start from; empty = random
};

// Parameters that a stage may change at its start.
struct Parameters {
  Material grains;                                   // grain-grain
  Material plate;                                    // grain-plate (and lid)
  Material sidewalls{0.7, 0.35, 0.5};                // grain-sidewall
  DriveSpec drive;
};

struct Stage {
  std::string name;
  std::int64_t cycles = 0;  // duration in drive cycles
  Parameters params;        // fully resolved (inherits from the previous stage)
};

// What is written where (outputs are observers fired at drive phases, see sim/observer.hpp).
struct OutputSpec {
  double strobe_phase = 0.0;        // drive phase of strobed frames, in cycles [0, 1)
  std::int64_t strobe_every = 2;    // cycles between strobed frames (2 = the paper's f/2)
  std::int64_t gsd_every = 2;       // cycles between GSD particle snapshots; 0 = none
  std::int64_t checkpoint_every = 10;  // cycles between checkpoints (and at each stage end)
  double progress_seconds = 10.0;   // interval of progress lines when not on a terminal
  double grid = 1.0;                // horizontal grid spacing of column-density fields [sigma]
  double envelope_grid = 0.0;       // columns of the envelope height [sigma]; 0 = auto: 1 sigma
                                    // by the whole Ly for quasi-2D boxes (Ly <= 20), else 2 sigma
  double envelope_dz = 1.0;         // vertical coarse-graining of the envelope's volume fraction [sigma]
  double dz = 0.5;                  // slab thickness of the hydrodynamic fields (Fig. 5) [sigma]
  std::int64_t field_phases = 20;   // drive-phase bins of the hydrodynamic fields per cycle
};

// The settle rule (analysis/settle.hpp): the last stage ends before its `cycles` (then the cap)
// once the pattern label and wavelength of its strobed frames have been stable over `frames`
// consecutive frames. Used by the phase-diagram maps (docs/phase-diagrams.md).
// Which frames the rule looks at: all of them as strobed, or (Best: strobed every cycle) the
// cycles of one parity, the one whose frames show the pattern better. A period-doubled (f/4)
// pattern is at full contrast every other cycle and near its node on the cycles between, where
// it reads flat: a strobe every 2 cycles sees it or not by the parity of the layer's flight.
enum class SettleParity { Strobed, Best };

struct SettleSpec {
  std::int64_t frames = 0;      // consecutive strobed frames of the last stage; 0 = off
  double wavelength_tol = 0.1;  // allowed relative spread of the wavelength over them:
                                // max |lambda_i - median| <= wavelength_tol * median
  SettleParity parity = SettleParity::Strobed;  // Best: `frames` frames of one parity, out of
                                                // the last 2 x frames (strobe_every = 1)
};

struct RunConfig {
  SystemSpec system;
  std::vector<Stage> stages;  // at least one
  OutputSpec output;
  SettleSpec settle;
};

}  // namespace osc
