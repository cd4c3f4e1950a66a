// oscillon bench: collisions per second on the standard cases (issue: engine benchmark).
// Each case runs in a child process so that its peak memory is its own.
#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <string>

#include "app/commands.hpp"
#include "io/checkpoint.hpp"
#include "physics/pair_search.hpp"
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
  std::string prepared;          // a case that starts from a prepared state: what was done, where
};

// The CPU's model name (/proc/cpuinfo), or "unknown".
std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
  return "unknown";
}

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
  Result r{name, n, c.collisions() - c0.collisions(), c.events() - c0.events(), wall, 0, 0, 0, {}};
  r.engine_bytes = e.memory_bytes();
  return r;
}

// A driven layer with the paper's frictional material, measured over whole cycles.
struct LayerCase {
  std::string name;
  std::int64_t n;
  double Lx, Ly, Gamma, fstar;
  int warmup;          // cycles from the random state before the measurement
  std::string cache;   // non-empty: the state after the warm-up is kept in this file and reused
};

// The layer's box, materials and drive, and what a prepared state of it is (its description).
struct LayerSetup {
  sim::Geometry g;
  sim::Materials m;
  double A, f;
  std::string what;
};

LayerSetup setup_of(const LayerCase& lc) {
  LayerSetup s;
  s.g.Lx = lc.Lx;
  s.g.Ly = lc.Ly;
  const double H = static_cast<double>(lc.n) * std::numbers::pi / 6.0 / (0.58 * lc.Lx * lc.Ly);
  s.f = lc.fstar / std::sqrt(H);
  const double w = 2 * std::numbers::pi * s.f;
  s.A = lc.Gamma / (w * w);
  s.m = {paper_material(), paper_material(), paper_material()};
  s.what = fmt::format(
      "oscillon bench {}: N = {}, {} x {} sigma periodic, Gamma = {}, f* = {}, paper materials, random "
      "state (seed 1, speed 5) after {} cycles",
      lc.name, lc.n, lc.Lx, lc.Ly, lc.Gamma, lc.fstar, lc.warmup);
  return s;
}

// Whole drive cycles, each ended as a run ends it (the drive rebased, the engine synchronised).
void whole_cycles(sim::Engine& e, double f, int cycles) {
  for (int k = 0; k < cycles; ++k) {
    e.advance_to(e.time() + 1.0 / f);
    e.rebase_drive(0.0);
    e.synchronize();
  }
}

// Whether lc.cache holds the prepared state of lc.
bool prepared(const LayerCase& lc) {
  if (!std::filesystem::exists(lc.cache)) return false;
  try {
    const io::Checkpoint ck = io::read_checkpoint(lc.cache);
    return ck.config_toml == setup_of(lc).what && static_cast<std::int64_t>(ck.state.r.size()) == lc.n;
  } catch (const std::exception&) {
    return false;
  }
}

// The random state after lc.warmup cycles, written to lc.cache (atomically).
Result prepare_layer(const LayerCase& lc) {
  const LayerSetup s = setup_of(lc);
  sim::Engine e(s.g, s.m, physics::Drive(s.A, s.f), sim::random_initial_state(s.g, lc.n, 1, 5.0, s.A));
  whole_cycles(e, s.f, lc.warmup);
  std::filesystem::create_directories(std::filesystem::path(lc.cache).parent_path());
  io::write_checkpoint(lc.cache, io::capture(e, sim::RunPosition{}, s.what));
  Result r;
  r.name = lc.name;
  return r;
}

Result layer(const LayerCase& lc, double seconds) {
  const auto [g, m, A, f, what] = setup_of(lc);
  std::optional<sim::Engine> engine;
  std::string origin;
  if (!lc.cache.empty()) {
    // Prepared by prepare_layer() in an earlier child (its memory is not this measurement's).
    io::Checkpoint ck = io::read_checkpoint(lc.cache);
    if (ck.config_toml != what || static_cast<std::int64_t>(ck.state.r.size()) != lc.n)
      throw std::runtime_error("bench: " + lc.cache + " holds another prepared state");
    engine.emplace(io::restore_engine(std::move(ck), g, m));
    origin = "started from the prepared state " + lc.cache;
  } else {
    engine.emplace(g, m, physics::Drive(A, f), sim::random_initial_state(g, lc.n, 1, 5.0, A));
    whole_cycles(*engine, f, lc.warmup);
  }
  sim::Engine& e = *engine;
  const auto c0 = e.counters();
  const auto start = Clock::now();
  double wall = 0;
  int cycles = 0;
  while (cycles == 0 || wall < seconds) {
    whole_cycles(e, f, 1);
    ++cycles;
    wall = std::chrono::duration<double>(Clock::now() - start).count();
  }
  const auto& c = e.counters();
  Result r{lc.name, lc.n, c.collisions() - c0.collisions(), c.events() - c0.events(), wall, 0, 0, 0, {}};
  const double pair = static_cast<double>(c.pair - c0.pair), wallc = static_cast<double>(c.plate - c0.plate);
  r.per_grain_per_cycle = (2 * pair + wallc) / (static_cast<double>(lc.n) * cycles);
  r.engine_bytes = e.memory_bytes();
  r.prepared = origin;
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
                   {"engine_bytes_per_grain", r.N ? double(r.engine_bytes) / r.N : 0.0},
                   {"cpu", cpu_model()},
                   {"instruction_set", physics::pair_search_instruction_set()}};
  if (r.per_grain_per_cycle > 0) j["collisions_per_grain_per_cycle"] = r.per_grain_per_cycle;
  if (!r.prepared.empty()) j["prepared_state"] = r.prepared;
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
  if (j.contains("prepared_state")) r.prepared = j["prepared_state"];
  return r;
}

}  // namespace

int bench_command(const BenchOptions& o) {
  const double s = o.quick ? std::min(o.seconds, 1.0) : o.seconds;
  const int q = o.quick ? 10 : 1;
  // The paper's Fig. 3 layer is prepared once (a few minutes) and kept next to the binary.
  const std::string cache_dir =
      o.cache_dir.empty() ? std::filesystem::read_symlink("/proc/self/exe").parent_path().string() : o.cache_dir;
  const LayerCase quasi2d{"layer-quasi2d", 8900 / q, 200.0 / q, 10.0, 3.0, 0.3, o.quick ? 2 : 10, ""};
  const LayerCase layer3d{"layer-3d", 65500 / (q * q), 100.0 / q, 100.0 / q, 3.0, 0.27, 2, ""};
  const LayerCase paper{"layer-paper", 181390 / (q * q), 200.0 / q, 200.0 / q, 3.0, 0.27, o.quick ? 1 : 2,
                        fmt::format("{}/bench-cache/layer-paper{}.state", cache_dir, o.quick ? "-quick" : "")};
  const std::vector<std::pair<std::string, std::function<Result()>>> cases = {
      {"elastic-10k", [&] { return elastic("elastic-10k", 10000 / q, 0.45, s); }},
      {"elastic-100k", [&] { return elastic("elastic-100k", 100000 / q, 0.45, s); }},
      {"layer-quasi2d", [&] { return layer(quasi2d, s); }},
      {"layer-3d", [&] { return layer(layer3d, s); }},
      {"layer-paper", [&] { return layer(paper, s); }},
  };
  for (const auto& name : o.cases) {
    bool known = false;
    for (const auto& c : cases) known |= c.first == name;
    if (!known)
      throw std::invalid_argument("unknown benchmark case '" + name +
                                  "' (cases: elastic-10k, elastic-100k, layer-quasi2d, layer-3d, layer-paper)");
  }
  // All cases by default, except layer-paper (minutes: name it).
  auto selected = [&](const std::string& name) {
    if (o.cases.empty()) return name != "layer-paper";
    return std::find(o.cases.begin(), o.cases.end(), name) != o.cases.end();
  };
  nlohmann::json all = nlohmann::json::array();
  if (!o.json)
    fmt::print("{:<15} {:>8} {:>14} {:>12} {:>10} {:>12} {:>14} {:>10}\n", "case", "N", "collisions/s",
               "events/coll", "wall [s]", "rss B/grain", "engine B/grain", "coll/grain/cycle");
  for (const auto& [name, run] : cases) {
    if (!selected(name)) continue;
    std::string note;
    if (name == "layer-paper" && !prepared(paper)) {  // once, in a child of its own
      if (!o.json) fmt::print("layer-paper: preparing the layer ({} cycles from a random state; minutes)...\n", paper.warmup);
      std::fflush(stdout);
      in_child([&] { return prepare_layer(paper); });
      note = "prepared now, cached for later runs; ";
    }
    Result r = in_child(run);
    r.prepared = note + r.prepared;
    const auto j = to_json(r);
    all.push_back(j);
    if (!o.json)
      fmt::print("{:<15} {:>8} {:>14.4g} {:>12.3f} {:>10.2f} {:>12.0f} {:>14.0f} {:>10}\n", name, r.N,
                 j["collisions_per_second"].get<double>(), j["events_per_collision"].get<double>(), r.wall,
                 j["bytes_per_grain"].get<double>(), j["engine_bytes_per_grain"].get<double>(),
                 r.per_grain_per_cycle > 0 ? fmt::format("{:.1f}", r.per_grain_per_cycle) : "-");
    if (!o.json && !r.prepared.empty()) fmt::print("  ({})\n", r.prepared);
    std::fflush(stdout);
  }
  if (o.json) fmt::print("{}\n", all.dump(2));
  else fmt::print("cpu: {}; pair search: {}\n", cpu_model(), physics::pair_search_instruction_set());
  return kExitOk;
}

}  // namespace osc::app
