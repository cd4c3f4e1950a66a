#pragma once
// The subcommands of the oscillon command line. Each returns the process exit status:
//   0 finished, 1 error, 2 bad input (configuration or arguments), 3 stopped by a signal
//   (a checkpoint was written: `oscillon resume DIR` continues).
#include <cstdint>
#include <string>
#include <vector>

namespace osc::app {

struct RunOptions {
  std::string run_file;              // empty: the built-in demo
  std::vector<std::string> overrides;  // --set key=value
  std::string out_dir;               // -o; empty: runs/<file stem or demo>
  bool quiet = false;
  bool force = false;                // overwrite an existing run directory
};

int run_command(const RunOptions& o);
int resume_command(const std::string& dir, bool quiet);
int check_command(const std::string& run_file, const std::vector<std::string>& overrides);

struct BenchOptions {
  std::vector<std::string> cases;  // empty: all
  bool json = false;
  double seconds = 10.0;           // measuring time per case (after warm-up)
  bool quick = false;              // smaller cases, for tests
};
int bench_command(const BenchOptions& o);

// oscillon analyze DIR [--every N]: recompute the strobed measurements from trajectory.gsd,
// write DIR/analysis.h5 and DIR/analysis.csv, compare with results.h5 (docs/outputs.md).
struct AnalyzeOptions {
  std::string dir;
  std::int64_t every = 1;  // analyse every N-th trajectory frame
};
int analyze_command(const AnalyzeOptions& o);

inline constexpr int kExitOk = 0, kExitError = 1, kExitBadInput = 2, kExitStopped = 3;

}  // namespace osc::app
