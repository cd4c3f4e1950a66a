#include "output/run_directory.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "io/atomic_file.hpp"
#include "io/run_file.hpp"
#include "output/progress.hpp"
#include "output/recorders.hpp"
#include "sim/initial.hpp"
#include "sim/setup.hpp"
#include "sim/state_check.hpp"

namespace osc::output {

namespace fs = std::filesystem;

void Log::write(const std::string& msg, bool to_terminal) {
  std::time_t now = std::time(nullptr);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%d %H:%M:%S", std::localtime(&now));
  file_ << stamp << "  " << msg << '\n';
  file_.flush();
  if (to_terminal) fmt::print(stderr, "{}{}\n", quiet_ ? "oscillon: " : "", msg);
}

std::string status_json(const std::string& state, const sim::RunPosition& p, double wall_s,
                        const std::vector<std::string>& notes, const std::string& error, const std::string& settle) {
  nlohmann::json j{{"state", state}, {"stage", p.stage}, {"cycle", p.cycle},
                   {"wall_s", std::round(wall_s * 1000.0) / 1000.0}};
  if (!settle.empty()) j["settle"] = settle;
  if (!notes.empty()) j["notes"] = notes;
  if (!error.empty()) j["error"] = error;
  return j.dump(2) + "\n";
}

void write_status(const RunDirectory& d, const std::string& state, const sim::RunPosition& p, double wall_s,
                  const std::vector<std::string>& notes, const std::string& error, const std::string& settle) {
  io::atomic_write_file(d.status(), status_json(state, p, wall_s, notes, error, settle));
}

std::string Session::settle_state(const std::string& state) const {
  if (config.settle.frames <= 0 || state != "finished" || strobe == nullptr) return {};
  return strobe->settled() ? "settled" : "unsettled";
}

double previous_wall_seconds(const RunDirectory& d) {
  try {
    if (!fs::exists(d.status())) return 0.0;
    const nlohmann::json j = nlohmann::json::parse(io::read_file(d.status()));
    if (j.contains("wall_s") && j["wall_s"].is_number()) return j["wall_s"].get<double>();
  } catch (const std::exception&) {
  }
  return 0.0;
}

std::string previous_state(const RunDirectory& d) {
  try {
    if (!fs::exists(d.status())) return {};
    const nlohmann::json j = nlohmann::json::parse(io::read_file(d.status()));
    if (j.contains("state") && j["state"].is_string()) return j["state"].get<std::string>();
  } catch (const std::exception&) {
  }
  return {};
}

Snapshot initial_state(const RunConfig& c) {
  const auto geo = sim::geometry_of(c.system);
  const auto [A, f] = sim::amplitude_frequency(c.stages.front().params.drive, sim::layer_depth(c.system),
                                               c.system.gravity);
  (void)f;
  if (c.system.initial_state.empty())
    return sim::random_initial_state(geo, c.system.N, c.system.seed, c.system.initial_speed, A);
  std::string path = c.system.initial_state;
  if (fs::is_directory(path)) path = RunDirectory{path}.checkpoint();
  io::Checkpoint ck;
  try {
    ck = io::read_checkpoint(path);
  } catch (const std::exception& e) {
    throw io::ConfigError(fmt::format("system.initial_state: {}", e.what()), "system.initial_state");
  }
  if (static_cast<std::int64_t>(ck.state.r.size()) != c.system.N)
    throw io::ConfigError(fmt::format("system.initial_state {} holds {} grains but system.N = {}",
                                      path, ck.state.r.size(), c.system.N),
                          "system.N");
  Snapshot s = ck.state;
  s.time = 0.0;  // the run starts at phase 0: the plate at its mid-point, z = 0
  const auto problems = sim::state_problems(s, geo);
  if (!problems.empty()) {
    std::string all;
    for (const auto& line : problems) all += "\n  " + line;
    throw io::ConfigError(fmt::format("system.initial_state {} does not fit this run (system.Lx, system.Ly, "
                                      "system.diameter, system.lid):{}",
                                      path, all),
                          "system.initial_state");
  }
  return s;
}

Resumable open_to_resume(const RunDirectory& d, const std::string& restart_hint) {
  if (!fs::exists(d.config_toml())) throw std::runtime_error(d.dir + " is not a run directory (no config.toml)");
  Resumable r;
  r.config_toml = io::read_file(d.config_toml());
  r.lock = std::make_unique<io::DirLock>(d.dir);  // one process per run directory
  r.config = io::parse_run_file(r.config_toml, {}, d.config_toml());
  if (!fs::exists(d.checkpoint()))
    throw std::runtime_error(fmt::format("{} has no checkpoint yet: start it again with {}", d.dir, restart_hint));
  r.checkpoint = io::read_checkpoint(d.checkpoint());  // checksum verified
  if (r.checkpoint.config_toml != r.config_toml)
    throw std::runtime_error(d.checkpoint() + " belongs to a different configuration than " + d.config_toml());
  io::validate_checkpoint(r.checkpoint, r.config, d.checkpoint());
  return r;
}

std::string start_run_directory(const RunDirectory& d, const RunConfig& config, const std::string& run_file,
                                const std::vector<std::string>& overrides, bool force) {
  const std::string& dir = d.dir;
  if (fs::exists(d.config_toml()) && !force)
    throw io::ConfigError(fmt::format("{} already holds a run: continue it with `oscillon resume {}`, "
                                      "or pass --force to start over", dir, dir), "");
  fs::create_directories(dir);
  for (const char* f : {"checkpoint.bin", "results.h5", "results.h5.ckpt", "trajectory.gsd", "log.txt",
                        "analysis.h5", "analysis.csv", "summary.csv", "status.json"})
    fs::remove(dir + "/" + f);
  const std::string toml = io::to_toml(config);
  io::atomic_write_file(d.config_toml(), toml);
  io::atomic_write_file(d.config_json(), io::to_json(config));
  nlohmann::json meta{{"oscillon_version", OSC_VERSION}, {"git_commit", OSC_GIT_COMMIT},
                      {"seed", config.system.seed}, {"run_file", run_file},
                      {"overrides", overrides}, {"N", config.system.N},
                      {"layer_depth", sim::layer_depth(config.system)}};
  io::atomic_write_file(d.metadata(), meta.dump(2) + "\n");
  return toml;
}

Session::Session(const std::string& d, RunConfig c, std::string toml, bool fresh, bool quiet, double wall_before_s)
    : dir{d}, config(std::move(c)), config_toml(std::move(toml)), wall_before(wall_before_s) {
  const auto& out = config.output;
  results = std::make_unique<ResultsFile>(dir.results(), fresh);
  notes = results->notes();
  auto series = std::make_unique<SeriesRecorder>(*results, static_cast<std::int32_t>(out.field_phases), fresh);
  auto strobe = std::make_unique<StrobeRecorder>(*results, out, config.system.Lx, config.system.Ly, fresh,
                                                 config.settle, static_cast<std::int32_t>(config.stages.size()) - 1);
  auto gsd = std::make_unique<TrajectoryWriter>(dir.trajectory(), out.gsd_every, out.strobe_phase, fresh);
  auto hydro = std::make_unique<HydroRecorder>(*results, out.dz, static_cast<std::int32_t>(out.field_phases));
  std::int64_t total = 0;
  for (const auto& s : config.stages) total += s.cycles;
  auto progress = std::make_unique<ProgressReporter>(total, out.progress_seconds, quiet);
  auto ck = std::make_unique<Checkpointer>(dir.checkpoint(), out.checkpoint_every, config_toml);
  ck->before_write([this](const sim::RunPosition& p) {
    if (config_changed_) {
      io::atomic_write_file(dir.config_toml(), config_toml);
      io::atomic_write_file(dir.config_json(), io::to_json(config));
      config_changed_ = false;
    }
    results->snapshot();
    status("running", p);
  });
  for (sim::Observer* o : std::initializer_list<sim::Observer*>{series.get(), strobe.get(), gsd.get(), hydro.get()})
    ck->keep_state_of(o);
  checkpointer = ck.get();
  trajectory = gsd.get();
  this->strobe = strobe.get();
  observers.push_back(std::move(series));
  observers.push_back(std::move(strobe));
  observers.push_back(std::move(gsd));
  observers.push_back(std::move(hydro));
  observers.push_back(std::move(progress));
  observers.push_back(std::move(ck));  // last: it saves the others' state after their cycle end
}

void Session::restore(const io::Checkpoint& ck) {
  for (auto& o : observers) {
    const auto it = ck.observers.find(o->name());
    if (!o->name().empty() && it != ck.observers.end()) o->restore_state(it->second);
  }
  if (!trajectory->lost().empty()) notes.push_back(trajectory->lost());
}

void Session::change_config(const RunConfig& c) {
  config = c;
  config_toml = io::to_toml(c);
  checkpointer->set_config_toml(config_toml);
  config_changed_ = true;
}

}  // namespace osc::output
