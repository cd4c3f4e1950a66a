// oscillon sweep: a parameter sweep (sweep/sweep_file.hpp) run as one child process per point,
// the oscillon binary itself (`run` for a new point, `run --force` for one stopped before its
// first checkpoint, `resume` for an interrupted one; a finished point is skipped, a failed one is
// reported and not retried).
//
//   locally     up to -j N points at once (default: the number of cores)
//   under MPI   (built with MPI and started by mpirun/srun) the points are shared out
//               dynamically: rank 0 hands the next point to whichever rank asks for work and
//               runs points itself between answering; every rank runs one point at a time
//   --point I   exactly point I (one Slurm array task; --slurm writes the job script)
//
// Every point's process holds an flock on points/NNNN/sweep.lock while it runs (the file
// descriptor is inherited by the child, so the lock lives as long as the simulation does, even
// if this process dies), so two sweeps never run the same point at once: a point held by
// another process is retried until the lock is free.
//
// Signals: the first SIGINT/SIGTERM is forwarded as SIGTERM to every running point (each writes
// a checkpoint at its next cycle boundary and stops), no new point is started and the sweep
// exits with status 3 once they have stopped; a second one forwards SIGINT (the points exit at
// once; they resume from their last checkpoint). Children run in their own process group (a
// terminal's Ctrl-C reaches only the sweep, which forwards it once) and get SIGTERM should the
// sweep die (PR_SET_PDEATHSIG).
#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <variant>

#ifdef OSC_HAVE_MPI
#include <mpi.h>
#endif

#include "app/check.hpp"
#include "app/commands.hpp"
#include "app/python_tools.hpp"
#include "io/atomic_file.hpp"
#include "io/run_file.hpp"
#include "sweep/summary.hpp"
#include "sweep/sweep_dir.hpp"
#include "sweep/sweep_file.hpp"

namespace osc::app {

namespace fs = std::filesystem;
using sweep::PointState;
using sweep::Sweep;
using sweep::SweepDirectory;

namespace {

using Clock = std::chrono::steady_clock;

// ---- signals -----------------------------------------------------------------------------------

std::atomic<int> g_signals{0};
extern "C" void on_sweep_signal(int) { g_signals.fetch_add(1); }

void install_sweep_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_sweep_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a sleep or a wait returns early
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void nap(double seconds) { std::this_thread::sleep_for(std::chrono::duration<double>(seconds)); }

// ---- small helpers -----------------------------------------------------------------------------

std::string self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the oscillon binary (/proc/self/exe): " + ec.message());
  return p.string();
}

std::string timestamp() {
  std::time_t now = std::time(nullptr);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%d %H:%M:%S", std::localtime(&now));
  return stamp;
}

std::string duration(double s) {
  if (!(s >= 0) || !std::isfinite(s)) return "-";
  if (s < 60) return fmt::format("{:.1f} s", s);
  const auto t = static_cast<long>(std::lround(s));
  if (t < 3600) return fmt::format("{} min {:02} s", t / 60, t % 60);
  if (t < 86400) return fmt::format("{} h {:02} min", t / 3600, (t % 3600) / 60);
  return fmt::format("{} d {:02} h", t / 86400, (t % 86400) / 3600);
}

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-./=:,+%@") ==
                        std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The last line of `path` that says something (not a "### " header of ours), or "".
std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty() && !line.starts_with("### ")) last = line;
  return last;
}

// ---- the progress lines ------------------------------------------------------------------------

// One line per event, to stderr (unless quiet) and, with a time stamp, to DIR/sweep.log.
class Reporter {
 public:
  Reporter(std::string log_path, bool quiet, bool enabled)
      : path_(std::move(log_path)), quiet_(quiet), enabled_(enabled) {}
  void operator()(const std::string& line) {
    if (!enabled_) return;
    if (!log_.is_open()) log_.open(path_, std::ios::app);  // once the directory exists
    if (log_) {
      log_ << timestamp() << "  " << line << '\n';
      log_.flush();
    }
    if (!quiet_) {
      fmt::print(stderr, "{}\n", line);
      std::fflush(stderr);
    }
  }

 private:
  std::string path_;
  std::ofstream log_;
  bool quiet_, enabled_;
};

// ---- one point's process -------------------------------------------------------------------------

// Busy: another process holds the point's lock; Returned: handed back unstarted (stopping).
enum class Result { Finished, Failed, Error, Stopped, Busy, WasFinished, WasFailed, Returned };

struct Outcome {
  std::size_t point = 0;
  Result result = Result::Error;
  double wall = 0;      // seconds this process ran (0 when none was started)
  std::string message;  // for Failed / Error; for Finished, the settle rule's verdict (may be empty)
};

struct Started {
  std::size_t point;
  std::string how;  // "run", "run --force", "resume"
};

// Starts points as child processes and collects them.
class PointRunner {
 public:
  PointRunner(const Sweep& sweep, const SweepDirectory& dir) : sweep_(sweep), dir_(dir), exe_(self_exe()) {}
  PointRunner(const PointRunner&) = delete;
  PointRunner& operator=(const PointRunner&) = delete;
  ~PointRunner() {
    for (const Child& c : children_) ::close(c.lock_fd);
  }

  std::size_t running() const { return children_.size(); }
  std::vector<std::size_t> running_points() const {
    std::vector<std::size_t> out;
    for (const Child& c : children_) out.push_back(c.point);
    return out;
  }
  double elapsed(std::size_t point) const {
    for (const Child& c : children_)
      if (c.point == point) return std::chrono::duration<double>(Clock::now() - c.start).count();
    return 0;
  }

  // Starts point i, or says why not (finished or failed earlier, held by another process).
  std::variant<Started, Outcome> start(std::size_t i) {
    const sweep::Point& p = sweep_.points.at(i);
    const std::string run_dir = dir_.point(p.name);
    fs::create_directories(run_dir);
    fs::create_directories(dir_.logs());

    const std::string lock_path = dir_.point_lock(p.name);
    const int lock_fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (lock_fd < 0) return Outcome{i, Result::Error, 0, fmt::format("cannot open {}: {}", lock_path, std::strerror(errno))};
    if (::flock(lock_fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      ::close(lock_fd);
      if (err == EWOULDBLOCK) return Outcome{i, Result::Busy, 0, {}};
      return Outcome{i, Result::Error, 0, fmt::format("cannot lock {}: {}", lock_path, std::strerror(err))};
    }
    const auto give_up = [&](Outcome o) {
      ::close(lock_fd);
      return o;
    };

    const PointState state = sweep::point_state(run_dir);
    if (state == PointState::Finished) return give_up({i, Result::WasFinished, 0, {}});
    if (state == PointState::Failed)
      return give_up({i, Result::WasFailed, 0, last_line(run_dir + "/log.txt")});
    if (state != PointState::Absent) {
      std::string held;
      try {
        held = io::read_file(run_dir + "/config.toml");
      } catch (const std::exception&) {
      }
      if (held != p.config_toml)
        return give_up({i, Result::Error, 0,
                        fmt::format("{} holds a different run (its config.toml is not this point's)", run_dir)});
    }

    std::vector<std::string> args{exe_};
    std::string how;
    if (state == PointState::Absent || state == PointState::Fresh) {
      const std::string run_file = run_dir + "/point.toml";
      sweep::write_if_changed(run_file, fmt::format("# oscillon sweep {}: point {} ({})\n", sweep_.source, p.name,
                                                    sweep_.describe(i)) +
                                            p.config_toml);
      args.insert(args.end(), {"run", run_file, "-o", run_dir, "-q"});
      how = "run";
      if (state == PointState::Fresh) {
        args.push_back("--force");
        how = "run --force";
      }
    } else {
      args.insert(args.end(), {"resume", run_dir, "-q"});
      how = "resume";
    }

    const std::string log_path = dir_.point_log(p.name);
    const int log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log_fd < 0)
      return give_up({i, Result::Error, 0, fmt::format("cannot open {}: {}", log_path, std::strerror(errno))});
    std::string header = "### " + timestamp() + " ";
    for (const auto& a : args) header += shell_quote(a) + " ";
    header.back() = '\n';
    (void)!::write(log_fd, header.data(), header.size());

    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);

    // SIGINT/SIGTERM are blocked around fork so that the child cannot run our handler; the
    // child restores the default actions before it unblocks them (a stop request that arrives
    // before oscillon has installed its own handler ends the child: it is then started afresh).
    sigset_t block, old;
    sigemptyset(&block);
    sigaddset(&block, SIGINT);
    sigaddset(&block, SIGTERM);
    sigprocmask(SIG_BLOCK, &block, &old);
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::setpgid(0, 0);
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(kExitStopped);
      if (null_fd >= 0) ::dup2(null_fd, 0);
      ::dup2(log_fd, 1);
      ::dup2(log_fd, 2);
      ::fcntl(lock_fd, F_SETFD, 0);  // the child keeps the lock for as long as it lives
      ::signal(SIGINT, SIG_DFL);
      ::signal(SIGTERM, SIG_DFL);
      sigset_t none;
      sigemptyset(&none);
      sigprocmask(SIG_SETMASK, &none, nullptr);
      ::execv(argv[0], argv.data());
      const std::string msg = fmt::format("oscillon sweep: cannot run {}: {}\n", argv[0], std::strerror(errno));
      (void)!::write(2, msg.data(), msg.size());
      ::_exit(127);
    }
    const int fork_errno = errno;
    sigprocmask(SIG_SETMASK, &old, nullptr);
    ::close(log_fd);
    if (null_fd >= 0) ::close(null_fd);
    if (pid < 0) return give_up({i, Result::Error, 0, fmt::format("fork failed: {}", std::strerror(fork_errno))});
    children_.push_back({i, pid, Clock::now(), lock_fd});
    return Started{i, how};
  }

  // The points whose process has ended since the last call.
  std::vector<Outcome> reap() {
    std::vector<Outcome> out;
    for (auto it = children_.begin(); it != children_.end();) {
      int status = 0;
      const pid_t r = ::waitpid(it->pid, &status, WNOHANG);
      if (r == 0 || (r < 0 && errno == EINTR)) {
        ++it;
        continue;
      }
      const double wall = std::chrono::duration<double>(Clock::now() - it->start).count();
      const int rc = r < 0 ? -1 : WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      const int signal = r > 0 && WIFSIGNALED(status) ? WTERMSIG(status) : 0;
      ::close(it->lock_fd);
      out.push_back(classify(it->point, rc, signal, wall));
      it = children_.erase(it);
    }
    return out;
  }

  std::string point_dir(std::size_t i) const { return dir_.point(sweep_.points.at(i).name); }

  // How point i will be started as its directory stands: "run", "run --force" or "resume".
  std::string expected_start(std::size_t i) const {
    switch (sweep::point_state(dir_.point(sweep_.points.at(i).name))) {
      case PointState::Absent: return "run";
      case PointState::Fresh: return "run --force";
      default: return "resume";
    }
  }

  // What the files say about a point that failed or could not run.
  std::string failure_message(std::size_t i, Result r) const {
    const std::string name = sweep_.points.at(i).name;
    const std::string run_dir = dir_.point(name);
    if (r == Result::Failed || r == Result::WasFailed) return last_line(run_dir + "/log.txt");
    std::string msg = last_line(dir_.point_log(name));
    return msg.empty() ? last_line(run_dir + "/log.txt") : msg;
  }

  // Sends `sig` to every running point.
  void signal_all(int sig) {
    stopping_ = true;
    for (const Child& c : children_) ::kill(c.pid, sig);
  }

 private:
  struct Child {
    std::size_t point;
    pid_t pid;
    Clock::time_point start;
    int lock_fd;
  };

  // rc: the exit status, 128 + the signal's number for a process killed by `signal` (else 0).
  Outcome classify(std::size_t i, int rc, int signal, double wall) const {
    const std::string name = sweep_.points[i].name;
    const std::string run_dir = dir_.point(name);
    const PointState state = sweep::point_state(run_dir);
    if (rc == kExitOk && state == PointState::Finished)
      return {i, Result::Finished, wall, sweep::point_settle(run_dir)};  // message: the settle rule's verdict
    if (state == PointState::Failed) return {i, Result::Failed, wall, last_line(run_dir + "/log.txt")};
    if (rc == kExitStopped || (stopping_ && (rc == 130 || rc == 128 + SIGTERM || rc == 128 + SIGINT)))
      return {i, Result::Stopped, wall, {}};
    std::string msg = last_line(dir_.point_log(name));
    if (msg.empty()) msg = last_line(run_dir + "/log.txt");
    const char* abbrev = signal != 0 ? ::sigabbrev_np(signal) : nullptr;
    const std::string how = signal == 0        ? fmt::format("exit status {}", rc)
                            : abbrev != nullptr ? fmt::format("killed by SIG{}", abbrev)
                                                : fmt::format("killed by signal {}", signal);
    return {i, Result::Error, wall, fmt::format("{}{}", how, msg.empty() ? "" : ": " + msg)};
  }

  const Sweep& sweep_;
  const SweepDirectory& dir_;
  std::string exe_;
  std::vector<Child> children_;
  bool stopping_ = false;
};

// ---- counting and the lines about points -------------------------------------------------------

class Tally {
 public:
  Tally(const Sweep& sweep, Reporter& report, std::size_t total, std::size_t parallel)
      : sweep_(sweep), report_(report), total_(total), parallel_(std::max<std::size_t>(parallel, 1)) {}

  void started(std::size_t point, const std::string& how, const std::string& where, std::size_t running) {
    report_(fmt::format("[{}/{}] start  {}  {}: {}{}  ({} running)", settled(), total_, sweep_.points[point].name,
                        sweep_.describe(point), how, where, running));
  }

  // running_elapsed: seconds the points still running have run (for the ETA).
  void outcome(const Outcome& o, const std::string& where, double running_elapsed = 0) {
    const std::string& name = sweep_.points[o.point].name;
    switch (o.result) {
      case Result::Finished:
        ++finished_;
        walls_.push_back(o.wall);
        report_(fmt::format("[{}/{}] done   {}  {}: finished in {}{}{}{}", settled(), total_, name,
                            sweep_.describe(o.point), duration(o.wall), o.message.empty() ? "" : ", " + o.message, where,
                            eta(running_elapsed)));
        break;
      case Result::WasFinished:
        ++finished_;
        break;
      case Result::Failed:
      case Result::WasFailed:
        ++failed_;
        report_(fmt::format("[{}/{}] FAIL   {}  {}: {}{} (not retried: a resumed run would fail the same way; "
                            "delete its directory to start it again){}",
                            settled(), total_, name, sweep_.describe(o.point),
                            o.result == Result::WasFailed ? "failed in an earlier session" : "the run failed",
                            o.message.empty() ? "" : ": " + o.message, where));
        break;
      case Result::Error:
        ++errors_;
        report_(fmt::format("[{}/{}] ERROR  {}  {}: {}{}", settled(), total_, name, sweep_.describe(o.point),
                            o.message, where));
        break;
      case Result::Stopped:
        ++stopped_;
        report_(fmt::format("[{}/{}] stop   {}  {}: stopped after {} (resumable){}", settled(), total_, name,
                            sweep_.describe(o.point), duration(o.wall), where));
        break;
      case Result::Returned:
        break;
      case Result::Busy:
        if (waiting_.insert(o.point).second)
          report_(fmt::format("[{}/{}] wait   {}: another process is running it (it holds {}); trying again "
                              "until it is free",
                              settled(), total_, name, "points/" + name + "/sweep.lock"));
        break;
    }
  }

  std::size_t settled() const { return finished_ + failed_ + errors_; }
  std::size_t finished() const { return finished_; }
  std::size_t failed() const { return failed_ + errors_; }
  std::size_t stopped() const { return stopped_; }

 private:
  std::string eta(double running_elapsed) const {
    if (walls_.empty()) return "";
    double mean = 0;
    for (double w : walls_) mean += w;
    mean /= static_cast<double>(walls_.size());
    const double left = static_cast<double>(total_ - settled()) * mean - running_elapsed;
    if (total_ == settled()) return "";
    return fmt::format("; ETA {}", duration(std::max(0.0, left) / static_cast<double>(parallel_)));
  }

  const Sweep& sweep_;
  Reporter& report_;
  std::size_t total_, parallel_;
  std::size_t finished_ = 0, failed_ = 0, errors_ = 0, stopped_ = 0;
  std::vector<double> walls_;
  std::set<std::size_t> waiting_;
};

// Points to do, each with the earliest time it may be tried (a busy point waits a second).
class Queue {
 public:
  explicit Queue(const std::vector<std::size_t>& points) {
    for (std::size_t p : points) items_.push_back({p, Clock::now()});
  }
  bool empty() const { return items_.empty(); }
  std::optional<std::size_t> next_ready() {
    const auto now = Clock::now();
    for (auto it = items_.begin(); it != items_.end(); ++it)
      if (it->second <= now) {
        const std::size_t p = it->first;
        items_.erase(it);
        return p;
      }
    return std::nullopt;
  }
  void retry_later(std::size_t p) { items_.push_back({p, Clock::now() + std::chrono::seconds(1)}); }

 private:
  std::deque<std::pair<std::size_t, Clock::time_point>> items_;
};

struct RunTotals {
  bool stopped = false;  // a stop was requested
};

// Handles a newly arrived signal: the first stops the points (SIGTERM), later ones end them
// (SIGINT). Returns true when a signal arrived since the last call.
bool forward_signals(int& handled, PointRunner& runner, Reporter& report) {
  const int now = g_signals.load();
  if (now == handled) return false;
  if (handled == 0)
    report("signal: stopping the running points at their next cycle boundary (a second signal stops them at once)");
  handled = now;
  runner.signal_all(now == 1 ? SIGTERM : SIGINT);
  return true;
}

// The points of `todo`, `jobs` at a time, in this process.
RunTotals run_local(PointRunner& runner, Queue& queue, std::size_t jobs, Tally& tally, Reporter& report) {
  int handled = 0;
  RunTotals totals;
  for (;;) {
    forward_signals(handled, runner, report);
    const bool stopping = handled > 0;
    while (!stopping && runner.running() < jobs) {
      const auto p = queue.next_ready();
      if (!p) break;
      auto r = runner.start(*p);
      if (const auto* s = std::get_if<Started>(&r)) {
        tally.started(s->point, s->how, "", runner.running());
      } else {
        const Outcome& o = std::get<Outcome>(r);
        if (o.result == Result::Busy) queue.retry_later(o.point);
        tally.outcome(o, "", 0);
      }
    }
    for (const Outcome& o : runner.reap()) {
      double elapsed = 0;
      for (std::size_t q : runner.running_points()) elapsed += runner.elapsed(q);
      tally.outcome(o, "", elapsed);
    }
    if (runner.running() == 0 && (stopping || queue.empty())) {
      totals.stopped = stopping;
      return totals;
    }
    nap(0.05);
  }
}

// ---- MPI -------------------------------------------------------------------------------------------

// The number of processes of the parallel job this process was started in (mpirun, srun), or 0
// when it was not started by an MPI launcher.
int launcher_size() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "PMI_SIZE", "MPI_LOCALNRANKS"}) {
    if (const char* v = std::getenv(var)) return std::max(1, std::atoi(v));
  }
  if (std::getenv("PMIX_RANK") != nullptr || std::getenv("PMI_RANK") != nullptr) return 1;
  return 0;
}

#ifdef OSC_HAVE_MPI
constexpr int kTagReport = 1;  // worker -> 0: {point or -1, result, wall, worker was signalled}
constexpr int kTagWork = 2;    // 0 -> worker: point, or -1: no more work
constexpr int kTagStop = 3;    // 0 -> worker: stop your point (SIGTERM; a second: SIGINT)

struct Mpi {
  bool active = false;
  int rank = 0, size = 1;
  Mpi() = default;
  Mpi(const Mpi&) = delete;
  Mpi& operator=(const Mpi&) = delete;
  ~Mpi() {
    if (active) MPI_Finalize();
  }
};

// Waits for a request without spinning (MPI implementations busy-poll in blocking calls).
void wait_for(MPI_Request& req) {
  for (;;) {
    int done = 0;
    MPI_Test(&req, &done, MPI_STATUS_IGNORE);
    if (done) return;
    nap(0.005);
  }
}

// A barrier that sleeps while it waits.
void quiet_barrier() {
  MPI_Request req;
  MPI_Ibarrier(MPI_COMM_WORLD, &req);
  wait_for(req);
}

void send_report(const Outcome* o, bool signalled) {
  double msg[4] = {-1.0, 0.0, 0.0, signalled ? 1.0 : 0.0};
  if (o != nullptr) {
    msg[0] = static_cast<double>(o->point);
    msg[1] = static_cast<double>(static_cast<int>(o->result));
    msg[2] = o->wall;
  }
  MPI_Send(msg, 4, MPI_DOUBLE, 0, kTagReport, MPI_COMM_WORLD);
}

// Rank > 0: asks rank 0 for points and runs them one at a time until told there are no more.
// A stop request, from a signal here or from rank 0, is forwarded once as SIGTERM; a second
// request of the same kind as SIGINT.
void mpi_worker(PointRunner& runner) {
  int level = 0;           // 0 running, 1 SIGTERM sent, 2 SIGINT sent
  int stops_received = 0;  // kTagStop messages
  const auto update = [&] {
    const int wanted = std::max(std::min(g_signals.load(), 2), std::min(stops_received, 2));
    if (wanted > level) {
      level = wanted;
      runner.signal_all(level == 1 ? SIGTERM : SIGINT);
    }
  };
  send_report(nullptr, false);
  for (;;) {
    long long point = -1;
    MPI_Request req;
    MPI_Irecv(&point, 1, MPI_LONG_LONG, 0, kTagWork, MPI_COMM_WORLD, &req);
    wait_for(req);
    if (point < 0) break;
    if (g_signals.load() > 0) {  // stopping: hand the point back unstarted
      Outcome o{static_cast<std::size_t>(point), Result::Returned, 0, {}};
      send_report(&o, true);
      continue;
    }
    auto r = runner.start(static_cast<std::size_t>(point));
    if (auto* o = std::get_if<Outcome>(&r)) {
      send_report(o, false);
      continue;
    }
    std::optional<Outcome> done;
    while (!done) {
      int flag = 0;
      MPI_Iprobe(0, kTagStop, MPI_COMM_WORLD, &flag, MPI_STATUS_IGNORE);
      if (flag) {
        int dummy = 0;
        MPI_Recv(&dummy, 1, MPI_INT, 0, kTagStop, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        ++stops_received;
      }
      update();
      for (const Outcome& o : runner.reap()) done = o;
      if (!done) nap(0.05);
    }
    send_report(&*done, g_signals.load() > 0);
  }
  for (;;) {  // stop messages that crossed our last report
    int flag = 0;
    MPI_Iprobe(0, kTagStop, MPI_COMM_WORLD, &flag, MPI_STATUS_IGNORE);
    if (!flag) break;
    int dummy = 0;
    MPI_Recv(&dummy, 1, MPI_INT, 0, kTagStop, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  }
}

// Rank 0: hands out points on request and runs points itself in between.
RunTotals mpi_dispatcher(PointRunner& runner, Queue& queue, int size, Tally& tally, Reporter& report) {
  RunTotals totals;
  int stop_level = 0;  // 0 running; 1 stopping (SIGTERM sent); 2 SIGINT sent
  std::map<int, std::pair<std::size_t, Clock::time_point>> busy;  // worker rank -> its point, since
  std::vector<int> idle;            // workers waiting for an answer
  std::set<int> active;             // workers not yet told "no more work"
  for (int r = 1; r < size; ++r) active.insert(r);
  const auto rank_name = [](int r) { return fmt::format(" on rank {}", r); };
  const auto elapsed_running = [&] {  // seconds the running points have run so far
    double sum = 0;
    for (std::size_t q : runner.running_points()) sum += runner.elapsed(q);
    for (const auto& [worker, what] : busy)
      sum += std::chrono::duration<double>(Clock::now() - what.second).count();
    return sum;
  };

  const auto escalate = [&](int level) {
    if (level <= stop_level) return;
    if (stop_level == 0)
      report("signal: stopping the running points at their next cycle boundary (a second signal stops them at once)");
    stop_level = level;
    runner.signal_all(level == 1 ? SIGTERM : SIGINT);
    for (const auto& [worker, what] : busy) {
      (void)what;
      int one = 1;
      MPI_Send(&one, 1, MPI_INT, worker, kTagStop, MPI_COMM_WORLD);
    }
  };

  for (;;) {
    bool acted = false;
    escalate(std::min(g_signals.load(), 2));  // signals here: the first stops, a second ends
    // Reports from workers.
    for (;;) {
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(MPI_ANY_SOURCE, kTagReport, MPI_COMM_WORLD, &flag, &st);
      if (!flag) break;
      acted = true;
      double msg[4];
      MPI_Recv(msg, 4, MPI_DOUBLE, st.MPI_SOURCE, kTagReport, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      const int worker = st.MPI_SOURCE;
      busy.erase(worker);
      if (msg[0] >= 0) {
        Outcome o{static_cast<std::size_t>(msg[0]), static_cast<Result>(static_cast<int>(msg[1])), msg[2], {}};
        if (o.result == Result::Failed || o.result == Result::WasFailed || o.result == Result::Error)
          o.message = runner.failure_message(o.point, o.result);  // from the files (a shared file system)
        if (o.result == Result::Finished) o.message = sweep::point_settle(runner.point_dir(o.point));
        if (o.result == Result::Busy) queue.retry_later(o.point);
        tally.outcome(o, rank_name(worker), elapsed_running());
      }
      if (msg[3] != 0.0) escalate(1);  // a worker was signalled: the whole sweep stops
      idle.push_back(worker);
    }
    // Answers to idle workers.
    for (auto it = idle.begin(); it != idle.end();) {
      const int worker = *it;
      long long point = -1;
      if (stop_level == 0) {
        std::optional<std::size_t> p;
        while ((p = queue.next_ready())) {  // a point that has ended meanwhile is not sent
          const PointState state = sweep::point_state(runner.point_dir(*p));
          if (state != PointState::Finished && state != PointState::Failed) break;
          tally.outcome({*p, state == PointState::Finished ? Result::WasFinished : Result::WasFailed, 0,
                         runner.failure_message(*p, Result::WasFailed)},
                        "", 0);
        }
        if (p)
          point = static_cast<long long>(*p);
        else if (!queue.empty()) {  // only points that wait for their lock: ask again later
          ++it;
          continue;
        }
      }
      MPI_Send(&point, 1, MPI_LONG_LONG, worker, kTagWork, MPI_COMM_WORLD);
      acted = true;
      if (point >= 0) {
        busy[worker] = {static_cast<std::size_t>(point), Clock::now()};
        tally.started(static_cast<std::size_t>(point), runner.expected_start(static_cast<std::size_t>(point)),
                      rank_name(worker), busy.size() + runner.running());
      } else {
        active.erase(worker);
      }
      it = idle.erase(it);
    }
    // Rank 0's own point.
    if (stop_level == 0 && runner.running() == 0) {
      if (const auto p = queue.next_ready()) {
        acted = true;
        auto r = runner.start(*p);
        if (const auto* s = std::get_if<Started>(&r)) {
          tally.started(s->point, s->how, rank_name(0), busy.size() + runner.running());
        } else {
          const Outcome& o = std::get<Outcome>(r);
          if (o.result == Result::Busy) queue.retry_later(o.point);
          tally.outcome(o, rank_name(0), 0);
        }
      }
    }
    for (const Outcome& o : runner.reap()) {
      acted = true;
      tally.outcome(o, rank_name(0), elapsed_running());
    }
    if (active.empty() && runner.running() == 0 && (stop_level > 0 || queue.empty())) break;
    if (!acted) nap(0.02);
  }
  totals.stopped = stop_level > 0;
  return totals;
}
#endif

// ---- the directory -----------------------------------------------------------------------------

// sweep.toml, points.csv, points/ and logs/; refuses a directory whose points hold other runs.
void prepare_directory(const Sweep& sweep, const SweepDirectory& dir) {
  fs::create_directories(dir.points());
  fs::create_directories(dir.logs());
  std::vector<std::string> mismatched;
  for (const sweep::Point& p : sweep.points) {
    const std::string config = dir.point(p.name) + "/config.toml";
    std::error_code ec;
    if (!fs::exists(config, ec)) continue;
    std::string held;
    try {
      held = io::read_file(config);
    } catch (const std::exception&) {
    }
    if (held != p.config_toml) mismatched.push_back(p.name);
  }
  if (!mismatched.empty()) {
    std::string list;
    for (std::size_t k = 0; k < mismatched.size() && k < 8; ++k) list += (k ? ", " : "") + mismatched[k];
    if (mismatched.size() > 8) list += ", ...";
    throw io::ConfigError(fmt::format(
        "{} holds runs that are not the points of {}: the config.toml of point{} {} ({} in all) differs "
        "(the sweep file changed since they ran). Use another -o DIR, or delete those point directories to redo "
        "them",
        dir.dir, sweep.source, mismatched.size() == 1 ? "" : "s", list, mismatched.size()));
  }
  sweep::write_if_changed(dir.sweep_toml(), sweep.text);
  sweep::write_if_changed(dir.points_csv(), sweep::points_csv(sweep));
}

// phase-diagram.png and wavelength.png by python/plot_sweep.py (Debian's /usr/bin/python3, or
// $OSCILLON_PYTHON); output in logs/plot.log. Failure is reported, not fatal.
void make_plots(const SweepDirectory& dir, Reporter& report) {
  const std::string script = find_python_script("plot_sweep.py");
  const std::string python = python_interpreter();
  if (script.empty() || !fs::exists(python)) {
    report(fmt::format("pictures: not made ({} not found); make them with: /usr/bin/python3 python/plot_sweep.py {}",
                       script.empty() ? "python/plot_sweep.py" : python, dir.dir));
    return;
  }
  const std::string log_path = dir.logs() + "/plot.log";
  const int log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  std::vector<std::string> args{python, script, dir.dir};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (log_fd >= 0) {
      ::dup2(log_fd, 1);
      ::dup2(log_fd, 2);
    }
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  if (log_fd >= 0) ::close(log_fd);
  int status = 0;
  while (pid > 0 && ::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (pid > 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    report(fmt::format("wrote {} and {}", dir.phase_diagram(), dir.wavelength_plot()));
  } else {
    const std::string why = last_line(log_path);
    report(fmt::format("pictures: {} failed{} (see {})", script, why.empty() ? "" : ": " + why, log_path));
  }
}

void write_summary(const Sweep& sweep, const SweepDirectory& dir, Reporter& report) {
  const auto rows = sweep::summarize(sweep, dir);
  io::atomic_write_file(dir.summary_csv(), sweep::summary_csv(sweep, rows));
  sweep::write_summary_h5(dir.summary_h5(), sweep, rows);
  std::size_t measured = 0;
  for (const auto& r : rows) measured += r.frames > 0 ? 1 : 0;
  report(fmt::format("wrote {} and {} ({} points, {} with measurements)", dir.summary_csv(), dir.summary_h5(),
                     rows.size(), measured));
}

void write_slurm_script(const Sweep& sweep, const SweepDirectory& dir, Reporter& report) {
  const std::string abs_dir = fs::absolute(dir.dir).lexically_normal().string();
  const std::string exe = self_exe();
  const std::string cwd = fs::current_path().string();
  const std::string sweep_file = abs_dir + "/sweep.toml";
  const std::size_t n = sweep.points.size();
  std::string job = fs::path(sweep.source).stem().string();
  std::replace_if(job.begin(), job.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_'; }, '_');
  const std::string point_cmd = fmt::format("{} sweep {} -o {} --point \"$SLURM_ARRAY_TASK_ID\"", shell_quote(exe),
                                            shell_quote(sweep_file), shell_quote(abs_dir));
  const std::string summary_cmd = fmt::format("{} sweep {} -o {} --summary-only", shell_quote(exe),
                                              shell_quote(sweep_file), shell_quote(abs_dir));
  std::string s;
  s += "#!/bin/bash\n";
  s += fmt::format("# oscillon sweep {} as a Slurm job array: one task per point ({} points).\n", sweep.source, n);
  s += "# Written by `oscillon sweep --slurm`. Submit it with\n";
  s += fmt::format("#   sbatch {}\n", shell_quote(abs_dir + "/sweep.slurm"));
  s += "# Each task runs one point: a finished point is skipped, an interrupted one resumed, so the same\n";
  s += "# script can simply be submitted again after a time limit or a failure of the cluster.\n";
  s += "# When every task has ended, make the summary table and pictures with\n";
  s += fmt::format("#   {}\n", summary_cmd);
  s += "# or chain it to the array:  sbatch --dependency=afterany:<array job id> --wrap \"<that command>\"\n";
  s += "# The sweep directory must be on a file system that every node sees.\n";
  s += fmt::format("#SBATCH --job-name=oscillon-{}\n", job);
  s += fmt::format("#SBATCH --array=0-{}\n", n - 1);
  s += "#SBATCH --ntasks=1\n";
  s += "#SBATCH --cpus-per-task=1\n";
  s += fmt::format("#SBATCH --output={}/logs/slurm-%A_%a.out\n", abs_dir);
  s += "# SIGTERM 5 minutes before the time limit: the point writes a checkpoint and stops (resumable).\n";
  s += "#SBATCH --signal=B:TERM@300\n";
  s += "##SBATCH --time=24:00:00        # your cluster's limit for one point\n";
  s += "##SBATCH --array=0-" + fmt::format("{}", n - 1) + "%50   # at most 50 tasks at once\n";
  s += fmt::format("cd {} || exit 1\n", shell_quote(cwd));
  s += "exec " + point_cmd + "\n";
  io::atomic_write_file(dir.slurm(), s);
  ::chmod(dir.slurm().c_str(), 0755);
  report(fmt::format("wrote {}: {} array tasks, one per point. Submit: sbatch {}; afterwards: {}", dir.slurm(), n,
                     dir.slurm(), summary_cmd));
}

void print_points(const Sweep& sweep, const SweepDirectory& dir) {
  std::map<std::string, std::size_t> states;
  fmt::print("# {}: {} point{} in {}\n", sweep.source, sweep.points.size(), sweep.points.size() == 1 ? "" : "s",
             dir.dir);
  for (const sweep::Axis& a : sweep.axes)
    fmt::print("#   axis {} = {} ({} value{})\n", a.key, a.spec, a.values.size(), a.values.size() == 1 ? "" : "s");
  fmt::print("point\tstate\t");
  for (std::size_t a = 0; a < sweep.axes.size(); ++a) fmt::print("{}{}", a ? "\t" : "", sweep.axes[a].key);
  fmt::print("\n");
  for (const sweep::Point& p : sweep.points) {
    const std::string state = sweep::to_string(sweep::point_state(dir.point(p.name)));
    ++states[state];
    fmt::print("{}\t{}\t", p.name, state);
    for (std::size_t a = 0; a < sweep.axes.size(); ++a)
      fmt::print("{}{}", a ? "\t" : "", sweep.axes[a].labels[p.value_index[a]]);
    fmt::print("\n");
  }
  std::string counts;
  for (const auto& [state, k] : states) counts += fmt::format("{}{} {}", counts.empty() ? "" : ", ", k, state);
  fmt::print("# {}\n", counts);
}

std::string default_dir(const std::string& sweep_file) { return "runs/" + fs::path(sweep_file).stem().string(); }

int exit_status(const RunTotals& totals, const Tally& tally, std::size_t total) {
  if (tally.finished() == total) return kExitOk;
  if (totals.stopped) return kExitStopped;
  return kExitError;
}

}  // namespace

int check_sweep_command(const std::string& sweep_file, const std::vector<std::string>& overrides, bool full) {
  if (!overrides.empty())
    throw io::ConfigError(fmt::format("--set {}: a sweep file's runs are changed in its [base] table and [axes], not "
                                      "with --set",
                                      overrides.front()),
                          "");
  const Sweep sweep = sweep::load_sweep_file(sweep_file);
  for (const auto& w : sweep.warnings) fmt::print(stderr, "warning: {}\n", w);
  const sweep::Point& first = sweep.points.front();
  if (full) {
    fmt::print("# sweep file {}: point {} ({}), resolved:\n{}", sweep.source, first.name, sweep.describe(0),
               first.config_toml);
    return kExitOk;
  }
  fmt::print("# sweep file {}: {} point{}, every one checked\n", sweep.source, sweep.points.size(),
             sweep.points.size() == 1 ? "" : "s");
  for (const sweep::Axis& a : sweep.axes)
    fmt::print("#   axis {} = {}: {} value{} ({})\n", a.key, a.spec, a.values.size(), a.values.size() == 1 ? "" : "s",
               [&] {
                 std::string v;
                 for (std::size_t k = 0; k < a.labels.size(); ++k) {
                   if (k == 12 && a.labels.size() > 14) {
                     v += fmt::format(", ... {}", a.labels.back());
                     break;
                   }
                   v += (k ? ", " : "") + a.labels[k];
                 }
                 return v;
               }());
  fmt::print("{}", run_summary(first.config, fmt::format("point {} ({})", first.name, sweep.describe(0))));
  // The whole sweep: the same estimate, point by point.
  double collisions = 0, core_seconds = 0, lo = 0, hi = 0;
  std::size_t lo_i = 0, hi_i = 0;
  for (std::size_t i = 0; i < sweep.points.size(); ++i) {
    const CostEstimate c = estimate_cost(sweep.points[i].config);
    collisions += c.collisions;
    core_seconds += c.core_seconds;
    if (i == 0 || c.core_seconds < lo) lo = c.core_seconds, lo_i = i;
    if (i == 0 || c.core_seconds > hi) hi = c.core_seconds, hi_i = i;
  }
  fmt::print("sweep      about {:.2g} collisions, {:.3g} core-hours for the {} points at their caps, by the same "
             "estimate\n           (from {:.2g} core-hours at {} to {:.2g} at {});\n"
             "           with -j N on N cores, about 1/N of that in wall time\n",
             collisions, core_seconds / 3600.0, sweep.points.size(), lo / 3600.0, sweep.describe(lo_i), hi / 3600.0,
             sweep.describe(hi_i));
  return kExitOk;
}

int sweep_command(const SweepOptions& o) {
  const int launched = launcher_size();
#ifdef OSC_HAVE_MPI
  Mpi mpi;
  if (launched > 0 && !o.summary_only && !o.slurm && !o.list && o.point < 0) {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SINGLE, &provided);
    mpi.active = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &mpi.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &mpi.size);
  }
  const int rank = mpi.rank, size = mpi.size;
#else
  if (launched > 1 && !o.summary_only && !o.slurm && !o.list && o.point < 0)
    throw io::ConfigError(fmt::format(
        "this oscillon was built without MPI, but it was started as one of {} processes of a parallel job "
        "(mpirun/srun): each would run the whole sweep. Install libopenmpi-dev and rebuild (cmake finds MPI), "
        "or run `oscillon sweep` without mpirun (-j N for N points at once)",
        launched));
  const int rank = 0, size = 1;
#endif

  // Every rank reads the sweep (they all need the points); only rank 0 reports errors.
  Sweep sweep;
  try {
    sweep = sweep::load_sweep_file(o.sweep_file);
  } catch (const io::ConfigError&) {
    if (rank == 0) throw;
    return kExitBadInput;
  }
  const SweepDirectory dir{o.out_dir.empty() ? default_dir(o.sweep_file) : o.out_dir};
  const std::size_t n = sweep.points.size();
  Reporter report(dir.log(), o.quiet, rank == 0);
  if (rank == 0)
    for (const auto& w : sweep.warnings) fmt::print(stderr, "warning: {}\n", w);

  if (o.point >= 0 && static_cast<std::size_t>(o.point) >= n)
    throw io::ConfigError(fmt::format("--point {}: {} has {} point{} (0 to {})", o.point, o.sweep_file, n,
                                      n == 1 ? "" : "s", n - 1),
                          "point");
  if (o.list) {
    print_points(sweep, dir);
    return kExitOk;
  }

  if (rank == 0) {
    try {
      prepare_directory(sweep, dir);
    } catch (...) {
#ifdef OSC_HAVE_MPI
      if (mpi.active) MPI_Abort(MPI_COMM_WORLD, kExitBadInput);
#endif
      throw;
    }
  }
#ifdef OSC_HAVE_MPI
  if (mpi.active) quiet_barrier();
#endif

  if (o.slurm) {
    write_slurm_script(sweep, dir, report);
    return kExitOk;
  }
  if (o.summary_only) {
    write_summary(sweep, dir, report);
    if (!o.no_plots) make_plots(dir, report);
    return kExitOk;
  }

  install_sweep_signal_handlers();
  PointRunner runner(sweep, dir);

  // What there is to do.
  std::vector<std::size_t> todo;
  std::map<PointState, std::size_t> before;
  for (std::size_t i = 0; i < n; ++i) {
    if (o.point >= 0 && i != static_cast<std::size_t>(o.point)) continue;
    todo.push_back(i);
    ++before[sweep::point_state(dir.point(sweep.points[i].name))];
  }
  const std::size_t total = todo.size();
  std::size_t jobs = o.jobs > 0 ? static_cast<std::size_t>(o.jobs) : std::max(1u, std::thread::hardware_concurrency());
  if (o.point >= 0) jobs = 1;
  if (size > 1 && o.jobs > 0 && rank == 0)
    fmt::print(stderr, "warning: -j {} is ignored under MPI: every rank runs one point at a time\n", o.jobs);
  const std::size_t parallel = size > 1 ? static_cast<std::size_t>(size) : std::min(jobs, std::max<std::size_t>(total, 1));

  const auto count = [&](PointState s) { return before.count(s) ? before[s] : 0; };
  report(fmt::format("sweep {}: {} point{}{} in {} ({} finished earlier, {} to resume, {} to run, {} failed earlier), "
                     "{}",
                     sweep.source, total, total == 1 ? "" : "s", o.point >= 0 ? fmt::format(" (point {})", o.point) : "",
                     dir.dir, count(PointState::Finished),
                     count(PointState::Running) + count(PointState::Interrupted) + count(PointState::Stopped),
                     count(PointState::Absent) + count(PointState::Fresh), count(PointState::Failed),
                     size > 1 ? fmt::format("{} MPI ranks, one point each at a time", size)
                              : fmt::format("{} at a time", parallel)));

  // Finished and failed points are settled now; the others are queued.
  Tally tally(sweep, report, total, parallel);
  std::vector<std::size_t> queued;
  for (const std::size_t i : todo) {
    const PointState state = sweep::point_state(dir.point(sweep.points[i].name));
    if (state == PointState::Finished)
      tally.outcome({i, Result::WasFinished, 0, {}}, "", 0);
    else if (state == PointState::Failed)
      tally.outcome({i, Result::WasFailed, 0, runner.failure_message(i, Result::WasFailed)}, "", 0);
    else
      queued.push_back(i);
  }
  Queue queue(queued);
  RunTotals totals;
#ifdef OSC_HAVE_MPI
  if (size > 1) {
    int status = kExitOk;
    try {
      if (rank == 0)
        totals = mpi_dispatcher(runner, queue, size, tally, report);
      else
        mpi_worker(runner);
    } catch (const std::exception& e) {  // the other ranks would wait forever: end them all
      fmt::print(stderr, "oscillon: error on rank {}: {}\n", rank, e.what());
      std::fflush(stderr);
      MPI_Abort(MPI_COMM_WORLD, kExitError);
    }
    if (rank == 0) status = exit_status(totals, tally, total);
    MPI_Request req;
    MPI_Ibcast(&status, 1, MPI_INT, 0, MPI_COMM_WORLD, &req);
    wait_for(req);
    if (rank != 0) {
      quiet_barrier();  // rank 0 writes the summary first
      return status;
    }
    report(fmt::format("{} of {} points finished, {} failed{}", tally.finished(), total, tally.failed(),
                       totals.stopped ? ", stopped by a signal: run the same command again to continue" : ""));
    try {
      write_summary(sweep, dir, report);
      if (!o.no_plots && !totals.stopped && tally.finished() > 0) make_plots(dir, report);
    } catch (const std::exception& e) {
      report(fmt::format("error: the summary could not be written: {}", e.what()));
      status = kExitError;
    }
    quiet_barrier();
    return status;
  }
#endif
  totals = run_local(runner, queue, jobs, tally, report);
  const int status = exit_status(totals, tally, total);
  report(fmt::format("{} of {} point{} finished, {} failed{}", tally.finished(), total, total == 1 ? "" : "s",
                     tally.failed(),
                     totals.stopped && status != kExitOk ? ", stopped by a signal: run the same command again to continue"
                                                         : ""));
  if (o.point >= 0) return status;  // one array task: the summary is made once all are done
  write_summary(sweep, dir, report);
  if (!o.no_plots && !totals.stopped && tally.finished() > 0) make_plots(dir, report);
  return status;
}

}  // namespace osc::app
