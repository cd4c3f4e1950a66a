#pragma once
// Run files: the TOML description of a run, read into osc::RunConfig (core/config.hpp, which
// holds the defaults and units), and the resolved configuration written back as TOML or JSON.
//
// ==== The run-file format ======================================================================
//
// Units as in core/config.hpp: grain diameter sigma = 1, grain mass = 1, gravity g = 1.
// Every key is optional unless marked "required"; an omitted key keeps its RunConfig default.
// Every key and value is checked before anything runs; unknown keys are refused at every level.
// Where a float is expected an integer is accepted (Lx = 200); an integer key refuses a float.
//
//   [system]
//   N = 8900              integer in [1, 1e8]    number of grains
//   depth = 0.0           float >= 0             layer depth at rest H [sigma];
//                                                0 = derived, H = N (pi/6) / (0.58 Lx Ly)
//   Lx = 200.0            float > 0              box length in x; >= 3 when x is periodic
//   Ly = 10.0             float > 0              box length in y; >= 3 when y is periodic
//   seed = 1              integer >= 0           seed of the random initial state
//   walls = "none"        "none" | "x" | "y" | "xy"   rigid sidewalls (else periodic)
//   lid = 0.0             float >= 0             lid height above the plate; 0 = no lid
//   diameter = 1.0        float > 0              grain diameter
//   K = 0.4               float in [0.001, 1]    4 I / (m sigma^2)
//   gravity = 1.0         float in [1e-6, 1e6]
//   initial_speed = 5.0   float >= 0             rms speed of the random initial velocities
//   initial_state = ""    string                 checkpoint to start from; "" = random
//
//   N or depth: if depth > 0 is given and N is not, N = round(depth 0.58 Lx Ly / (pi/6));
//   if both are given both are kept (depth is then the H of f*).
//
//   [grains]  grain-grain collisions     } same keys, Walton's model (paper Sec. III):
//   [plate]   grain-plate (and lid)      }   e0 = 0.7      float in [0, 1]    (Eq. 7)
//   [sidewalls] grain-sidewall           }   beta0 = 0.35  float in [-1, 1]   (Eq. 8)
//                                            mu = 0.5      float >= 0         (Eq. 8)
//                                            law = "velocity" | "constant"  Eq. (7) or e = e0
//                                            tc = 0.0      float >= 0         TC model; 0 = off
//
//   [drive]   either  Gamma = 3.0 (> 0) and fstar = 0.3 (> 0)   Gamma = A (2 pi f)^2 / g,
//                                                               fstar = f sqrt(H / g)
//             or      A (>= 0) and f (> 0)                      amplitude [sigma], frequency
//             Keys of the two forms cannot be mixed in one table (an error names both keys).
//             Within the current form a missing key keeps its value (defaults: Gamma 3, fstar
//             0.3); switching to the other form needs both of its keys. Gamma < 1 (computed
//             as A (2 pi f)^2 / gravity in the (A, f) form) is legal but gives a warning.
//
//   [output]
//   strobe_phase = 0.0    float in [0, 1)        drive phase of strobed frames [cycles]
//   strobe_every = 2      integer >= 1           cycles between strobed frames
//   gsd_every = 2         integer >= 0           cycles between particle snapshots; 0 = none
//   checkpoint_every = 10 integer >= 1
//   progress_seconds = 10.0  float > 0
//   grid = 1.0            float > 0              horizontal grid of the height fields [sigma]
//   envelope_grid = 0     float >= 0             envelope-height columns [sigma]; 0 = auto
//                                                (1 x Ly for quasi-2D boxes, Ly <= 20; else 2)
//   envelope_dz = 1.0     float > 0              vertical coarse-graining of the envelope [sigma]
//   dz = 0.5              float > 0              slab thickness of the hydrodynamic fields [sigma]
//   field_phases = 20     integer >= 1           drive-phase bins per cycle
//
//   [settle]              the settle rule (analysis/settle.hpp; the phase-diagram maps): the
//                         last stage ends early, its `cycles` being the cap, once its strobed
//                         frames have kept one pattern label and wavelength over `frames` frames
//   frames = 0            integer >= 0           consecutive strobed frames of the last stage;
//                                                0 = off (the last stage runs all its cycles).
//                                                At most the frames the last stage holds
//   wavelength_tol = 0.1  float in (0, 1]        allowed spread of the pattern wavelength over
//                                                those frames, relative to their median
//
// Limits. Besides each key's range above (where the tables in run_file.cpp give a maximum, e.g.
// N <= 1e8, K >= 1e-3, gravity in [1e-6, 1e6], Gamma <= 1000, mu <= 1000, field_phases <= 1000,
// cycles and every *_every <= 1e9), a run file is refused, naming the key and the range, when the
// keys together ask for more than the engine can do (osc::io::limits holds the numbers):
//   Lx / diameter, Ly / diameter   in [3, 1e6] when periodic, [1, 1e6] with sidewalls (the cell
//                                  grid's 27-cell neighbourhood; positions in double precision)
//   (Lx / diameter) (Ly / diameter) <= 1e8     cells of one layer of the cell grid
//   lid                            0 or <= 1e6 diameters; the grains must fit between plate and
//                                  lid at t = 0 (plate at its mid-point): at most the sites of a
//                                  simple-cubic lattice of spacing 1.05 diameters in that gap
//   initial_speed                  <= 1e3 sqrt(gravity diameter)
//   every stage's drive            f <= 1e3 sqrt(gravity / diameter), A <= 1e4 diameters and
//                                  A 2 pi f <= 1e3 sqrt(gravity diameter) (the plate solver's
//                                  certified steps; from (Gamma, fstar) through H and gravity)
//   the stages' cycles together    <= 1e9
//   output.grid, envelope_grid     2 to 1e6 columns of the box (round(Lx / grid) round(Ly / grid))
//   output.dz                      field_phases x ceil(200 sigma / dz) <= 1e6 bins (the
//                                  hydrodynamic profiles reach 200 sigma above the plate)
//   output.envelope_dz             envelope columns x 200 sigma / envelope_dz <= 1e7 bins
// Stage names (ramp-expanded ones included) must be unique: each names its hydro/<name> group.
//
// Stages. A run is a sequence of stages, given EITHER as [[stage]] tables OR (exactly one of
// the two, else an error) as a top-level `cycles = <integer >= 1>`, which makes one stage
// named "run" with the top-level parameters.
//
//   [[stage]]             executed in the order written
//   name = "stage-k"      string, not empty      default "stage-<k>", k = 1, 2, ... in the file
//   cycles = 60           integer >= 1, required duration in drive cycles
//   [stage.grains] [stage.plate] [stage.sidewalls] [stage.drive]
//                         same keys as the top-level sections; they change the parameters at
//                         the stage's start. A stage inherits every parameter from the stage
//                         before it; the first stage inherits the top-level sections.
//   ramp = { key = "drive.Gamma", from = 3.5, to = 2.1, step = -0.1 }      (or [stage.ramp])
//                         expands the stage into consecutive stages of `cycles` cycles each, one
//                         per value from, from + step, ... up to `to` (never past it; a value
//                         within 1e-9 step of `to` counts), named "<name>-<value>" (the value
//                         written with as many decimals as from and step need: "down-3.0").
//                         key: any float key of [grains], [plate], [sidewalls] or [drive], as
//                         "section.key"; the stage must not also set that key itself. step must
//                         not be 0 and must point from `from` towards `to` (from = to gives one
//                         stage); every value is checked against the key's range; at most 10000
//                         stages. Values are snapped to 1e-6 step so that 3.5 - 3 x 0.1 is 3.2.
//
//   The paper's Fig. 1 (frictional branch), decreasing then increasing Gamma at f* = 0.3:
//     [drive]
//     fstar = 0.3
//     [[stage]]
//     name = "down"
//     cycles = 50
//     ramp = { key = "drive.Gamma", from = 3.5, to = 2.1, step = -0.1 }
//     [[stage]]
//     name = "up"
//     cycles = 50
//     ramp = { key = "drive.Gamma", from = 2.1, to = 3.5, step = 0.1 }
//
// Overrides (`--set key=value` on the command line) are applied to the TOML document before it
// is interpreted, so they are checked exactly like keys of the file:
//   system.N=4000   grains.mu=0   drive.Gamma=2.5   output.gsd_every=0   cycles=200
//   stage.2.plate.mu=0   stage.1.cycles=80   stage.1.ramp.to=2.5
// `stage.<k>.` addresses the k-th [[stage]] table of the file, k = 1, 2, ... (before ramps are
// expanded); k must exist. A missing table on the way is created (grains.mu=0 works without a
// [grains] section). The value is read as a TOML value (2.5, 4000, true, "text", {..}, [..]);
// anything that is not a TOML value is taken as a string (walls=xy, law=constant).
// A stage key that restates the value the stage inherits (stage 1: the top-level value; the
// demo's stage writes out every default) is no change: it does not pin the value, so an override
// of the top-level key reaches that stage (`--set drive.Gamma=2.5` on the demo runs at 2.5).
// Which keys restate is decided on the file as written, before the overrides. A top-level
// parameter that the first stage really changes (to another value, by a ramp, or by switching the
// drive's form) has no effect; such an override gives a warning.
//
// Errors throw ConfigError. Its message starts with where the value came from ("<source>:<line>"
// or "--set <override>"), then names the key by its full dotted path (stage keys as
// "stage.<k>.<section>.<key>", the same path --set uses), and says what is allowed:
//   run.toml:4: grains.e0 = 1.3 is out of range: allowed [0, 1]
//   run.toml:5: unknown key 'grains.e00' in [grains] (allowed: e0, beta0, mu, law, tc)
//   --set system.N=abc: system.N must be an integer, got string
// ================================================================================================
#include <stdexcept>
#include <string>
#include <vector>

#include "core/config.hpp"

namespace osc::io {

// What a run can do (see "Limits" in the format description above). Lengths are in grain
// diameters d, speeds in sqrt(g d), frequencies in sqrt(g / d).
namespace limits {
inline constexpr double kMaxGrains = 1e8;           // 32-bit grain ids; about 300 bytes a grain
inline constexpr double kMaxSide = 1e6;             // Lx / d, Ly / d
inline constexpr double kMaxColumns = 1e8;          // (Lx / d) (Ly / d): cells of one layer
inline constexpr double kMinK = 1e-3;               // spin kicks of Eqs. (5)-(6) scale as 1 / K
inline constexpr double kMinGravity = 1e-6, kMaxGravity = 1e6;
inline constexpr double kMaxSpeed = 1e3;            // initial_speed and the plate's speed A w
inline constexpr double kMaxAmplitude = 1e4;        // A / d
inline constexpr double kMaxFrequency = 1e3;        // f
inline constexpr double kMaxGamma = 1e3;
inline constexpr double kMaxMu = 1e3;               // any mu above ~10 already always sticks
inline constexpr double kMaxLid = 1e6;              // lid / d
inline constexpr double kMaxCycles = 1e9;           // per stage, in all, and every *_every
inline constexpr double kMaxFieldPhases = 1000;
inline constexpr double kMaxGridCells = 1e6;        // columns of the height fields (per frame)
inline constexpr double kHydroHeight = 200.0;       // height of the hydrodynamic profiles [sigma]
inline constexpr double kMaxHydroBins = 1e6;        // field_phases x (200 sigma / dz)
inline constexpr double kMaxEnvelopeBins = 1e7;     // envelope columns x (layer height / envelope_dz)
}  // namespace limits

// A run file (or an override) that cannot be accepted. key() is the dotted path of the offending
// key when there is one ("grains.e0", "stage.2.drive.Gamma"), else empty.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& message, std::string key = {})
      : std::runtime_error(message), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

// How parse_run_file reads its text (the defaults read a plain run file).
struct RunFileOptions {
  // "" = the whole document is the run. Else the run is this table of the document (a sweep
  // file's [base]: [base.system], [[base.stage]], ...), checked exactly like a run file (key
  // paths in messages are relative to the table, lines are the document's); the document's
  // other keys are not looked at. A missing table is a ConfigError.
  std::string table;
  // How an override is named in messages and warnings: "<label> <key=value>: ...".
  std::string override_label = "--set";
};

// Reads a run file from its text. `overrides` are "key=value" strings (see above), applied in
// order before interpretation. `source_name` is used in messages. Warnings (legal but
// suspicious settings, e.g. Gamma < 1, or an override that has no effect) are appended to
// *warnings when it is given. Throws ConfigError.
RunConfig parse_run_file(const std::string& toml_text, const std::vector<std::string>& overrides = {},
                         const std::string& source_name = "run file",
                         std::vector<std::string>* warnings = nullptr, const RunFileOptions& options = {});

// Reads the run file at `path` (a missing or unreadable file is a ConfigError naming the path).
RunConfig load_run_file(const std::string& path, const std::vector<std::string>& overrides = {},
                        std::vector<std::string>* warnings = nullptr);

// A change of parameters during a run (the Python module's Simulation.change): `changes` are
// "key=value" strings of the keys of [grains], [plate], [sidewalls] and [drive] ("drive.Gamma=2.5",
// "plate.mu=0"), read and checked exactly like a stage's tables and applied to `current` by the
// stages' rules of inheritance (the two drive forms are not mixed; switching form needs both of
// its keys). Messages name the change as "<label> <key=value>" and the key by its dotted path;
// any other key is refused. Throws ConfigError.
Parameters change_parameters(const Parameters& current, const std::vector<std::string>& changes,
                             const std::string& label = "change");

// The built-in demo: the paper's quasi-2D frictional layer (Sec. II, Fig. 2 before t = 0):
// 8900 grains in a 200 x 10 box, periodic in x and y, e0 = 0.7, beta0 = 0.35, mu = 0.5 for
// grains and plate, Gamma = 3.0, f* = 0.3, one stage "pattern" of 60 cycles; strobed frames
// every cycle (output.strobe_every = 1), so that the f/2 response shows.
RunConfig demo_config();

// The resolved configuration as a run file: [system], [output], [settle] (only when
// settle.frames > 0) and every stage written out as a
// [[stage]] with all four parameter tables; the drive is written in its active form only
// ((Gamma, fstar) or (A, f)). For every config that parse_run_file returns,
// parse_run_file(to_toml(c)) reproduces c exactly (floats are written in shortest round-trip
// form). Throws ConfigError if a value cannot be written (a seed above 2^63 - 1).
std::string to_toml(const RunConfig& config);

// TOML literals: a basic string with its escapes, and a float that reads back as exactly the
// same double (shortest round-trip form; nan, inf).
std::string toml_quote(const std::string& s);
std::string toml_float(double x);

// The same document as JSON: {"system": {...}, "output": {...}, "stage": [{"name", "cycles",
// "grains", "plate", "sidewalls", "drive"}, ...]}, keys as in the run file.
std::string to_json(const RunConfig& config);

}  // namespace osc::io
