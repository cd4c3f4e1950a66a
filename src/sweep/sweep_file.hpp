#pragma once
// Sweep files: a base run plus axes, expanded into one run per point (`oscillon sweep`).
//
// ==== The sweep-file format ======================================================================
//
//   [base.system]          the base run: exactly the sections and keys of a run file
//   N = 60000              (io/run_file.hpp), each under "base": [base.system], [base.grains],
//   [base.drive]           [base.plate], [base.sidewalls], [base.drive], [base.output],
//   fstar = 0.3            [[base.stage]] (with [base.stage.drive] etc.), or base.cycles
//   [[base.stage]]
//   cycles = 40
//
//   [axes]
//   "drive.Gamma" = "2.0:0.5:7.0"     a range "start:step:stop": start, start + step, ... up to
//                                     stop (never past it; a value within 1e-9 step of stop
//                                     counts), snapped to 1e-6 step like a ramp (2.0 + 3 x 0.1 is
//                                     2.3); start, step and stop all integers -> integer values
//                                     ("system.seed" = "1:1:8"); step must not be 0 and must point
//                                     from start to stop (start = stop gives one value)
//   "drive.fstar" = [0.2, 0.3, 0.4]   a list of values: integers, floats, strings, booleans
//   grains.mu = [0, 0.5]              an unquoted dotted key means the same as "grains.mu"
//
// An axis key is any key that `--set` accepts (drive.Gamma, grains.mu, system.seed, cycles,
// stage.2.plate.mu, stage.1.ramp.to, ...): a point is the base run with one override
// `key=value` per axis, applied and checked exactly as `oscillon run --set` would.
//
// The points are the Cartesian product of the axes in the order they are written, the first
// axis varying slowest; they are numbered 0, 1, ... and named by the number written with
// max(4, digits) digits ("0000", "0001", ...). Every point inherits the base's system.seed, so
// all points start from the same random state unless system.seed is an axis.
//
// Refused with a ConfigError (exit status 2) before anything runs, the message naming the file,
// the line and the axis: no [base] or no [axes] table, another top-level key, an [axes] table
// without axes, an axis given twice; an axis whose key is not a run key or whose value is out of
// range (the run-file message, e.g. "sweep.toml:9: axis drive.Gama=2: unknown key 'drive.Gama'
// in [drive] (allowed: Gamma, fstar, A, f)"); an empty list [] or an empty range ("3:0.5:2"), a
// step of 0, text that is not a range; an axis that has no effect (stage 1 of the base sets the
// key itself); two points that are the same run; more than 100000 points.
// ================================================================================================
#include <cstddef>
#include <string>
#include <vector>

#include "core/config.hpp"

namespace osc::sweep {

inline constexpr std::size_t kMaxPoints = 100000;

struct Axis {
  std::string key;                  // dotted run key: "drive.Gamma", "stage.2.plate.mu"
  std::string spec;                 // as written: "\"2.0:0.5:7.0\"" or "[0.2, 0.3]"
  int line = 0;                     // in the sweep file (0: unknown)
  std::vector<std::string> values;  // each as a TOML value: "2.5", "3.0", "\"xy\"", "true"
  std::vector<std::string> labels;  // each as shown in tables: "2.5", "3", "xy", "true"
  bool numeric = true;              // every value is an integer or a float
  std::vector<double> numbers;      // the values as numbers (NaN where not numeric)
};

struct Point {
  std::size_t index = 0;
  std::string name;                      // "0007"
  std::vector<std::size_t> value_index;  // per axis: which of its values
  std::vector<std::string> overrides;    // "drive.Gamma=2.5", one per axis
  RunConfig config;                      // the resolved run
  std::string config_toml;               // io::to_toml(config): what its config.toml holds
};

struct Sweep {
  std::string source;                 // file name, for messages
  std::string text;                   // the sweep file's text
  std::vector<Axis> axes;
  std::vector<Point> points;
  std::vector<std::string> warnings;  // legal but suspicious settings (each once)

  // "drive.Gamma=2.5 drive.fstar=0.3": the point's axis values.
  std::string describe(std::size_t point) const;
};

// The range "start:step:stop" (see above) as TOML values and labels. Throws ConfigError whose
// message starts with `where` ("sweep.toml:9: axis \"drive.Gamma\" = \"3:0.5:2\"").
void expand_range(const std::string& range, const std::string& where, const std::string& key, Axis& axis);

// Reads a sweep file from its text (`source` is used in messages). Throws ConfigError.
Sweep parse_sweep_file(const std::string& text, const std::string& source = "sweep file");
// The sweep file at `path` (a missing or unreadable file is a ConfigError naming the path).
Sweep load_sweep_file(const std::string& path);

// True when `text` is TOML whose top level has a `base` or an `axes` key (a sweep file rather
// than a run file); false for anything else, invalid TOML included.
bool looks_like_sweep_file(const std::string& text);

// The name of point i of n: i written with max(4, digits of n - 1) digits.
std::string point_name(std::size_t i, std::size_t n);

}  // namespace osc::sweep
