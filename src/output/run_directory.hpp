#pragma once
// A run directory (its files are documented in docs/outputs.md) and what is attached to a run
// that writes one: the log, status.json, the initial state, and the observers (results file,
// recorders, trajectory, progress, checkpointer). Shared by `oscillon run` / `resume` and the
// Python module.
#include <chrono>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/snapshot.hpp"
#include "io/checkpoint.hpp"
#include "io/dir_lock.hpp"
#include "output/checkpointer.hpp"
#include "output/recorders.hpp"
#include "output/results_file.hpp"
#include "sim/observer.hpp"

namespace osc::output {

struct RunDirectory {
  std::string dir;
  std::string config_toml() const { return dir + "/config.toml"; }   // resolved configuration
  std::string config_json() const { return dir + "/config.json"; }
  std::string metadata() const { return dir + "/metadata.json"; }    // version, commit, seed
  std::string log() const { return dir + "/log.txt"; }
  std::string status() const { return dir + "/status.json"; }        // running/stopped/finished
  std::string results() const { return dir + "/results.h5"; }        // time series, strobed fields
  std::string trajectory() const { return dir + "/trajectory.gsd"; } // strobed particle snapshots
  std::string checkpoint() const { return dir + "/checkpoint.bin"; }
  std::string images() const { return dir + "/images"; }
};

// A log that goes to log.txt and, unless quiet, to stderr; errors reach stderr even when quiet.
class Log {
 public:
  Log(const std::string& path, bool quiet) : file_(path, std::ios::app), quiet_(quiet) {}
  void operator()(const std::string& msg) { write(msg, !quiet_); }
  void error(const std::string& msg) { write("error: " + msg, true); }

 private:
  void write(const std::string& msg, bool to_terminal);
  std::ofstream file_;
  bool quiet_;
};

// status.json's text; wall_s: seconds of wall-clock time the run has computed, summed over its
// sessions; notes: what the session found wrong and reported (a damaged results copy, lost
// trajectory frames); error: why it failed; settle: for a finished run with the settle rule on
// ([settle], analysis/settle.hpp), "settled" (the rule was met, at `cycle` when that is before
// the last stage's end) or "unsettled" (the cap was reached without it); "" = not written.
std::string status_json(const std::string& state, const sim::RunPosition& p, double wall_s,
                        const std::vector<std::string>& notes = {}, const std::string& error = {},
                        const std::string& settle = {});
void write_status(const RunDirectory& d, const std::string& state, const sim::RunPosition& p, double wall_s,
                  const std::vector<std::string>& notes = {}, const std::string& error = {},
                  const std::string& settle = {});

// The state recorded in the run's status.json ("" when there is none or it cannot be read).
std::string previous_state(const RunDirectory& d);

// The wall_s of the run's status.json (0 when there is none).
double previous_wall_seconds(const RunDirectory& d);

// The initial state: random from the seed, or the grains of a saved checkpoint (verified, and
// validated against the run: a ConfigError naming system.initial_state says what does not fit).
Snapshot initial_state(const RunConfig& c);

// A fresh run directory for `config`: refuses one that already holds a run unless `force`,
// removes the files of an earlier run, writes config.toml, config.json and metadata.json
// (run_file: where the configuration came from; overrides: the --set strings). Returns the
// resolved configuration's TOML (what checkpoints are tied to).
std::string start_run_directory(const RunDirectory& d, const RunConfig& config, const std::string& run_file,
                                const std::vector<std::string>& overrides, bool force);

// A stopped run opened to go on from its last checkpoint (`oscillon resume`, the Python module's
// Simulation.resume): the directory's lock (held by `lock` while it lives), the resolved
// configuration and its TOML, and the last checkpoint, verified (checksum), tied to that
// configuration and validated against it (io::validate_checkpoint: position, N, drive, grains).
// Throws std::runtime_error naming what is missing or wrong (no config.toml; no checkpoint yet:
// `restart_hint` says how to start again), io::DirBusy when another process holds the directory.
struct Resumable {
  std::unique_ptr<io::DirLock> lock;
  RunConfig config;
  std::string config_toml;
  io::Checkpoint checkpoint;
};
Resumable open_to_resume(const RunDirectory& d, const std::string& restart_hint);

// Everything attached to a run: results file, recorders, progress, checkpointer.
struct Session {
  RunDirectory dir;
  RunConfig config;
  std::string config_toml;
  std::unique_ptr<ResultsFile> results;
  std::vector<std::unique_ptr<sim::Observer>> observers;
  Checkpointer* checkpointer = nullptr;
  TrajectoryWriter* trajectory = nullptr;
  StrobeRecorder* strobe = nullptr;
  std::vector<std::string> notes;  // what was found wrong, for log and status.json
  double wall_before = 0.0;  // seconds computed by earlier sessions
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();

  double wall_seconds() const {
    return wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }
  // Called after every `running` status (the session's start and each checkpoint): app/run.cpp
  // prepares there what a second Ctrl-C leaves in status.json.
  std::function<void(const sim::RunPosition&, double wall_s)> on_running;
  void status(const std::string& state, const sim::RunPosition& p, const std::string& error = {}) const {
    const double wall = wall_seconds();
    write_status(dir, state, p, wall, notes, error, settle_state(state));
    if (state == "running" && on_running) on_running(p, wall);
  }

  Session(const std::string& d, RunConfig c, std::string toml, bool fresh, bool quiet, double wall_before_s = 0.0);

  void restore(const io::Checkpoint& ck);

  // status.json's settle field for a run in `state` (see status_json).
  std::string settle_state(const std::string& state) const;

  // The configuration changed during the run (the Python module's mid-run changes split a
  // stage): config.toml and config.json are rewritten just before the next checkpoint, which
  // belongs to the new configuration, so that the directory stays resumable.
  void change_config(const RunConfig& c);

 private:
  bool config_changed_ = false;
};

}  // namespace osc::output
