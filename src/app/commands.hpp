#pragma once
// The subcommands of the oscillon command line. Each returns the process exit status:
//   0 finished, 1 error, 2 bad input (configuration or arguments), 3 stopped by a signal
//   (a checkpoint was written: `oscillon resume DIR` continues), 130 a second Ctrl-C during a
//   run or resume: exited at once, status.json `interrupted`, resume continues from the last
//   checkpoint.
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
// `full`: the complete resolved run file (TOML) instead of the compact summary (app/check.hpp).
int check_command(const std::string& run_file, const std::vector<std::string>& overrides, bool full);

struct BenchOptions {
  std::vector<std::string> cases;  // empty: all
  bool json = false;
  double seconds = 10.0;           // measuring time per case (after warm-up)
  bool quick = false;              // smaller cases, for tests
  std::string cache_dir;           // prepared states (layer-paper); empty: the binary's folder
};
int bench_command(const BenchOptions& o);

// oscillon analyze DIR [--every N]: recompute the strobed measurements from trajectory.gsd,
// write DIR/analysis.h5 and DIR/analysis.csv, compare with results.h5 (docs/outputs.md).
struct AnalyzeOptions {
  std::string dir;
  std::int64_t every = 1;  // analyse every N-th trajectory frame
};
int analyze_command(const AnalyzeOptions& o);

// oscillon classify FILE.h5 --Lx L --Ly L [--dataset NAME] [--walls W] [--csv OUT]: the pattern
// label of every column-density frame of a dataset ((frames, ny, nx) or (ny, nx), grains per
// cell), one CSV row per frame (src/app/classify.cpp; docs/outputs.md).
struct ClassifyOptions {
  std::string file;
  std::string dataset = "snapshots/column_density";
  double Lx = 0, Ly = 0;
  std::string walls = "none";
  std::string csv;  // empty: stdout
};
int classify_command(const ClassifyOptions& o);

// oscillon sweep SWEEP.toml [-o DIR] [-j N] [--point I] [--summary-only] [--slurm] [--list]:
// a parameter sweep (sweep/sweep_file.hpp), one run directory per point under DIR/points/
// (src/app/sweep.cpp; docs/outputs.md, "Sweep directories").
struct SweepOptions {
  std::string sweep_file;
  std::string out_dir;       // -o; empty: runs/<file stem>
  int jobs = 0;              // -j; 0: the number of cores (ignored under MPI: one point per rank)
  std::int64_t point = -1;   // --point I: only point I (a Slurm array task); no summary
  bool summary_only = false; // write summary.csv/.h5 and the pictures from what is there
  bool slurm = false;        // write DIR/sweep.slurm (a job array) and stop
  bool list = false;         // print the points and their states, run nothing
  bool no_plots = false;     // no phase-diagram.png / wavelength.png
  bool quiet = false;
};
int sweep_command(const SweepOptions& o);
// `oscillon check SWEEP.toml`: validates every point of a sweep file and prints the axes, the
// first point's summary (run_summary) and the cost of the whole sweep (the sum of the points'
// estimate_cost); `full`: the first point's resolved run file instead (called by check_command).
int check_sweep_command(const std::string& sweep_file, const std::vector<std::string>& overrides, bool full);

// oscillon movie DIR [--fps F] [-o OUT] [--no-side]: DIR/movie.mp4 (strobed column density, top
// view) and, for a quasi-2D box, DIR/movie_side.mp4 (grains, x-z) by python/movie.py and ffmpeg.
struct MovieOptions {
  std::string dir;
  double fps = 10.0;     // frames per second
  std::string out_dir;   // empty: DIR
  bool no_side = false;  // no side view even for a quasi-2D box
};
int movie_command(const MovieOptions& o);

inline constexpr int kExitOk = 0, kExitError = 1, kExitBadInput = 2, kExitStopped = 3, kExitInterrupted = 130;

// The exit statuses as `run --help` and `resume --help` list them.
inline constexpr const char* kExitStatusHelp =
    "Exit status: 0 finished; 1 error (the dynamics could not go on, or I/O); 2 bad input (the message names\n"
    "the key); 3 stopped by Ctrl-C or SIGTERM at a cycle boundary, checkpoint written (continue with\n"
    "`oscillon resume DIR`); 130 a second Ctrl-C: exited at once, status.json says \"interrupted\", resume\n"
    "continues from the last checkpoint.";

}  // namespace osc::app
