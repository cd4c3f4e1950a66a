// oscillon bench: collisions per second on the standard cases (issue: engine benchmark).
// Each case runs in a child process so that its peak memory is its own.
#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "app/commands.hpp"
#include "sim/engine.hpp"
#include "sim/initial.hpp"

namespace osc::app {

namespace {

using Clock = std::chrono::steady_clock;

struct Result {
  std::string name;
  std::int64_t N = 0;
  std::uint64_t collisions = 0, events = 0;
  double wall = 0, per_grain_per_cycle = 0;
  long peak_rss = 0;
  std::size_t engine_bytes = 0;  // the engine's own arrays
};

Material paper_material() { return {0.7, 0.35, 0.5, RestitutionLaw::VelocityDependent, 0.0}; }

// Elastic smooth spheres without gravity in a periodic cube at volume fraction phi.
Result elastic(const std::string& name, std::int64_t n, double phi, double seconds) {
  sim::Geometry g;
  g.Lx = g.Ly = g.Lz = std::cbrt(static_cast<double>(n) * std::numbers::pi / 6.0 / phi);
  g.gravity = 0.0;
  sim::Materials m;
  m.grains = {1.0, -1.0, 0.0, RestitutionLaw::Constant, 0.0};
  sim::Engine e(g, m, physics::Drive(), sim::random_initial_state(g, n, 1, std::sqrt(3.0), 0.0));
  double t = 0;
  while (e.counters().pair < static_cast<std::uint64_t>(20 * n)) e.advance_to(t += 0.05);  // melt the lattice
  e.synchronize();
  const auto c0 = e.counters();
  const auto start = Clock::now();
  double wall = 0;
  for (int k = 1; wall < seconds; ++k) {
    e.advance_to(t += 0.05);
    if (k % 40 == 0) e.synchronize();  // as a run does at cycle boundaries (re-sorts memory)
    wall = std::chrono::duration<double>(Clock::now() - start).count();
  }
  const auto& c = e.counters();
  Result r{name, n, c.collisions() - c0.collisions(), c.events() - c0.events(), wall, 0, 0};
  r.engine_bytes = e.memory_bytes();
  return r;
}

// A driven layer with the paper's frictional material, measured over whole cycles.
Result layer(const std::string& name, std::int64_t n, double Lx, double Ly, double Gamma, double fstar,
             int warmup, double seconds) {
  sim::Geometry g;
  g.Lx = Lx;
  g.Ly = Ly;
  const double H = static_cast<double>(n) * std::numbers::pi / 6.0 / (0.58 * Lx * Ly);
  const double f = fstar / std::sqrt(H), w = 2 * std::numbers::pi * f, A = Gamma / (w * w);
  sim::Materials m{paper_material(), paper_material(), paper_material()};
  sim::Engine e(g, m, physics::Drive(A, f), sim::random_initial_state(g, n, 1, 5.0, A));
  const double T = 1.0 / f;
  auto cycle = [&] {
    e.advance_to(e.time() + T);
    e.rebase_drive(0.0);
    e.synchronize();
  };
  for (int k = 0; k < warmup; ++k) cycle();
  const auto c0 = e.counters();
  const auto start = Clock::now();
  double wall = 0;
  int cycles = 0;
  while (cycles == 0 || wall < seconds) {
    cycle();
    ++cycles;
    wall = std::chrono::duration<double>(Clock::now() - start).count();
  }
  const auto& c = e.counters();
  Result r{name, n, c.collisions() - c0.collisions(), c.events() - c0.events(), wall, 0, 0};
  const double pair = static_cast<double>(c.pair - c0.pair), wallc = static_cast<double>(c.plate - c0.plate);
  r.per_grain_per_cycle = (2 * pair + wallc) / (static_cast<double>(n) * cycles);
  r.engine_bytes = e.memory_bytes();
  return r;
}

nlohmann::json to_json(const Result& r) {
  nlohmann::json j{{"name", r.name},
                   {"N", r.N},
                   {"collisions_per_second", r.wall > 0 ? r.collisions / r.wall : 0.0},
                   {"collisions", r.collisions},
                   {"events_per_collision", r.collisions ? double(r.events) / r.collisions : 0.0},
                   {"wall_seconds", r.wall},
                   {"peak_rss_bytes", r.peak_rss},
                   {"bytes_per_grain", r.N ? double(r.peak_rss) / r.N : 0.0},
                   {"engine_bytes_per_grain", r.N ? double(r.engine_bytes) / r.N : 0.0}};
  if (r.per_grain_per_cycle > 0) j["collisions_per_grain_per_cycle"] = r.per_grain_per_cycle;
  return j;
}

// Runs one case in a child process and returns its result with the child's peak RSS.
Result in_child(const std::function<Result()>& run) {
  int fd[2];
  if (pipe(fd) != 0) throw std::runtime_error("bench: pipe failed");
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    const Result r = run();
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    nlohmann::json j = to_json(r);
    j["peak_rss_bytes"] = static_cast<long>(u.ru_maxrss) * 1024;
    j["events"] = r.events;
    j["per_grain_per_cycle"] = r.per_grain_per_cycle;
    j["engine_bytes"] = r.engine_bytes;
    const std::string s = j.dump();
    if (write(fd[1], s.data(), s.size()) < 0) _exit(1);
    _exit(0);
  }
  close(fd[1]);
  std::string out;
  char buf[4096];
  for (ssize_t k; (k = read(fd[0], buf, sizeof buf)) > 0;) out.append(buf, k);
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || out.empty())
    throw std::runtime_error("bench: a case failed");
  const auto j = nlohmann::json::parse(out);
  Result r;
  r.name = j["name"];
  r.N = j["N"];
  r.collisions = j["collisions"];
  r.events = j["events"];
  r.wall = j["wall_seconds"];
  r.peak_rss = j["peak_rss_bytes"];
  r.per_grain_per_cycle = j["per_grain_per_cycle"];
  r.engine_bytes = j["engine_bytes"];
  return r;
}

}  // namespace

int bench_command(const BenchOptions& o) {
  const double s = o.quick ? std::min(o.seconds, 1.0) : o.seconds;
  const int q = o.quick ? 10 : 1;
  const std::vector<std::pair<std::string, std::function<Result()>>> cases = {
      {"elastic-10k", [&] { return elastic("elastic-10k", 10000 / q, 0.45, s); }},
      {"elastic-100k", [&] { return elastic("elastic-100k", 100000 / q, 0.45, s); }},
      {"layer-quasi2d", [&] { return layer("layer-quasi2d", 8900 / q, 200.0 / q, 10.0, 3.0, 0.3, o.quick ? 2 : 10, s); }},
      {"layer-3d", [&] { return layer("layer-3d", 65500 / (q * q), 100.0 / q, 100.0 / q, 3.0, 0.27, 2, s); }},
  };
  for (const auto& name : o.cases) {
    bool known = false;
    for (const auto& c : cases) known |= c.first == name;
    if (!known) throw std::invalid_argument("unknown benchmark case '" + name + "' (cases: elastic-10k, elastic-100k, layer-quasi2d, layer-3d)");
  }
  nlohmann::json all = nlohmann::json::array();
  if (!o.json)
    fmt::print("{:<15} {:>8} {:>14} {:>12} {:>10} {:>12} {:>14} {:>10}\n", "case", "N", "collisions/s",
               "events/coll", "wall [s]", "rss B/grain", "engine B/grain", "coll/grain/cycle");
  for (const auto& [name, run] : cases) {
    if (!o.cases.empty() && std::find(o.cases.begin(), o.cases.end(), name) == o.cases.end()) continue;
    const Result r = in_child(run);
    const auto j = to_json(r);
    all.push_back(j);
    if (!o.json)
      fmt::print("{:<15} {:>8} {:>14.4g} {:>12.3f} {:>10.2f} {:>12.0f} {:>14.0f} {:>10}\n", name, r.N,
                 j["collisions_per_second"].get<double>(), j["events_per_collision"].get<double>(), r.wall,
                 j["bytes_per_grain"].get<double>(), j["engine_bytes_per_grain"].get<double>(),
                 r.per_grain_per_cycle > 0 ? fmt::format("{:.1f}", r.per_grain_per_cycle) : "-");
    std::fflush(stdout);
  }
  if (o.json) fmt::print("{}\n", all.dump(2));
  return kExitOk;
}

}  // namespace osc::app
