// oscillon run / resume / check: a run directory from a run file, observers attached, signals
// turned into a clean checkpointed stop.
#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/commands.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"
#include "io/run_file.hpp"
#include "output/checkpointer.hpp"
#include "output/images.hpp"
#include "output/progress.hpp"
#include "output/recorders.hpp"
#include "output/results_file.hpp"
#include "output/run_directory.hpp"
#include "sim/initial.hpp"
#include "sim/setup.hpp"
#include "sim/simulation.hpp"
#include "sweep/sweep_file.hpp"

namespace osc::app {

namespace fs = std::filesystem;

namespace {

// SIGINT / SIGTERM: the first asks for a stop at the next cycle boundary (a checkpoint is
// written); a second SIGINT exits at once.
std::atomic<int> g_stop_signal{0};
extern "C" void on_signal(int sig) {
  if (g_stop_signal.load() != 0 && sig == SIGINT) _exit(130);
  g_stop_signal.store(sig);
}
void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

// A log that goes to log.txt and, unless quiet, to stderr.
class Log {
 public:
  Log(const std::string& path, bool quiet) : file_(path, std::ios::app), quiet_(quiet) {}
  void operator()(const std::string& msg) {
    std::time_t now = std::time(nullptr);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y-%m-%d %H:%M:%S", std::localtime(&now));
    file_ << stamp << "  " << msg << '\n';
    file_.flush();
    if (!quiet_) fmt::print(stderr, "{}\n", msg);
  }

 private:
  std::ofstream file_;
  bool quiet_;
};

// wall_s: seconds of wall-clock time the run has computed, summed over its sessions.
void write_status(const output::RunDirectory& d, const std::string& state, const sim::RunPosition& p,
                  double wall_s) {
  nlohmann::json j{{"state", state}, {"stage", p.stage}, {"cycle", p.cycle},
                   {"wall_s", std::round(wall_s * 1000.0) / 1000.0}};
  io::atomic_write_file(d.status(), j.dump(2) + "\n");
}

// The wall_s of the run's status.json (0 when there is none).
double previous_wall_seconds(const output::RunDirectory& d) {
  try {
    if (!fs::exists(d.status())) return 0.0;
    const nlohmann::json j = nlohmann::json::parse(io::read_file(d.status()));
    if (j.contains("wall_s") && j["wall_s"].is_number()) return j["wall_s"].get<double>();
  } catch (const std::exception&) {
  }
  return 0.0;
}

// The initial state: random from the seed, or the grains of a saved checkpoint.
Snapshot initial_state(const RunConfig& c) {
  const auto geo = sim::geometry_of(c.system);
  const auto [A, f] = sim::amplitude_frequency(c.stages.front().params.drive, sim::layer_depth(c.system),
                                               c.system.gravity);
  (void)f;
  if (c.system.initial_state.empty())
    return sim::random_initial_state(geo, c.system.N, c.system.seed, c.system.initial_speed, A);
  std::string path = c.system.initial_state;
  if (fs::is_directory(path)) path = output::RunDirectory{path}.checkpoint();
  const io::Checkpoint ck = io::read_checkpoint(path);
  if (static_cast<std::int64_t>(ck.state.r.size()) != c.system.N)
    throw io::ConfigError(fmt::format("system.initial_state {} holds {} grains but system.N = {}",
                                      path, ck.state.r.size(), c.system.N),
                          "system.N");
  Snapshot s = ck.state;
  s.time = 0.0;
  return s;
}

// Everything attached to a run: results file, recorders, progress, checkpointer.
struct Session {
  output::RunDirectory dir;
  RunConfig config;
  std::string config_toml;
  std::unique_ptr<output::ResultsFile> results;
  std::vector<std::unique_ptr<sim::Observer>> observers;
  output::Checkpointer* checkpointer = nullptr;
  double wall_before = 0.0;  // seconds computed by earlier sessions
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();

  double wall_seconds() const {
    return wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }
  void status(const std::string& state, const sim::RunPosition& p) const {
    write_status(dir, state, p, wall_seconds());
  }

  Session(const std::string& d, RunConfig c, std::string toml, bool fresh, bool quiet, double wall_before_s = 0.0)
      : dir{d}, config(std::move(c)), config_toml(std::move(toml)), wall_before(wall_before_s) {
    const auto& out = config.output;
    results = std::make_unique<output::ResultsFile>(dir.results(), fresh);
    auto series = std::make_unique<output::SeriesRecorder>(*results, static_cast<std::int32_t>(out.field_phases), fresh);
    auto strobe = std::make_unique<output::StrobeRecorder>(*results, out, config.system.Lx, config.system.Ly, fresh);
    auto gsd = std::make_unique<output::TrajectoryWriter>(dir.trajectory(), out.gsd_every, out.strobe_phase, fresh);
    auto hydro = std::make_unique<output::HydroRecorder>(*results, out.dz, static_cast<std::int32_t>(out.field_phases));
    std::int64_t total = 0;
    for (const auto& s : config.stages) total += s.cycles;
    auto progress = std::make_unique<output::ProgressReporter>(total, out.progress_seconds, quiet);
    auto ck = std::make_unique<output::Checkpointer>(dir.checkpoint(), out.checkpoint_every, config_toml);
    ck->before_write([this](const sim::RunPosition& p) {
      results->snapshot();
      status("running", p);
    });
    for (sim::Observer* o : std::initializer_list<sim::Observer*>{series.get(), strobe.get(), gsd.get(), hydro.get()})
      ck->keep_state_of(o);
    checkpointer = ck.get();
    observers.push_back(std::move(series));
    observers.push_back(std::move(strobe));
    observers.push_back(std::move(gsd));
    observers.push_back(std::move(hydro));
    observers.push_back(std::move(progress));
    observers.push_back(std::move(ck));  // last: it saves the others' state after their cycle end
  }

  void restore(const io::Checkpoint& ck) {
    for (auto& o : observers) {
      const auto it = ck.observers.find(o->name());
      if (!o->name().empty() && it != ck.observers.end()) o->restore_state(it->second);
    }
  }

  int execute(sim::Engine& engine, sim::RunPosition pos, Log& log) {
    sim::Simulation sim(config, engine, pos);
    for (auto& o : observers) sim.add_observer(o.get());
    status("running", pos);
    install_signal_handlers();
    sim::Simulation::Outcome outcome;
    try {
      outcome = sim.run([] { return g_stop_signal.load() != 0; });
    } catch (const std::exception& e) {  // the dynamics could not go on (or an I/O error)
      status("failed", sim.position());
      log(fmt::format("error at cycle {}: {} (the last checkpoint is still valid)", sim.position().cycle,
                      e.what()));
      return kExitError;
    }
    const auto& c = engine.counters();
    results->flush();
    for (const auto& p : output::write_images(dir.results(), dir.images())) log("wrote " + p);
    if (outcome == sim::Simulation::Outcome::Stopped) {
      status("stopped", sim.position());
      log(fmt::format("stopped by signal {} at cycle {} (checkpoint written); continue with: oscillon resume {}",
                      g_stop_signal.load(), sim.position().cycle, dir.dir));
      return kExitStopped;
    }
    status("finished", sim.position());
    log(fmt::format("finished {} cycles: {} grain-grain, {} grain-plate, {} grain-wall collisions",
                    sim.position().cycle, c.pair, c.plate, c.sidewall + c.lid));
    return kExitOk;
  }
};

}  // namespace

int check_command(const std::string& run_file, const std::vector<std::string>& overrides) {
  if (!run_file.empty() && fs::is_regular_file(run_file) && sweep::looks_like_sweep_file(io::read_file(run_file)))
    return check_sweep_command(run_file, overrides);
  std::vector<std::string> warnings;
  const RunConfig c = run_file.empty() ? io::demo_config() : io::load_run_file(run_file, overrides, &warnings);
  for (const auto& w : warnings) fmt::print(stderr, "warning: {}\n", w);
  (void)initial_state(c);  // an impossible initial state is bad input too
  fmt::print("{}", io::to_toml(c));
  return kExitOk;
}

int run_command(const RunOptions& o) {
  std::vector<std::string> warnings;
  RunConfig config;
  if (o.run_file.empty()) {
    config = io::parse_run_file(io::to_toml(io::demo_config()), o.overrides, "built-in demo", &warnings);
  } else {
    config = io::load_run_file(o.run_file, o.overrides, &warnings);
  }
  const Snapshot start = initial_state(config);  // refuses impossible states before any output
  const std::string dir = !o.out_dir.empty() ? o.out_dir
                          : o.run_file.empty() ? std::string("runs/demo")
                                               : "runs/" + fs::path(o.run_file).stem().string();
  const output::RunDirectory d{dir};
  if (fs::exists(d.config_toml()) && !o.force)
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
                      {"seed", config.system.seed}, {"run_file", o.run_file.empty() ? "built-in demo" : o.run_file},
                      {"overrides", o.overrides}, {"N", config.system.N},
                      {"layer_depth", sim::layer_depth(config.system)}};
  io::atomic_write_file(d.metadata(), meta.dump(2) + "\n");

  Log log(d.log(), o.quiet);
  for (const auto& w : warnings) log("warning: " + w);
  const auto [A, f] = sim::amplitude_frequency(config.stages.front().params.drive,
                                               sim::layer_depth(config.system), config.system.gravity);
  log(fmt::format("oscillon {} ({}): {} grains, {} x {} box, H = {:.3f}, {} stages, {} -> {}", OSC_VERSION,
                  OSC_GIT_COMMIT, config.system.N, config.system.Lx, config.system.Ly,
                  sim::layer_depth(config.system), config.stages.size(), o.run_file.empty() ? "demo" : o.run_file, dir));
  sim::Engine engine(sim::geometry_of(config.system), sim::materials_of(config.stages.front().params),
                     physics::Drive(A, f), start);
  Session session(dir, config, toml, true, o.quiet);
  return session.execute(engine, {}, log);
}

int resume_command(const std::string& dir, bool quiet) {
  const output::RunDirectory d{dir};
  if (!fs::exists(d.config_toml())) throw std::runtime_error(dir + " is not a run directory (no config.toml)");
  const std::string toml = io::read_file(d.config_toml());
  const RunConfig config = io::parse_run_file(toml, {}, d.config_toml());
  if (!fs::exists(d.checkpoint()))
    throw std::runtime_error(fmt::format("{} has no checkpoint yet: start it again with oscillon run --force", dir));
  const io::Checkpoint ck = io::read_checkpoint(d.checkpoint());
  if (ck.config_toml != toml)
    throw std::runtime_error(d.checkpoint() + " belongs to a different configuration than " + d.config_toml());
  std::int64_t total = 0;
  for (const auto& s : config.stages) total += s.cycles;
  Log log(d.log(), quiet);
  if (ck.position.cycle >= total) {
    log(fmt::format("{} already finished ({} cycles)", dir, total));
    return kExitOk;
  }
  log(fmt::format("resuming {} at cycle {} of {}", dir, ck.position.cycle, total));
  sim::Engine engine = io::restore_engine(ck, sim::geometry_of(config.system),
                                          sim::materials_of(config.stages.at(ck.position.stage).params));
  Session session(dir, config, toml, false, quiet, previous_wall_seconds(d));
  session.restore(ck);
  return session.execute(engine, ck.position, log);
}

}  // namespace osc::app
