#pragma once
// The run behind the Python module's `oscillon.Simulation`: a RunConfig executed cycle by cycle
// under the caller's control (a number of cycles, a stage, a drive phase), with parameter
// changes between cycles by the rules of stages, and, given a directory, the same run directory
// as `oscillon run` (output/run_directory.hpp). No Python here: module.cpp binds it.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/snapshot.hpp"
#include "output/run_directory.hpp"
#include "sim/engine.hpp"
#include "sim/simulation.hpp"

namespace osc::python {

class Simulation {
 public:
  // config is checked as a run file would be (io::parse_run_file of its TOML; ConfigError).
  // directory "": no files. Otherwise a fresh run directory, refused if it already holds a run
  // unless `force`; `quiet`: no log lines or progress on stderr.
  Simulation(const RunConfig& config, const std::string& directory, bool force, bool quiet);
  // Continues the run of an existing run directory from its last checkpoint, bit for bit as
  // `oscillon resume` does (the same checks, output::open_to_resume: a run directory nobody else
  // holds, a checkpoint of its configuration, validated against it).
  static std::unique_ptr<Simulation> resume(const std::string& directory, bool quiet);

  enum class Outcome { Finished, Paused, Interrupted };
  // Runs `cycles` more cycles (nullopt: to the end; clipped to what is left), completing a
  // cycle in progress first. interrupted() is asked at every cycle boundary; true stops the run
  // there (Outcome::Interrupted, a checkpoint written). With a directory every call ends with a
  // checkpoint and status.json ("stopped" or "finished"), as `oscillon run` does when stopped,
  // and releases the directory's files (results.h5, trajectory.gsd) and its lock
  // (io::DirLock, held from the constructor or resume to the end of each run) until the next
  // run, so that they can be read, or the run resumed by `oscillon resume`, in between; the
  // next call takes the lock again and reopens the files from that checkpoint as a resume does,
  // and refuses (std::runtime_error) if another process has continued the run meanwhile (the
  // checkpoint is no longer this simulation's state: open it again with resume).
  // An engine error (sim::SimulationError) is logged, status "failed", and rethrown; the
  // Simulation cannot go on after it.
  Outcome run(std::optional<std::int64_t> cycles, const std::function<bool()>& interrupted);
  // The cycles left in the current stage (counting a cycle in progress).
  std::int64_t cycles_left_in_stage() const;
  void advance_to_phase(double phase);

  // Parameter changes ("drive.Gamma=2.5", see io::change_parameters) from the next cycle
  // boundary to the end of the stage running then (sim::change_parameters splits it). Between
  // runs they take effect at once in the plan; during a run (from a callback) they are checked
  // at once and applied at the next boundary. Throws ConfigError, or std::logic_error when no
  // cycle is left.
  void change(const std::vector<std::string>& changes);

  // Observers fired with the run's own (Python callbacks; not saved in checkpoints).
  void add_observer(std::unique_ptr<sim::Observer> o);

  const RunConfig& config() const { return config_; }
  const sim::Engine& engine() const { return *engine_; }
  const sim::RunPosition& position() const { return sim_->position(); }
  const Stage& current_stage() const;
  bool in_cycle() const { return sim_->in_cycle(); }
  double cycle_phase() const { return sim_->cycle_phase(); }
  // Also when the settle rule ended the run early ([settle]): the sim::Simulation is rebuilt when
  // the directory's files are closed, so the end is kept here.
  bool finished() const { return ended_early_ || sim_->finished(); }
  std::int64_t total_cycles() const { return sim_->total_cycles(); }
  bool running() const { return running_; }
  const std::string& directory() const { return directory_; }
  Snapshot snapshot() const;

 private:
  Simulation() = default;
  void check_usable() const;
  void open_session();   // with a directory: the files, observers restored from the checkpoint
  void close_session();
  // A run that could not go on: recorded as failed (status, log), the directory released.
  void fail(const std::exception& e);
  void rebuild_simulation();
  void apply_change(const std::vector<std::string>& changes);
  void log(const std::string& msg);

  RunConfig config_;
  std::string directory_;
  bool quiet_ = true;
  bool config_changed_while_closed_ = false;
  std::unique_ptr<sim::Engine> engine_;
  std::unique_ptr<io::DirLock> lock_;          // with a directory: held while session_ is open
  std::unique_ptr<output::Session> session_;  // with a directory
  std::unique_ptr<output::Log> log_;
  std::unique_ptr<sim::Simulation> sim_;
  std::vector<std::unique_ptr<sim::Observer>> own_observers_;
  std::vector<std::vector<std::string>> queued_changes_;  // asked for during a run
  bool running_ = false;
  std::string failure_;  // the engine error that ended the run, if any
  bool ended_early_ = false;  // the settle rule ended the run before its last cycle
};

}  // namespace osc::python
