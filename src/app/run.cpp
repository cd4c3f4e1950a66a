// oscillon run / resume / check: a run directory from a run file (output/run_directory.hpp wires
// its observers), signals turned into a clean checkpointed stop.
#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <csignal>
#include <filesystem>

#include "app/check.hpp"
#include "app/commands.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"
#include "io/dir_lock.hpp"
#include "io/run_file.hpp"
#include "output/images.hpp"
#include "output/run_directory.hpp"
#include "sim/setup.hpp"
#include "sim/simulation.hpp"
#include "sweep/sweep_file.hpp"

namespace osc::app {

namespace fs = std::filesystem;

namespace {

// status.json as a second SIGINT leaves it: the handler exits at once, so the text is prepared
// beforehand (with every `running` status) into one of two buffers, and the handler only calls
// open, write, fsync, close and rename, which are async-signal-safe. The buffer the handler may
// read is never the one being prepared.
class InterruptNote {
 public:
  void prepare(const std::string& status_path, const std::string& text) {
    const int next = current_.load() == 0 ? 1 : 0;
    Buffer& b = buffers_[static_cast<std::size_t>(next)];
    const std::string tmp = status_path + ".interrupted.tmp";
    if (tmp.size() >= sizeof b.tmp || text.size() > sizeof b.text) return;  // keeps the previous note
    std::copy(status_path.begin(), status_path.end(), b.path);
    b.path[status_path.size()] = '\0';
    std::copy(tmp.begin(), tmp.end(), b.tmp);
    b.tmp[tmp.size()] = '\0';
    std::copy(text.begin(), text.end(), b.text);
    b.length = text.size();
    current_.store(next);
  }
  void write() const noexcept {  // in the signal handler
    const int k = current_.load();
    if (k < 0) return;
    const Buffer& b = buffers_[static_cast<std::size_t>(k)];
    const int fd = ::open(b.tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return;
    std::size_t done = 0;
    while (done < b.length) {
      const ssize_t n = ::write(fd, b.text + done, b.length - done);
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    ::fsync(fd);
    ::close(fd);
    if (done == b.length) ::rename(b.tmp, b.path);
  }

 private:
  struct Buffer {
    char path[4096];
    char tmp[4096];
    char text[512];
    std::size_t length = 0;
  };
  std::array<Buffer, 2> buffers_{};
  std::atomic<int> current_{-1};
};

// SIGINT / SIGTERM: the first asks for a stop at the next cycle boundary (a checkpoint is
// written, exit status 3); a second SIGINT exits at once with status 130 (128 + SIGINT), leaving
// status.json `interrupted`: `oscillon resume` continues from the last checkpoint.
std::atomic<int> g_stop_signal{0};
InterruptNote g_interrupt_note;
extern "C" void on_signal(int sig) {
  if (g_stop_signal.load() != 0 && sig == SIGINT) {
    g_interrupt_note.write();
    _exit(kExitInterrupted);
  }
  g_stop_signal.store(sig);
}
void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

// The run file with its overrides; no file: the built-in demo (overridden like a file).
RunConfig read_config(const std::string& run_file, const std::vector<std::string>& overrides,
                      std::vector<std::string>* warnings) {
  if (run_file.empty()) return io::parse_run_file(io::to_toml(io::demo_config()), overrides, "built-in demo", warnings);
  return io::load_run_file(run_file, overrides, warnings);
}

// Runs the session's stages on `engine` from `pos` until they end or a signal stops them.
int execute(output::Session& session, sim::Engine& engine, sim::RunPosition pos, output::Log& log) {
  const output::RunDirectory& dir = session.dir;
  sim::Simulation sim(session.config, engine, pos);
  for (auto& o : session.observers) sim.add_observer(o.get());
  session.on_running = [&session](const sim::RunPosition& p, double wall_s) {
    g_interrupt_note.prepare(session.dir.status(), output::status_json("interrupted", p, wall_s, session.notes));
  };
  for (const auto& n : session.notes) log.error(n);
  session.status("running", pos);
  install_signal_handlers();
  sim::Simulation::Outcome outcome;
  try {
    outcome = sim.run([] { return g_stop_signal.load() != 0; });
  } catch (const std::exception& e) {  // the dynamics could not go on (or an I/O error)
    // The first error is the one reported; writing the status may fail the same way (a full disk).
    const std::string what = e.what();
    log.error(fmt::format("at cycle {}: {} ({})", sim.position().cycle, what,
                          fs::exists(dir.checkpoint())
                              ? "the last checkpoint is still valid: continue with oscillon resume " + dir.dir +
                                    " once the cause is removed"
                              : "no checkpoint was written yet: start again with oscillon run --force"));
    try {
      session.status("failed", sim.position(), what);
    } catch (const std::exception& s) {
      log.error(fmt::format("status.json could not record the failure either: {}", s.what()));
    }
    return kExitError;
  }
  const auto& c = engine.counters();
  session.results->flush();
  for (const auto& p : output::write_images(dir.results(), dir.images())) log("wrote " + p);
  if (outcome == sim::Simulation::Outcome::Stopped) {
    session.status("stopped", sim.position());
    log(fmt::format("stopped by signal {} at cycle {} (checkpoint written); continue with: oscillon resume {}",
                    g_stop_signal.load(), sim.position().cycle, dir.dir));
    return kExitStopped;
  }
  session.status("finished", sim.position());
  log(fmt::format("finished {} cycles: {} grain-grain, {} grain-plate, {} grain-wall collisions",
                  sim.position().cycle, c.pair, c.plate, c.sidewall + c.lid));
  if (const std::string settle = session.settle_state("finished"); !settle.empty())
    log(settle == "settled"
            ? fmt::format("settled: the pattern label and wavelength were stable over {} strobed frames (settle rule){}",
                          session.config.settle.frames, sim.ended_early() ? ", the last stage ended early" : "")
            : fmt::format("unsettled: the last stage reached its cap of {} cycles before the pattern label and "
                          "wavelength were stable over {} strobed frames",
                          session.config.stages.back().cycles, session.config.settle.frames));
  return kExitOk;
}

}  // namespace

int check_command(const std::string& run_file, const std::vector<std::string>& overrides, bool full) {
  if (!run_file.empty() && fs::is_regular_file(run_file) && sweep::looks_like_sweep_file(io::read_file(run_file)))
    return check_sweep_command(run_file, overrides, full);
  std::vector<std::string> warnings;
  const RunConfig c = read_config(run_file, overrides, &warnings);
  for (const auto& w : warnings) fmt::print(stderr, "warning: {}\n", w);
  (void)output::initial_state(c);  // an impossible initial state is bad input too
  fmt::print("{}", full ? io::to_toml(c) : run_summary(c, run_file.empty() ? "built-in demo" : run_file));
  return kExitOk;
}

int run_command(const RunOptions& o) {
  std::vector<std::string> warnings;
  const RunConfig config = read_config(o.run_file, o.overrides, &warnings);
  const Snapshot start = output::initial_state(config);  // refuses impossible states before any output
  const std::string dir = !o.out_dir.empty() ? o.out_dir
                          : o.run_file.empty() ? std::string("runs/demo")
                                               : "runs/" + fs::path(o.run_file).stem().string();
  const output::RunDirectory d{dir};
  fs::create_directories(dir);
  const io::DirLock lock(dir);  // before anything in it is removed: --force never hits a running run
  const std::string toml = output::start_run_directory(d, config, o.run_file.empty() ? "built-in demo" : o.run_file,
                                                       o.overrides, o.force);

  output::Log log(d.log(), o.quiet);
  for (const auto& w : warnings) log("warning: " + w);
  const auto [A, f] = sim::amplitude_frequency(config.stages.front().params.drive,
                                               sim::layer_depth(config.system), config.system.gravity);
  log(fmt::format("oscillon {} ({}): {} grains, {} x {} box, H = {:.3f}, {} stages, {} -> {}", OSC_VERSION,
                  OSC_GIT_COMMIT, config.system.N, config.system.Lx, config.system.Ly,
                  sim::layer_depth(config.system), config.stages.size(), o.run_file.empty() ? "demo" : o.run_file, dir));
  try {
    sim::Engine engine(sim::geometry_of(config.system), sim::materials_of(config.stages.front().params),
                       physics::Drive(A, f), start);
    output::Session session(dir, config, toml, true, o.quiet);
    return execute(session, engine, {}, log);
  } catch (const std::exception& e) {  // before the first cycle: recorded, so that a sweep does not retry it
    log.error(e.what());
    try {
      output::write_status(d, "failed", {}, 0.0, {}, e.what());
    } catch (const std::exception&) {
    }
    return kExitError;
  }
}

int resume_command(const std::string& dir, bool quiet) {
  const output::RunDirectory d{dir};
  // The lock is held until the session ends: one process per run directory.
  output::Resumable r = output::open_to_resume(d, "oscillon run --force");
  const RunConfig& config = r.config;
  const io::Checkpoint& ck = r.checkpoint;
  const std::string previous = output::previous_state(d);
  std::int64_t total = 0;
  for (const auto& s : config.stages) total += s.cycles;
  output::Log log(d.log(), quiet);
  if (ck.position.cycle >= total || previous == "finished") {  // (finished early: the settle rule)
    log(fmt::format("{} already finished ({} cycles)", dir, total));
    return kExitOk;
  }
  if (previous == "running")  // we hold the lock, so no process is running it: it died without a word
    log(fmt::format("status.json said running, but no process holds {}: the previous session ended without "
                    "recording it (killed, or the machine stopped)", dir));
  log(fmt::format("resuming {} at cycle {} of {}", dir, ck.position.cycle, total));
  sim::Engine engine = io::restore_engine(ck, sim::geometry_of(config.system),
                                          sim::materials_of(config.stages.at(ck.position.stage).params));
  output::Session session(dir, config, r.config_toml, false, quiet, output::previous_wall_seconds(d));
  session.restore(ck);
  return execute(session, engine, ck.position, log);
}

}  // namespace osc::app
