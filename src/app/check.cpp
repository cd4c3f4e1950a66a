// `oscillon check`'s compact summary: what a user needs to see of a resolved run, and its cost.
#include "app/check.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>
#include <vector>

#include "sim/setup.hpp"

namespace osc::app {

namespace {

// One measured run of paper/REPORT.md's "Runs" table: collisions per grain per cycle = all its
// collisions (pair + plate + wall) / (N cycles); collisions per second = all its collisions over
// its wall time, two runs at a time on this project's 2-core machine (so: per core), with the
// binaries named at the top of the report.
struct CostCalibration {
  const char* run;
  double N, H, fstar;
  bool frictional;
  double collisions_per_grain_cycle;
  double collisions_per_second;
};
constexpr std::array<CostCalibration, 10> kCalibration{{
    {"fig5-frictional", 3938, 10.0, 0.30, true, 162, 1.26e6},
    {"fig5-frictionless", 3938, 10.0, 0.30, false, 60, 9.2e5},
    {"fig1-frictional", 8900, 4.0, 0.30, true, 86, 1.13e6},
    {"fig1-frictionless", 8900, 4.0, 0.30, false, 78, 1.12e6},
    {"sec4c-a-frictional", 65500, 5.91, 0.27, true, 280, 7.2e5},
    {"sec4c-a-frictionless", 65500, 5.91, 0.27, false, 124, 7.3e5},
    {"sec4c-b-frictional", 65500, 5.91, 0.44, true, 147, 7.1e5},
    {"sec4c-b-frictionless", 65500, 5.91, 0.44, false, 60, 5.8e5},
    {"fig3-squares", 181390, 4.09, 0.27, true, 98, 2.6e5},
    {"fig3-nofriction", 181390, 4.09, 0.27, false, 53, 3.7e5},
}};

bool frictional(const Material& m) { return m.mu > 0.0 && m.beta0 > -1.0; }

double fstar_of(const DriveSpec& d, double H, double g) {
  return d.by_amplitude ? d.f * std::sqrt(H / g) : d.fstar;
}

// The measured run nearest to a stage: in ln H, ln f*, half of ln N, and friction (a mismatch
// counts as a factor e^2 in H).
const CostCalibration& nearest(double N, double H, double fstar, bool friction) {
  const CostCalibration* best = &kCalibration.front();
  double best_d = std::numeric_limits<double>::infinity();
  for (const auto& c : kCalibration) {
    const double d = std::abs(std::log(H / c.H)) + std::abs(std::log(fstar / c.fstar)) +
                     0.5 * std::abs(std::log(N / c.N)) + (friction == c.frictional ? 0.0 : 2.0);
    if (d < best_d) best_d = d, best = &c;
  }
  return *best;
}

// 1234567 -> "1,234,567".
std::string grouped(std::int64_t n) {
  const std::string digits = std::to_string(n);
  std::string out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    const std::size_t left = digits.size() - i;
    if (i > 0 && digits[i - 1] != '-' && left % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

// 4.6e7, 1.3e9; plain below 10^4.
std::string short_number(double x) {
  if (x < 1e4) return fmt::format("{:.0f}", x);
  const int e = static_cast<int>(std::floor(std::log10(x)));
  const double m = x / std::pow(10.0, e);
  if (std::round(m * 10.0) >= 100.0) return fmt::format("1e{}", e + 1);
  return fmt::format("{:.1f}e{}", m, e);
}

std::string material_text(const Material& m) {
  std::string s = fmt::format("e0 = {}, beta0 = {}, mu = {}", m.e0, m.beta0, m.mu);
  if (m.law == RestitutionLaw::Constant) s += ", constant e (law = \"constant\")";
  if (m.tc > 0.0) s += fmt::format(", tc = {}", m.tc);
  return s;
}

bool same(const Material& a, const Material& b) {
  return a.e0 == b.e0 && a.beta0 == b.beta0 && a.mu == b.mu && a.law == b.law && a.tc == b.tc;
}

std::string drive_text(const DriveSpec& d, double H, double g) {
  const auto [A, f] = sim::amplitude_frequency(d, H, g);
  const double Gamma = A * std::pow(2.0 * std::numbers::pi * f, 2) / g;
  return fmt::format("Gamma = {:.4g}, f* = {:.4g}  (A = {:.4g} sigma, f = {:.4g} sqrt(g/sigma), T = {:.4g} sqrt(sigma/g))",
                     Gamma, fstar_of(d, H, g), A, f, 1.0 / f);
}

// The drive's values that differ from `prev`'s, the derived ones in brackets: "Gamma = 3.4 (A = 3.83 sigma)".
std::string drive_change(const DriveSpec& prev, const DriveSpec& d, double H, double g) {
  const auto values = [&](const DriveSpec& x) {
    const auto [A, f] = sim::amplitude_frequency(x, H, g);
    return std::array<double, 4>{A * std::pow(2.0 * std::numbers::pi * f, 2) / g, fstar_of(x, H, g), A, f};
  };
  const auto a = values(prev), b = values(d);
  const std::array<const char*, 4> names{"Gamma = {:.4g}", "f* = {:.4g}", "A = {:.4g} sigma", "f = {:.4g} sqrt(g/sigma)"};
  std::string given, derived;
  for (std::size_t k = 0; k < 4; ++k) {
    if (a[k] == b[k]) continue;
    // the form the stage gives its drive in is stated, the other one derived
    const bool is_given = (k < 2) != d.by_amplitude;
    std::string& text = is_given ? given : derived;
    text += (text.empty() ? "" : ", ") + fmt::format(fmt::runtime(names[k]), b[k]);
  }
  return derived.empty() ? given : given + " (" + derived + ")";
}

bool same(const DriveSpec& a, const DriveSpec& b) {
  return a.by_amplitude == b.by_amplitude && a.Gamma == b.Gamma && a.fstar == b.fstar && a.A == b.A && a.f == b.f;
}

// What stage `s` changes relative to `prev`: "plate.mu = 0, drive Gamma = 3.4 (A = ...)".
std::string changes(const Parameters& prev, const Parameters& s, double H, double g) {
  std::vector<std::string> out;
  const std::array<std::pair<const char*, const Material Parameters::*>, 3> sections{
      {{"grains", &Parameters::grains}, {"plate", &Parameters::plate}, {"sidewalls", &Parameters::sidewalls}}};
  for (const auto& [name, m] : sections) {
    const Material &a = prev.*m, &b = s.*m;
    if (a.e0 != b.e0) out.push_back(fmt::format("{}.e0 = {}", name, b.e0));
    if (a.beta0 != b.beta0) out.push_back(fmt::format("{}.beta0 = {}", name, b.beta0));
    if (a.mu != b.mu) out.push_back(fmt::format("{}.mu = {}", name, b.mu));
    if (a.law != b.law)
      out.push_back(fmt::format("{}.law = {}", name, b.law == RestitutionLaw::Constant ? "constant" : "velocity"));
    if (a.tc != b.tc) out.push_back(fmt::format("{}.tc = {}", name, b.tc));
  }
  if (!same(prev.drive, s.drive)) out.push_back(drive_change(prev.drive, s.drive, H, g));
  std::string text;
  for (const auto& c : out) text += (text.empty() ? "" : ", ") + c;
  return text;
}

}  // namespace

CostEstimate estimate_cost(const RunConfig& config) {
  CostEstimate e;
  const double N = static_cast<double>(config.system.N);
  const double H = sim::layer_depth(config.system), g = config.system.gravity;
  std::set<const CostCalibration*> used;
  for (const Stage& s : config.stages) {
    const CostCalibration& c = nearest(N, H, fstar_of(s.params.drive, H, g), frictional(s.params.grains));
    const double collisions = N * static_cast<double>(s.cycles) * c.collisions_per_grain_cycle;
    e.collisions += collisions;
    e.core_seconds += collisions / c.collisions_per_second;
    used.insert(&c);
  }
  for (const CostCalibration* c : used)
    e.calibration += fmt::format("{}{} ({} grains, H = {}, f* = {}, {}): {} collisions per grain per cycle, "
                                 "{} collisions/s",
                                 e.calibration.empty() ? "" : ";\n           ", c->run, grouped(static_cast<std::int64_t>(c->N)),
                                 c->H, c->fstar, c->frictional ? "frictional" : "frictionless",
                                 c->collisions_per_grain_cycle, short_number(c->collisions_per_second));
  return e;
}

std::string run_summary(const RunConfig& config, const std::string& source) {
  const SystemSpec& sys = config.system;
  const double H = sim::layer_depth(sys), g = sys.gravity;
  const Parameters& first = config.stages.front().params;
  std::string out = fmt::format("# {}: valid. The complete resolved run file: oscillon check --full\n", source);

  const char* periodic = sys.walls_x && sys.walls_y ? "sidewalls in x and y"
                         : sys.walls_x             ? "sidewalls in x, periodic in y"
                         : sys.walls_y             ? "periodic in x, sidewalls in y"
                                                   : "periodic in x and y";
  out += fmt::format("system     {} grains in {} x {} sigma, {}{}; layer depth H = {:.3f} sigma{}\n",
                     grouped(sys.N), sys.Lx, sys.Ly, periodic,
                     sys.lid > 0 ? fmt::format(", lid {} sigma above the plate", sys.lid) : std::string(), H,
                     sys.initial_state.empty() ? fmt::format(", seed {}", sys.seed)
                                               : ", initial state " + sys.initial_state);
  out += fmt::format("drive      {}\n", drive_text(first.drive, H, g));
  out += fmt::format("grains     {}\n", material_text(first.grains));
  out += fmt::format("plate      {}\n", same(first.plate, first.grains) ? std::string("as grains")
                                                                          : material_text(first.plate));
  if (sys.walls_x || sys.walls_y)
    out += fmt::format("sidewalls  {}\n", same(first.sidewalls, first.grains) ? std::string("as grains")
                                                                              : material_text(first.sidewalls));
  const OutputSpec& o = config.output;
  out += fmt::format("output     strobed frames every {} at phase {}; particle snapshots {}; checkpoint every "
                     "{} cycles\n",
                     o.strobe_every == 1 ? std::string("cycle") : fmt::format("{} cycles", o.strobe_every), o.strobe_phase,
                     o.gsd_every > 0 ? fmt::format("every {} cycles", o.gsd_every) : std::string("none"),
                     o.checkpoint_every);

  std::int64_t total = 0;
  for (const Stage& s : config.stages) total += s.cycles;
  out += fmt::format("stages     {} stage{}, {} cycles in all:\n", config.stages.size(),
                     config.stages.size() == 1 ? "" : "s", grouped(total));
  std::size_t width = 0;
  for (const Stage& s : config.stages) width = std::max(width, s.name.size());
  const Parameters* prev = &first;
  for (std::size_t i = 0; i < config.stages.size(); ++i) {
    const Stage& s = config.stages[i];
    const std::string what = changes(*prev, s.params, H, g);
    out += fmt::format("  {:>3}  {:<{}}  {:>6} cycles{}\n", i + 1, s.name, width, grouped(s.cycles),
                       what.empty() ? std::string() : "  " + what);
    prev = &s.params;
  }
  if (config.settle.frames > 0)
    out += fmt::format("settle     the last stage ends once the pattern label and wavelength (within {:g}%) have been "
                       "stable over {} strobed frames{}; its {} cycles are the cap (the cost below is the cap's)\n",
                       100.0 * config.settle.wavelength_tol, config.settle.frames,
                       config.settle.parity == SettleParity::Best
                           ? " of one cycle parity (of the last 2 x frames, the parity with the larger signal-to-noise)"
                           : "",
                       grouped(config.stages.back().cycles));

  const CostEstimate cost = estimate_cost(config);
  const double t = cost.core_seconds;
  const std::string readable = t < 120.0    ? fmt::format(" ({:.0f} s)", t)
                               : t < 7200.0 ? fmt::format(" ({:.0f} min)", t / 60.0)
                                            : std::string();
  out += fmt::format("cost       about {} collisions, {:.2g} core-hours{} on one core of this project's machine\n",
                     short_number(cost.collisions), t / 3600.0, readable);
  out += fmt::format("           (calibration: the measured run{} of paper/REPORT.md nearest in H, f*, N and friction,\n"
                     "           {};\n"
                     "           a guide to within a factor of 2-3: Gamma, the restitution and the host's load change it)\n",
                     cost.calibration.find(';') == std::string::npos ? "" : "s", cost.calibration);
  return out;
}

}  // namespace osc::app
