#include "python/simulation.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"

#include "io/run_file.hpp"
#include "output/images.hpp"
#include "sim/setup.hpp"

namespace osc::python {

Simulation::Simulation(const RunConfig& config, const std::string& directory, bool force, bool quiet)
    : config_(io::parse_run_file(io::to_toml(config), {}, "RunConfig")), directory_(directory), quiet_(quiet) {
  const Snapshot start = output::initial_state(config_);  // refuses impossible states before any output
  const auto [A, f] = sim::amplitude_frequency(config_.stages.front().params.drive,
                                               sim::layer_depth(config_.system), config_.system.gravity);
  engine_ = std::make_unique<sim::Engine>(sim::geometry_of(config_.system),
                                          sim::materials_of(config_.stages.front().params), physics::Drive(A, f), start);
  if (!directory_.empty()) {
    const output::RunDirectory d{directory_};
    std::filesystem::create_directories(directory_);
    lock_ = std::make_unique<io::DirLock>(directory_);  // before anything in it is removed (force)
    const std::string toml = output::start_run_directory(d, config_, "Python (oscillon.Simulation)", {}, force);
    log_ = std::make_unique<output::Log>(d.log(), quiet);
    log(fmt::format("oscillon {} ({}): {} grains, {} x {} box, H = {:.3f}, {} stages, Python -> {}", OSC_VERSION,
                    OSC_GIT_COMMIT, config_.system.N, config_.system.Lx, config_.system.Ly,
                    sim::layer_depth(config_.system), config_.stages.size(), directory_));
    session_ = std::make_unique<output::Session>(directory_, config_, toml, true, quiet);
  }
  sim_ = std::make_unique<sim::Simulation>(config_, *engine_);
  rebuild_simulation();
}

std::unique_ptr<Simulation> Simulation::resume(const std::string& directory, bool quiet) {
  const output::RunDirectory d{directory};
  output::Resumable r = output::open_to_resume(d, "force=True");
  const io::Checkpoint& ck = r.checkpoint;
  std::unique_ptr<Simulation> s(new Simulation());
  s->config_ = std::move(r.config);
  s->directory_ = directory;
  s->quiet_ = quiet;
  s->lock_ = std::move(r.lock);  // held until the first run ends
  const auto n = static_cast<std::int32_t>(s->config_.stages.size());
  s->engine_ = std::make_unique<sim::Engine>(
      io::restore_engine(ck, sim::geometry_of(s->config_.system),
                         sim::materials_of(s->config_.stages.at(std::min(ck.position.stage, n - 1)).params)));
  s->log_ = std::make_unique<output::Log>(d.log(), quiet);
  s->sim_ = std::make_unique<sim::Simulation>(s->config_, *s->engine_, ck.position);
  s->log(fmt::format("resuming {} at cycle {} of {} (Python)", directory, ck.position.cycle, s->total_cycles()));
  return s;  // the directory's files are opened by the first run (open_session)
}

void Simulation::rebuild_simulation() {
  const sim::RunPosition pos = sim_->position();
  sim_ = std::make_unique<sim::Simulation>(config_, *engine_, pos);
  if (session_)
    for (auto& o : session_->observers) sim_->add_observer(o.get());
  for (auto& o : own_observers_) sim_->add_observer(o.get());
}

void Simulation::open_session() {
  if (directory_.empty() || session_) return;
  const output::RunDirectory d{directory_};
  if (!lock_) lock_ = std::make_unique<io::DirLock>(directory_);  // io::DirBusy while another process runs it
  const io::Checkpoint ck = io::read_checkpoint(d.checkpoint());
  const sim::RunPosition& pos = sim_->position();
  if (ck.position.cycle != pos.cycle || ck.position.stage != pos.stage || ck.time != engine_->time()) {
    lock_.reset();
    throw std::runtime_error(fmt::format(
        "{} was continued by another process since this simulation last ran (its checkpoint is at cycle {}, this "
        "simulation at cycle {}): open it again with Simulation.resume",
        directory_, ck.position.cycle, pos.cycle));
  }
  session_ = std::make_unique<output::Session>(directory_, config_, io::to_toml(config_), false, quiet_,
                                               output::previous_wall_seconds(d));
  session_->restore(ck);
  if (config_changed_while_closed_) session_->change_config(config_);
  config_changed_while_closed_ = false;
  rebuild_simulation();
}

void Simulation::close_session() {
  if (session_) {
    session_.reset();
    rebuild_simulation();
  }
  lock_.reset();  // the directory is free for `oscillon resume` until the next run
}

void Simulation::log(const std::string& msg) {
  if (log_) (*log_)(msg);
}

void Simulation::check_usable() const {
  if (!failure_.empty())
    throw std::logic_error("the simulation failed earlier (" + failure_ +
                           "); it cannot go on (a run directory's last checkpoint is still valid)");
  if (running_) throw std::logic_error("the simulation is running: this cannot be called from a callback");
}

const Stage& Simulation::current_stage() const {
  const auto& pos = sim_->position();
  std::int32_t s = pos.stage;
  if (s < static_cast<std::int32_t>(config_.stages.size()) && pos.stage_cycle >= config_.stages[s].cycles && !in_cycle())
    ++s;  // at the end of a stage: the next one is where the run stands
  return config_.stages[std::min<std::size_t>(s, config_.stages.size() - 1)];
}

std::int64_t Simulation::cycles_left_in_stage() const {
  const auto& pos = sim_->position();
  if (finished()) return 0;
  const auto n = static_cast<std::int32_t>(config_.stages.size());
  std::int32_t s = pos.stage;
  std::int64_t done = pos.stage_cycle;
  if (s < n && done >= config_.stages[s].cycles) {
    ++s;
    done = 0;
  }
  return s < n ? config_.stages[s].cycles - done : 0;
}

Snapshot Simulation::snapshot() const {
  Snapshot s = engine_->snapshot();
  s.cycle = sim_->position().cycle;
  return s;
}

void Simulation::add_observer(std::unique_ptr<sim::Observer> o) {
  sim_->add_observer(o.get());
  own_observers_.push_back(std::move(o));
}

Simulation::Outcome Simulation::run(std::optional<std::int64_t> cycles, const std::function<bool()>& interrupted) {
  check_usable();
  if (cycles && *cycles < 0) throw std::invalid_argument(fmt::format("cycles = {} must be >= 0", *cycles));
  if (finished() || (cycles && *cycles == 0)) return finished() ? Outcome::Finished : Outcome::Paused;
  open_session();
  const std::int64_t target = cycles ? sim_->position().cycle + *cycles : total_cycles();
  bool was_interrupted = false;
  const auto stop = [&] {
    if (interrupted()) {
      was_interrupted = true;
      return true;
    }
    if (!queued_changes_.empty()) {  // at a cycle boundary: where changes asked for in the run apply
      auto queued = std::move(queued_changes_);
      queued_changes_.clear();
      for (const auto& c : queued) apply_change(c);
    }
    return sim_->position().cycle >= target;
  };
  if (session_) session_->status("running", sim_->position());
  running_ = true;
  sim::Simulation::Outcome outcome;
  try {
    outcome = sim_->run(stop);
  } catch (const std::exception& e) {  // the dynamics could not go on (or an I/O error), or a callback threw
    fail(e);
    throw;
  }
  running_ = false;
  queued_changes_.clear();
  struct Close {  // the directory's files are released at the end of every run
    Simulation& s;
    ~Close() { s.close_session(); }
  } close{*this};  // asked for in the last cycle: nothing left to change
  const auto& pos = sim_->position();
  if (outcome == sim::Simulation::Outcome::Finished) {
    ended_early_ = ended_early_ || sim_->ended_early();
    if (session_) {
      session_->results->flush();
      for (const auto& p : output::write_images(session_->dir.results(), session_->dir.images())) log("wrote " + p);
      session_->status("finished", pos);
      const auto& c = engine_->counters();
      log(fmt::format("finished {} cycles: {} grain-grain, {} grain-plate, {} grain-wall collisions", pos.cycle,
                      c.pair, c.plate, c.sidewall + c.lid));
    }
    return Outcome::Finished;
  }
  if (session_) {
    session_->results->flush();
    session_->status("stopped", pos);
    if (was_interrupted) {
      for (const auto& p : output::write_images(session_->dir.results(), session_->dir.images())) log("wrote " + p);
      log(fmt::format("interrupted at cycle {} (checkpoint written); continue with: oscillon resume {}", pos.cycle,
                      directory_));
    }
  }
  return was_interrupted ? Outcome::Interrupted : Outcome::Paused;
}

void Simulation::fail(const std::exception& e) {
  running_ = false;
  failure_ = fmt::format("at cycle {}: {}", sim_->position().cycle, e.what());
  if (session_) session_->status("failed", sim_->position());
  log(fmt::format("error at cycle {}: {} (the last checkpoint is still valid)", sim_->position().cycle, e.what()));
  close_session();
}

void Simulation::advance_to_phase(double phase) {
  check_usable();
  if (!in_cycle() && !finished()) open_session();
  running_ = true;
  try {
    sim_->advance_to_phase(phase);
  } catch (const sim::SimulationError& e) {
    fail(e);
    throw;
  } catch (...) {
    running_ = false;
    throw;
  }
  running_ = false;
}

void Simulation::change(const std::vector<std::string>& changes) {
  if (!failure_.empty()) check_usable();  // throws: the run failed (a change from a callback is allowed)
  if (finished()) throw std::logic_error("the run has finished: no cycle is left for a change to act on");
  if (running_) {  // from a callback: checked now, applied at the next boundary
    (void)io::change_parameters(current_stage().params, changes, "change");
    queued_changes_.push_back(changes);
    return;
  }
  apply_change(changes);
}

void Simulation::apply_change(const std::vector<std::string>& changes) {
  const auto& pos = sim_->position();
  const auto n = static_cast<std::int32_t>(config_.stages.size());
  // The boundary where the change takes effect: now, or the end of the cycle in progress.
  std::int32_t stage = pos.stage;
  std::int64_t at = pos.stage_cycle + (in_cycle() ? 1 : 0);
  if (stage < n && at >= config_.stages[stage].cycles) {
    ++stage;
    at = 0;
  }
  if (stage >= n) throw std::logic_error("no cycle is left after this one for a change to act on");
  const Parameters p = io::change_parameters(config_.stages[stage].params, changes, "change");
  sim::change_parameters(config_, stage, at, pos.cycle + (in_cycle() ? 1 : 0), p);
  if (session_)
    session_->change_config(config_);
  else if (!directory_.empty())
    config_changed_while_closed_ = true;
  log(fmt::format("change at cycle {}: {}", pos.cycle + (in_cycle() ? 1 : 0), fmt::join(changes, ", ")));
}

}  // namespace osc::python
