// Tests of the run-file reader and writers (io/run_file.hpp).
#include "io/run_file.hpp"
// The suite is named run_file so that `ctest -R run_file` selects these tests.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

namespace {

using osc::DriveSpec;
using osc::Material;
using osc::Parameters;
using osc::RestitutionLaw;
using osc::RunConfig;
using osc::Stage;
using osc::io::ConfigError;
using osc::io::parse_run_file;
using osc::io::to_json;
using osc::io::to_toml;

// ---- helpers -----------------------------------------------------------------------------------

template <class T>
void diff(std::vector<std::string>& out, const std::string& name, const T& a, const T& b) {
  if (!(a == b)) {
    std::ostringstream s;
    s.precision(17);
    s << name << ": " << a << " != " << b;
    out.push_back(s.str());
  }
}

void diff_material(std::vector<std::string>& out, const std::string& name, const Material& a,
                   const Material& b) {
  diff(out, name + ".e0", a.e0, b.e0);
  diff(out, name + ".beta0", a.beta0, b.beta0);
  diff(out, name + ".mu", a.mu, b.mu);
  diff(out, name + ".law", static_cast<int>(a.law), static_cast<int>(b.law));
  diff(out, name + ".tc", a.tc, b.tc);
}

void diff_drive(std::vector<std::string>& out, const std::string& name, const DriveSpec& a,
                const DriveSpec& b) {
  diff(out, name + ".by_amplitude", a.by_amplitude, b.by_amplitude);
  diff(out, name + ".Gamma", a.Gamma, b.Gamma);
  diff(out, name + ".fstar", a.fstar, b.fstar);
  diff(out, name + ".A", a.A, b.A);
  diff(out, name + ".f", a.f, b.f);
}

// Every field of two configurations, compared exactly; returns the differences.
std::vector<std::string> differences(const RunConfig& a, const RunConfig& b) {
  std::vector<std::string> out;
  const auto& s = a.system;
  const auto& t = b.system;
  diff(out, "system.N", s.N, t.N);
  diff(out, "system.depth", s.depth, t.depth);
  diff(out, "system.Lx", s.Lx, t.Lx);
  diff(out, "system.Ly", s.Ly, t.Ly);
  diff(out, "system.seed", s.seed, t.seed);
  diff(out, "system.walls_x", s.walls_x, t.walls_x);
  diff(out, "system.walls_y", s.walls_y, t.walls_y);
  diff(out, "system.lid", s.lid, t.lid);
  diff(out, "system.diameter", s.diameter, t.diameter);
  diff(out, "system.K", s.K, t.K);
  diff(out, "system.gravity", s.gravity, t.gravity);
  diff(out, "system.initial_speed", s.initial_speed, t.initial_speed);
  diff(out, "system.initial_state", s.initial_state, t.initial_state);
  const auto& o = a.output;
  const auto& p = b.output;
  diff(out, "output.strobe_phase", o.strobe_phase, p.strobe_phase);
  diff(out, "output.strobe_every", o.strobe_every, p.strobe_every);
  diff(out, "output.gsd_every", o.gsd_every, p.gsd_every);
  diff(out, "output.checkpoint_every", o.checkpoint_every, p.checkpoint_every);
  diff(out, "output.progress_seconds", o.progress_seconds, p.progress_seconds);
  diff(out, "output.grid", o.grid, p.grid);
  diff(out, "output.envelope_grid", o.envelope_grid, p.envelope_grid);
  diff(out, "output.envelope_dz", o.envelope_dz, p.envelope_dz);
  diff(out, "output.dz", o.dz, p.dz);
  diff(out, "output.field_phases", o.field_phases, p.field_phases);
  diff(out, "stages.size()", a.stages.size(), b.stages.size());
  for (std::size_t i = 0; i < std::min(a.stages.size(), b.stages.size()); ++i) {
    const std::string n = "stages[" + std::to_string(i) + "]";
    diff(out, n + ".name", a.stages[i].name, b.stages[i].name);
    diff(out, n + ".cycles", a.stages[i].cycles, b.stages[i].cycles);
    diff_material(out, n + ".grains", a.stages[i].params.grains, b.stages[i].params.grains);
    diff_material(out, n + ".plate", a.stages[i].params.plate, b.stages[i].params.plate);
    diff_material(out, n + ".sidewalls", a.stages[i].params.sidewalls, b.stages[i].params.sidewalls);
    diff_drive(out, n + ".drive", a.stages[i].params.drive, b.stages[i].params.drive);
  }
  return out;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += "  " + x + "\n";
  return s;
}

#define EXPECT_SAME_CONFIG(a, b)                   \
  do {                                             \
    const auto diffs_ = differences((a), (b));     \
    EXPECT_TRUE(diffs_.empty()) << joined(diffs_); \
  } while (0)

// Parses `text` expecting a ConfigError whose message contains every one of `parts`; returns it.
std::string error_of(const std::string& text, std::initializer_list<std::string> parts,
                     const std::vector<std::string>& overrides = {}) {
  try {
    parse_run_file(text, overrides, "run.toml");
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    for (const auto& part : parts)
      EXPECT_NE(message.find(part), std::string::npos) << "missing '" << part << "' in: " << message;
    return message;
  }
  ADD_FAILURE() << "no ConfigError for:\n" << text;
  return {};
}

// The key() of the ConfigError that parsing `text` throws.
std::string error_key(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_run_file(text, overrides);
  } catch (const ConfigError& e) {
    return e.key();
  }
  return "(no error)";
}

RunConfig parse(const std::string& text, const std::vector<std::string>& overrides = {},
                std::vector<std::string>* warnings = nullptr) {
  return parse_run_file(text, overrides, "run.toml", warnings);
}

// ---- defaults and sections ---------------------------------------------------------------------

// A file with only `cycles` gives one stage "run" and every RunConfig default.
TEST(run_file, DefaultsFillEverythingNotGiven) {
  const RunConfig c = parse("cycles = 100\n");
  RunConfig expected;
  Stage run;
  run.name = "run";
  run.cycles = 100;
  expected.stages = {run};
  EXPECT_SAME_CONFIG(c, expected);
  // ... and those defaults are the README's (Run files table), value by value: the comparison
  // above alone would pass for any default.
  const auto& sys = c.system;
  EXPECT_EQ(sys.N, 8900);
  EXPECT_EQ(sys.depth, 0.0);
  EXPECT_EQ(sys.Lx, 200.0);
  EXPECT_EQ(sys.Ly, 10.0);
  EXPECT_EQ(sys.seed, 1u);
  EXPECT_FALSE(sys.walls_x);
  EXPECT_FALSE(sys.walls_y);
  EXPECT_EQ(sys.lid, 0.0);
  EXPECT_EQ(sys.diameter, 1.0);
  EXPECT_EQ(sys.K, 0.4);
  EXPECT_EQ(sys.gravity, 1.0);
  EXPECT_EQ(sys.initial_speed, 5.0);
  EXPECT_EQ(sys.initial_state, "");
  const Parameters& p = c.stages[0].params;
  for (const Material* m : {&p.grains, &p.plate, &p.sidewalls}) {
    EXPECT_EQ(m->e0, 0.7);
    EXPECT_EQ(m->beta0, 0.35);
    EXPECT_EQ(m->mu, 0.5);
    EXPECT_EQ(m->law, RestitutionLaw::VelocityDependent);
    EXPECT_EQ(m->tc, 0.0);
  }
  EXPECT_FALSE(p.drive.by_amplitude);
  EXPECT_EQ(p.drive.Gamma, 3.0);
  EXPECT_EQ(p.drive.fstar, 0.3);
  const auto& o = c.output;
  EXPECT_EQ(o.strobe_phase, 0.0);
  EXPECT_EQ(o.strobe_every, 2);
  EXPECT_EQ(o.gsd_every, 2);
  EXPECT_EQ(o.checkpoint_every, 10);
  EXPECT_EQ(o.progress_seconds, 10.0);
  EXPECT_EQ(o.grid, 1.0);
  EXPECT_EQ(o.envelope_grid, 0.0);
  EXPECT_EQ(o.envelope_dz, 1.0);
  EXPECT_EQ(o.dz, 0.5);
  EXPECT_EQ(o.field_phases, 20);
}

// A run needs stages: [[stage]] tables or a top-level cycles, and not both.
TEST(run_file, StagesOrTopLevelCyclesRequiredButNotBoth) {
  error_of("", {"no stages", "[[stage]]", "cycles"});
  error_of("[system]\nN = 10\n", {"no stages"});
  error_of("cycles = 10\n[[stage]]\ncycles = 5\n", {"run.toml:1", "cycles", "[[stage]]", "cannot both"});
  error_of("cycles = 0\n", {"cycles = 0 is out of range: allowed [1, 1000000000]"});
  error_of("[stage]\ncycles = 5\n", {"stage must be an array of tables", "[[stage]]"});
}

// Every [system] key is read into SystemSpec.
TEST(run_file, SystemKeys) {
  const RunConfig c = parse(R"(
cycles = 1
[system]
N = 4000
depth = 3.5
Lx = 100
Ly = 20.5
seed = 42
walls = "xy"
lid = 30.0
diameter = 1.5
K = 0.5
gravity = 2.0
initial_speed = 0.25
initial_state = "state.h5"
)");
  const auto& s = c.system;
  EXPECT_EQ(s.N, 4000);
  EXPECT_EQ(s.depth, 3.5);
  EXPECT_EQ(s.Lx, 100.0);
  EXPECT_EQ(s.Ly, 20.5);
  EXPECT_EQ(s.seed, 42u);
  EXPECT_TRUE(s.walls_x);
  EXPECT_TRUE(s.walls_y);
  EXPECT_EQ(s.lid, 30.0);
  EXPECT_EQ(s.diameter, 1.5);
  EXPECT_EQ(s.K, 0.5);
  EXPECT_EQ(s.gravity, 2.0);
  EXPECT_EQ(s.initial_speed, 0.25);
  EXPECT_EQ(s.initial_state, "state.h5");

  for (const auto& [walls, x, y] : {std::tuple{"none", false, false}, std::tuple{"x", true, false},
                                    std::tuple{"y", false, true}, std::tuple{"xy", true, true}}) {
    const RunConfig w = parse(std::string("cycles = 1\n[system]\nwalls = \"") + walls + "\"\n");
    EXPECT_EQ(w.system.walls_x, x) << walls;
    EXPECT_EQ(w.system.walls_y, y) << walls;
  }
}

// N and depth: depth alone derives N = round(depth 0.58 Lx Ly / (pi/6)); both are kept as given.
TEST(run_file, DepthDerivesNUnlessBothGiven) {
  const RunConfig derived = parse("cycles = 1\n[system]\ndepth = 4.0\n");
  EXPECT_EQ(derived.system.N, std::llround(4.0 * 0.58 * 200.0 * 10.0 / (std::numbers::pi / 6.0)));
  EXPECT_EQ(derived.system.N, 8862);
  EXPECT_EQ(derived.system.depth, 4.0);

  const RunConfig both = parse("cycles = 1\n[system]\ndepth = 4.0\nN = 9000\n");
  EXPECT_EQ(both.system.N, 9000);
  EXPECT_EQ(both.system.depth, 4.0);

  error_of("cycles = 1\n[system]\ndepth = 0.0001\n",
           {"system.depth = 0.0001 gives N", "= 0 grains", "N > 0"});
}

// Each material section reads e0, beta0, mu, law and tc into its own Material.
TEST(run_file, MaterialSectionKeys) {
  for (const std::string section : {"grains", "plate", "sidewalls"}) {
    const RunConfig c = parse("cycles = 1\n[" + section +
                              "]\ne0 = 0.9\nbeta0 = -1\nmu = 0\nlaw = \"constant\"\ntc = 0.001\n");
    const Parameters& p = c.stages[0].params;
    const Material& m = section == "grains" ? p.grains : section == "plate" ? p.plate : p.sidewalls;
    EXPECT_EQ(m.e0, 0.9) << section;
    EXPECT_EQ(m.beta0, -1.0) << section;
    EXPECT_EQ(m.mu, 0.0) << section;
    EXPECT_EQ(m.law, RestitutionLaw::Constant) << section;
    EXPECT_EQ(m.tc, 0.001) << section;
    const Material untouched;  // the other sections keep their defaults
    for (const Material* other : {&p.grains, &p.plate, &p.sidewalls})
      if (other != &m) {
        EXPECT_EQ(other->e0, untouched.e0) << section;
      }
  }
  EXPECT_EQ(parse("cycles = 1\n[grains]\nlaw = \"velocity\"\n").stages[0].params.grains.law,
            RestitutionLaw::VelocityDependent);
}

// [drive] in both forms; the inactive pair is 0.
TEST(run_file, DriveKeysInBothForms) {
  const DriveSpec g = parse("cycles = 1\n[drive]\nGamma = 2.5\nfstar = 0.27\n").stages[0].params.drive;
  EXPECT_FALSE(g.by_amplitude);
  EXPECT_EQ(g.Gamma, 2.5);
  EXPECT_EQ(g.fstar, 0.27);
  EXPECT_EQ(g.A, 0.0);
  EXPECT_EQ(g.f, 0.0);

  const DriveSpec only_gamma = parse("cycles = 1\n[drive]\nGamma = 2.5\n").stages[0].params.drive;
  EXPECT_EQ(only_gamma.fstar, 0.3);  // default kept

  const DriveSpec a = parse("cycles = 1\n[drive]\nA = 1.2\nf = 0.25\n").stages[0].params.drive;
  EXPECT_TRUE(a.by_amplitude);
  EXPECT_EQ(a.A, 1.2);
  EXPECT_EQ(a.f, 0.25);
  EXPECT_EQ(a.Gamma, 0.0);
  EXPECT_EQ(a.fstar, 0.0);

  // The defaults are in the (Gamma, fstar) form, so the (A, f) form needs both keys.
  error_of("cycles = 1\n[drive]\nA = 1.2\n", {"drive.A is given without drive.f", "needs both"});
  error_of("cycles = 1\n[drive]\nGamma = 0\n", {"drive.Gamma = 0 is out of range: allowed (0, 1000]"});
  error_of("cycles = 1\n[drive]\nA = -1\nf = 1\n", {"drive.A = -1 is out of range: allowed >= 0"});
}

// Every [output] key is read into OutputSpec.
TEST(run_file, OutputKeys) {
  const RunConfig c = parse(R"(
cycles = 1
[output]
strobe_phase = 0.25
strobe_every = 1
gsd_every = 0
checkpoint_every = 5
progress_seconds = 2.5
grid = 0.5
dz = 0.25
field_phases = 40
)");
  const auto& o = c.output;
  EXPECT_EQ(o.strobe_phase, 0.25);
  EXPECT_EQ(o.strobe_every, 1);
  EXPECT_EQ(o.gsd_every, 0);
  EXPECT_EQ(o.checkpoint_every, 5);
  EXPECT_EQ(o.progress_seconds, 2.5);
  EXPECT_EQ(o.grid, 0.5);
  EXPECT_EQ(o.dz, 0.25);
  EXPECT_EQ(o.field_phases, 40);
}

// The settle rule (core/config.hpp SettleSpec, analysis/settle.hpp): off by default, read from
// [settle], checked against the frames the last stage holds, written back only when on (runs
// without it keep their config.toml and checkpoints as they were).
TEST(run_file, SettleKeys) {
  const std::string two_stages = "[output]\nstrobe_every = 2\n[[stage]]\ncycles = 10\n[[stage]]\nname = \"measure\"\ncycles = 30\n";
  const RunConfig off = parse(two_stages);
  EXPECT_EQ(off.settle.frames, 0);
  EXPECT_EQ(off.settle.wavelength_tol, 0.1);
  EXPECT_EQ(to_toml(off).find("[settle]"), std::string::npos);
  EXPECT_EQ(to_json(off).find("settle"), std::string::npos);

  const RunConfig on = parse(two_stages + "[settle]\nframes = 15\nwavelength_tol = 0.05\n");
  EXPECT_EQ(on.settle.frames, 15);  // 30 cycles, strobed every 2 (cycles 10, 12, ..., 38): 15 frames
  EXPECT_EQ(on.settle.wavelength_tol, 0.05);
  const RunConfig back = parse(to_toml(on));
  EXPECT_EQ(back.settle.frames, 15);
  EXPECT_EQ(back.settle.wavelength_tol, 0.05);
  EXPECT_NE(to_json(on).find("\"settle\""), std::string::npos);
  EXPECT_EQ(parse(two_stages, {"settle.frames=3"}).settle.frames, 3);

  error_of(two_stages + "[settle]\nframes = 16\n",
           {"settle.frames = 16", "last stage 'measure'", "30 cycles hold 15 frames", "allowed at most 15"});
  EXPECT_EQ(error_key(two_stages + "[settle]\nframes = 16\n"), "settle.frames");
  error_of(two_stages + "[settle]\nframes = -1\n", {"settle.frames", "allowed"});
  error_of(two_stages + "[settle]\nwavelength_tol = 0\n", {"settle.wavelength_tol = 0", "allowed (0, 1]"});
  error_of(two_stages + "[settle]\nwavelength_tol = 1.5\n", {"settle.wavelength_tol", "allowed (0, 1]"});
  error_of(two_stages + "[settle]\nframe = 3\n", {"unknown key 'settle.frame'", "frames, wavelength_tol, parity"});
  error_of(two_stages + "[settle]\nframes = 2.5\n", {"settle.frames must be an integer"});

  // parity = "best": frames every cycle (strobe_every = 1), the window 2 x frames of them.
  EXPECT_EQ(on.settle.parity, osc::SettleParity::Strobed);
  EXPECT_EQ(to_toml(on).find("parity = \"strobed\"") != std::string::npos, true);
  const std::string every_cycle = "[output]\nstrobe_every = 1\n[[stage]]\ncycles = 10\n[[stage]]\nname = \"measure\"\ncycles = 30\n";
  const RunConfig best = parse(every_cycle + "[settle]\nframes = 15\nparity = \"best\"\n");
  EXPECT_EQ(best.settle.parity, osc::SettleParity::Best);  // 30 frames: 15 of each parity
  EXPECT_EQ(parse(to_toml(best)).settle.parity, osc::SettleParity::Best);
  error_of(every_cycle + "[settle]\nframes = 16\nparity = \"best\"\n",
           {"settle.frames = 16 frames of one parity", "30 cycles hold 30 frames", "allowed at most 15"});
  error_of(two_stages + "[settle]\nframes = 5\nparity = \"best\"\n",
           {"settle.parity = \"best\"", "output.strobe_every = 1, not 2"});
  EXPECT_EQ(error_key(two_stages + "[settle]\nframes = 5\nparity = \"best\"\n"), "settle.parity");
  error_of(every_cycle + "[settle]\nframes = 5\nparity = \"odd\"\n", {"settle.parity = \"odd\" is not allowed", "\"strobed\" | \"best\""});
}

// ---- refusals ----------------------------------------------------------------------------------

// Unknown keys are refused at every level with their dotted name, the table and the allowed keys.
TEST(run_file, UnknownKeysRefusedWithTheirName) {
  const std::string m = error_of("cycles = 1\n[grains]\ne00 = 0.7\n",
                                 {"unknown key 'grains.e00' in [grains] (allowed: e0, beta0, mu, law, tc)"});
  EXPECT_EQ(m.rfind("run.toml:3: ", 0), 0u) << m;  // where: file and line
  EXPECT_EQ(error_key("cycles = 1\n[grains]\ne00 = 0.7\n"), "grains.e00");
  error_of("cycles = 1\nfoo = 1\n", {"unknown key 'foo' at the top level", "system", "stage"});
  error_of("cycles = 1\n[sytem]\nN = 1\n", {"unknown key 'sytem'"});
  error_of("cycles = 1\n[system]\nwall = \"x\"\n", {"unknown key 'system.wall' in [system]", "walls"});
  error_of("cycles = 1\n[drive]\ngamma = 3\n",
           {"unknown key 'drive.gamma' in [drive] (allowed: Gamma, fstar, A, f)"});
  error_of("cycles = 1\n[output]\nstrobe = 2\n", {"unknown key 'output.strobe' in [output]"});
  error_of("[[stage]]\ncycles = 1\nnam = \"x\"\n", {"unknown key 'stage.1.nam' in [[stage]] 1 (allowed: "
                                                    "name, cycles, ramp, grains, plate, sidewalls, drive)"});
  error_of("[[stage]]\ncycles = 1\n[[stage]]\ncycles = 1\n[stage.plate]\nmuu = 0\n",
           {"run.toml:6", "unknown key 'stage.2.plate.muu' in [stage.plate] of stage 2"});
  error_of("[[stage]]\ncycles = 1\nramp = { key = \"drive.Gamma\", from = 3, to = 2, stp = -0.5 }\n",
           {"unknown key 'stage.1.ramp.stp' in [stage.ramp] of stage 1 (allowed: key, from, to, step)"});
}

// A value of the wrong type names the key, the expected type and the type given.
TEST(run_file, WrongTypesRefused) {
  error_of("cycles = 1\n[system]\nN = \"4000\"\n", {"system.N must be an integer, got string"});
  EXPECT_EQ(error_key("cycles = 1\n[system]\nN = \"4000\"\n"), "system.N");
  error_of("cycles = 1\n[system]\nN = 4000.0\n", {"system.N must be an integer, got float"});
  error_of("cycles = 1\n[grains]\ne0 = \"high\"\n", {"grains.e0 must be a number, got string"});
  error_of("cycles = 1\n[grains]\nmu = true\n", {"grains.mu must be a number, got boolean"});
  error_of("cycles = 1\n[system]\nwalls = 1\n", {"system.walls must be a string, got integer"});
  error_of("cycles = 1\ngrains = 5\n", {"grains must be a table, got integer"});
  error_of("cycles = 1.5\n", {"cycles must be an integer, got float"});
  error_of("[[stage]]\ncycles = \"ten\"\n", {"stage.1.cycles must be an integer, got string"});
  error_of("cycles = 1\n[drive]\nGamma = inf\n", {"drive.Gamma = inf is not a finite number"});
}

struct RangeCase {
  std::string text;     // the run file
  std::string key;      // the offending key's dotted path
  std::string message;  // expected in the error
};

// Each out-of-range value names the key, the value and the allowed range.
TEST(run_file, OutOfRangeValuesNameKeyAndRange) {
  const std::vector<RangeCase> cases = {
      {"[grains]\ne0 = 1.3", "grains.e0", "grains.e0 = 1.3 is out of range: allowed [0, 1]"},
      {"[plate]\nbeta0 = -2", "plate.beta0", "plate.beta0 = -2 is out of range: allowed [-1, 1]"},
      {"[grains]\nmu = -0.1", "grains.mu", "grains.mu = -0.1 is out of range: allowed [0, 1000]"},
      {"[sidewalls]\ntc = -1", "sidewalls.tc", "sidewalls.tc = -1 is out of range: allowed >= 0"},
      {"[system]\nN = 0", "system.N", "system.N = 0 is out of range: allowed [1, 100000000]"},
      {"[system]\nLx = -1", "system.Lx", "system.Lx = -1 is out of range: allowed > 0"},
      {"[system]\nLx = 2", "system.Lx", "system.Lx = 2 is out of range: allowed >= 3 when x is periodic"},
      {"[system]\nLy = 2.5\nwalls = \"x\"", "system.Ly",
       "system.Ly = 2.5 is out of range: allowed >= 3 when y is periodic"},
      {"[system]\nK = 0", "system.K", "system.K = 0 is out of range: allowed [0.001, 1]"},
      {"[system]\nseed = -1", "system.seed", "system.seed = -1 is out of range: allowed >= 0"},
      {"[system]\nwalls = \"z\"", "system.walls",
       "system.walls = \"z\" is not allowed: allowed \"none\" | \"x\" | \"y\" | \"xy\""},
      {"[grains]\nlaw = \"linear\"", "grains.law",
       "grains.law = \"linear\" is not allowed: allowed \"velocity\" | \"constant\""},
      {"[drive]\nfstar = -0.3", "drive.fstar", "drive.fstar = -0.3 is out of range: allowed > 0"},
      {"[output]\nstrobe_phase = 1.0", "output.strobe_phase",
       "output.strobe_phase = 1 is out of range: allowed [0, 1)"},
      {"[output]\nstrobe_every = 0", "output.strobe_every",
       "output.strobe_every = 0 is out of range: allowed [1, 1000000000]"},
      {"[output]\ngsd_every = -2", "output.gsd_every", "output.gsd_every = -2 is out of range: allowed [0, 1000000000]"},
      {"[output]\ndz = 0", "output.dz", "output.dz = 0 is out of range: allowed > 0"},
      {"[output]\nfield_phases = 0", "output.field_phases",
       "output.field_phases = 0 is out of range: allowed [1, 1000]"},
  };
  for (const auto& c : cases) {
    const std::string text = "cycles = 1\n" + c.text + "\n";
    error_of(text, {c.message, "run.toml:3"});
    EXPECT_EQ(error_key(text), c.key) << c.text;
  }
  // A short box is fine along a direction with sidewalls.
  EXPECT_EQ(parse("cycles = 1\n[system]\nLx = 2\nwalls = \"x\"\n").system.Lx, 2.0);
  // Ranges are checked in stages too, with the stage's path.
  error_of("[[stage]]\ncycles = 1\n[stage.grains]\ne0 = 1.3\n",
           {"stage.1.grains.e0 = 1.3 is out of range: allowed [0, 1]"});
  error_of("[[stage]]\ncycles = 0\n", {"stage.1.cycles = 0 is out of range: allowed [1, 1000000000]"});
}

// Invalid TOML is a ConfigError with the source, line and column.
TEST(run_file, SyntaxErrorsGiveLine) { error_of("cycles = 1\n[grains\n", {"run.toml:2:", "invalid TOML"}); }

// Mixing (Gamma, fstar) with (A, f) in one table is refused naming both keys.
TEST(run_file, MixingDriveFormsRefused) {
  error_of("cycles = 1\n[drive]\nGamma = 3\nA = 1\n", {"drive.Gamma and drive.A cannot both be given"});
  error_of("cycles = 1\n[drive]\nfstar = 0.3\nf = 0.2\n", {"drive.fstar and drive.f cannot both be given"});
  error_of("[[stage]]\ncycles = 1\n[stage.drive]\nGamma = 3\nf = 0.2\n",
           {"stage.1.drive.Gamma and stage.1.drive.f cannot both be given"});
}

// ---- stages ------------------------------------------------------------------------------------

// A stage inherits every parameter from the stage before it (the first from the top level);
// giving only Gamma keeps fstar; a stage may switch the drive's form with both keys.
TEST(run_file, StagesInheritFromThePreviousStage) {
  const RunConfig c = parse(R"(
[grains]
mu = 0.4
[drive]
Gamma = 3.0
fstar = 0.27

[[stage]]
name = "settle"
cycles = 20

[[stage]]
cycles = 40
[stage.plate]
mu = 0
e0 = 0.5

[[stage]]
name = "harder"
cycles = 10
[stage.drive]
Gamma = 3.5

[[stage]]
name = "by-amplitude"
cycles = 5
[stage.drive]
A = 2.0
f = 0.15

[[stage]]
name = "faster"
cycles = 5
[stage.drive]
f = 0.2

[[stage]]
name = "back"
cycles = 5
[stage.drive]
Gamma = 2.0
fstar = 0.3
)");
  ASSERT_EQ(c.stages.size(), 6u);
  EXPECT_EQ(c.stages[0].name, "settle");
  EXPECT_EQ(c.stages[1].name, "stage-2");  // default name: its position in the file
  EXPECT_EQ(c.stages[0].cycles, 20);
  EXPECT_EQ(c.stages[1].cycles, 40);
  // Stage 1 = top level.
  EXPECT_EQ(c.stages[0].params.grains.mu, 0.4);
  EXPECT_EQ(c.stages[0].params.plate.mu, 0.5);
  EXPECT_EQ(c.stages[0].params.drive.fstar, 0.27);
  // Stage 2 changes the plate only.
  EXPECT_EQ(c.stages[1].params.plate.mu, 0.0);
  EXPECT_EQ(c.stages[1].params.plate.e0, 0.5);
  EXPECT_EQ(c.stages[1].params.plate.beta0, 0.35);
  EXPECT_EQ(c.stages[1].params.grains.mu, 0.4);
  // Stage 3 keeps stage 2's plate and the top-level fstar, changes Gamma.
  EXPECT_EQ(c.stages[2].params.plate.mu, 0.0);
  EXPECT_EQ(c.stages[2].params.drive.Gamma, 3.5);
  EXPECT_EQ(c.stages[2].params.drive.fstar, 0.27);
  // Stage 4 switches to (A, f); stage 5 changes f only, keeping A.
  EXPECT_TRUE(c.stages[3].params.drive.by_amplitude);
  EXPECT_EQ(c.stages[3].params.drive.A, 2.0);
  EXPECT_EQ(c.stages[4].params.drive.A, 2.0);
  EXPECT_EQ(c.stages[4].params.drive.f, 0.2);
  // Stage 6 switches back.
  EXPECT_FALSE(c.stages[5].params.drive.by_amplitude);
  EXPECT_EQ(c.stages[5].params.drive.Gamma, 2.0);
  EXPECT_EQ(c.stages[5].params.drive.fstar, 0.3);
  EXPECT_EQ(c.stages[5].params.plate.mu, 0.0);
}

// Switching the drive's form in a stage needs both keys of the new form; a stage needs cycles.
TEST(run_file, StageRefusals) {
  error_of("[[stage]]\ncycles = 1\n[[stage]]\ncycles = 1\n[stage.drive]\nA = 1\n",
           {"stage.2.drive.A is given without stage.2.drive.f", "(Gamma, fstar) form", "needs both"});
  error_of("[drive]\nA = 1\nf = 0.2\n[[stage]]\ncycles = 1\n[stage.drive]\nGamma = 3\n",
           {"stage.1.drive.Gamma is given without stage.1.drive.fstar"});
  error_of("[[stage]]\nname = \"x\"\n", {"run.toml:1", "stage.1.cycles is required"});
  error_of("[[stage]]\ncycles = 1\nname = \"\"\n", {"stage.1.name must not be empty"});
  error_of("stage = [1]\n", {"stage.1 must be a table"});
}

// Fig. 1's ramp: Gamma from 3.5 down to 2.1 in steps of -0.1 is 15 stages, with the exact
// decimal values (no accumulated rounding), named <name>-<value>, then inherited by the next stage.
TEST(run_file, RampExpandsIntoStages) {
  const RunConfig c = parse(R"(
[drive]
fstar = 0.3
[[stage]]
name = "down"
cycles = 50
ramp = { key = "drive.Gamma", from = 3.5, to = 2.1, step = -0.1 }
[[stage]]
name = "hold"
cycles = 7
)");
  ASSERT_EQ(c.stages.size(), 16u);
  const char* values[] = {"3.5", "3.4", "3.3", "3.2", "3.1", "3.0", "2.9", "2.8",
                          "2.7", "2.6", "2.5", "2.4", "2.3", "2.2", "2.1"};
  for (int i = 0; i < 15; ++i) {
    const Stage& s = c.stages[i];
    EXPECT_EQ(s.params.drive.Gamma, std::stod(values[i])) << i;  // the nearest double, exactly
    EXPECT_EQ(s.name, std::string("down-") + values[i]);
    EXPECT_EQ(s.cycles, 50);
    EXPECT_EQ(s.params.drive.fstar, 0.3);
  }
  EXPECT_EQ(c.stages[15].name, "hold");
  EXPECT_EQ(c.stages[15].params.drive.Gamma, 2.1);

  // Upwards, as a [stage.ramp] table, with a material key and a `to` that is not hit.
  const RunConfig up = parse(R"(
[[stage]]
cycles = 3
[stage.ramp]
key = "plate.e0"
from = 0.5
to = 0.72
step = 0.05
)");
  ASSERT_EQ(up.stages.size(), 5u);
  EXPECT_EQ(up.stages[0].name, "stage-1-0.50");
  EXPECT_EQ(up.stages[4].name, "stage-1-0.70");
  EXPECT_EQ(up.stages[4].params.plate.e0, 0.7);
  EXPECT_EQ(up.stages[4].params.grains.e0, 0.7);

  // from = to is one stage; a ramp through 0 lands on 0 exactly.
  EXPECT_EQ(parse("[[stage]]\ncycles = 1\nramp = { key = \"drive.Gamma\", from = 2, to = 2, step = 1 }\n")
                .stages.size(),
            1u);
  const RunConfig zero =
      parse("[[stage]]\ncycles = 1\nramp = { key = \"grains.mu\", from = 0.3, to = 0, step = -0.1 }\n");
  ASSERT_EQ(zero.stages.size(), 4u);
  EXPECT_EQ(zero.stages[3].params.grains.mu, 0.0);
}

// Ramp mistakes are refused with clear messages.
TEST(run_file, RampRefusals) {
  const auto ramp = [](const std::string& body) {
    return "[[stage]]\ncycles = 10\nramp = { " + body + " }\n";
  };
  error_of(ramp("key = \"drive.Gamma\", from = 3.5, to = 2.1, step = 0.1"),
           {"stage.1.ramp.step = 0.1 has the wrong sign: from 3.5 down to 2.1 needs a negative step"});
  error_of(ramp("key = \"drive.Gamma\", from = 2.1, to = 3.5, step = -0.1"), {"needs a positive step"});
  error_of(ramp("key = \"drive.Gamma\", from = 3.5, to = 2.1, step = 0"),
           {"stage.1.ramp.step must not be 0"});
  error_of(
      ramp("key = \"drive.Gama\", from = 3.5, to = 2.1, step = -0.1"),
      {"stage.1.ramp.key = \"drive.Gama\" is not a parameter a ramp can change", "drive.Gamma", "grains.e0"});
  error_of(ramp("key = \"grains.law\", from = 0, to = 1, step = 1"),
           {"is not a parameter a ramp can change"});
  error_of(ramp("key = \"drive.Gamma\", from = 3.5, to = 2.1"), {"stage.1.ramp.step is required"});
  error_of(ramp("key = \"drive.Gamma\", from = 1.0, to = -1.0, step = -0.5"),
           {"stage.1.ramp takes drive.Gamma to 0, which is out of range: allowed (0, 1000]"});
  error_of(ramp("key = \"grains.e0\", from = 0, to = 1, step = 1e-6"), {"gives", "stages: at most 10000"});
  error_of(
      "[[stage]]\ncycles = 1\nramp = { key = \"drive.Gamma\", from = 3, to = 2, step = -0.5 }\n"
      "[stage.drive]\nGamma = 3\n",
      {"stage.1.drive.Gamma is set in the stage and also ramped by stage.1.ramp"});
  error_of("[[stage]]\ncycles = 1\nramp = 3\n", {"stage.1.ramp must be a table, got integer"});
  // A ramp on Gamma after a stage in the (A, f) form needs fstar in the stage (and then works).
  const std::string after_amplitude =
      "[drive]\nA = 1\nf = 0.2\n[[stage]]\ncycles = 1\n"
      "ramp = { key = \"drive.Gamma\", from = 3, to = 2, step = -0.5 }\n";
  error_of(after_amplitude,
           {"stage.1.ramp changes drive.Gamma, but the inherited drive is in the (A, f) form",
            "needs stage.1.drive.fstar"});
  const RunConfig switched = parse(after_amplitude + "[stage.drive]\nfstar = 0.3\n");
  ASSERT_EQ(switched.stages.size(), 3u);
  EXPECT_FALSE(switched.stages[2].params.drive.by_amplitude);
  EXPECT_EQ(switched.stages[2].params.drive.Gamma, 2.0);
  EXPECT_EQ(switched.stages[2].params.drive.fstar, 0.3);
  // ... and the stage's drive table must not give the other form.
  error_of(
      "[[stage]]\ncycles = 1\nramp = { key = \"drive.Gamma\", from = 3, to = 2, step = -0.5 }\n"
      "[stage.drive]\nf = 0.2\n",
      {"stage.1.drive.f cannot be given while stage.1.ramp changes drive.Gamma"});
}

// ---- overrides ---------------------------------------------------------------------------------

const char* kTwoStages = R"(
[[stage]]
name = "frictional"
cycles = 20
[[stage]]
name = "frictionless"
cycles = 30
[stage.grains]
mu = 0
)";

// --set values replace or add keys before interpretation, including on stage k (1-based).
TEST(run_file, OverridesSetKeysIncludingStages) {
  const RunConfig c =
      parse(kTwoStages, {"system.N=4000", "grains.mu=0.25", "drive.Gamma=2.5", "stage.2.plate.mu=0",
                         "stage.1.cycles = 80", "system.walls=xy", "system.initial_state=runs/a b/state.h5",
                         "output.strobe_phase=0.5", "stage.2.name=\"no friction\""});
  EXPECT_EQ(c.system.N, 4000);
  EXPECT_TRUE(c.system.walls_x && c.system.walls_y);  // bare word = string
  EXPECT_EQ(c.system.initial_state, "runs/a b/state.h5");
  EXPECT_EQ(c.output.strobe_phase, 0.5);
  EXPECT_EQ(c.stages[0].params.grains.mu, 0.25);  // [grains] was created by the override
  EXPECT_EQ(c.stages[0].params.drive.Gamma, 2.5);
  EXPECT_EQ(c.stages[0].cycles, 80);
  EXPECT_EQ(c.stages[0].params.plate.mu, 0.5);
  EXPECT_EQ(c.stages[1].params.plate.mu, 0.0);
  EXPECT_EQ(c.stages[1].params.grains.mu, 0.0);
  EXPECT_EQ(c.stages[1].params.drive.Gamma, 2.5);  // inherited
  EXPECT_EQ(c.stages[1].name, "no friction");

  // The later override of a key wins; a ramp can be changed through its table.
  EXPECT_EQ(parse("cycles = 1\n", {"cycles=5", "cycles=7"}).stages[0].cycles, 7);
  const RunConfig r =
      parse("[[stage]]\ncycles = 1\nramp = { key = \"drive.Gamma\", from = 3.5, to = 2.1, step = -0.1 }\n",
            {"stage.1.ramp.to=3.0"});
  EXPECT_EQ(r.stages.size(), 6u);
}

// Bad overrides are refused: unknown keys (with the override named), wrong types, missing
// stages, malformed text.
TEST(run_file, BadOverridesRefused) {
  const std::string m =
      error_of("cycles = 1\n", {"unknown key 'grains.e00' in [grains]"}, {"grains.e00=0.5"});
  EXPECT_EQ(m.rfind("--set grains.e00=0.5: ", 0), 0u) << m;
  EXPECT_EQ(error_key("cycles = 1\n", {"grains.e00=0.5"}), "grains.e00");
  error_of("cycles = 1\n", {"--set grain.mu=0", "unknown key 'grain' at the top level"}, {"grain.mu=0"});
  error_of("cycles = 1\n", {"--set system.N=abc: system.N must be an integer, got string"}, {"system.N=abc"});
  error_of("cycles = 1\n", {"--set grains.e0=1.3: grains.e0 = 1.3 is out of range: allowed [0, 1]"},
           {"grains.e0=1.3"});
  error_of(kTwoStages, {"--set stage.3.cycles=5", "there is no stage 3", "2 [[stage]] tables"},
           {"stage.3.cycles=5"});
  error_of(kTwoStages, {"stage.<k>.<key>"}, {"stage.0.cycles=5"});
  error_of(kTwoStages, {"stage.<k>.<key>"}, {"stage.cycles=5"});
  error_of(kTwoStages,
           {"--set stage.2.grains.muu=0", "unknown key 'stage.2.grains.muu' in [stage.grains] of stage 2"},
           {"stage.2.grains.muu=0"});
  error_of("cycles = 1\n", {"no stage 1", "0 [[stage]] tables"}, {"stage.1.cycles=5"});
  error_of("cycles = 1\n", {"--set drive.Gamma", "expected key=value"}, {"drive.Gamma"});
  error_of("cycles = 1\n", {"is not a dotted key"}, {"grains..mu=1"});
  error_of("cycles = 1\n", {"--set cycles.x=1", "cycles is not a table (got integer)"}, {"cycles.x=1"});
}

// An override of a top-level parameter that stage 1 changes itself has no effect and warns (a
// stage that only restates the value does not: test_io_run_file_restate.cpp).
TEST(run_file, MaskedOverrideWarns) {
  std::vector<std::string> warnings;
  parse("[[stage]]\ncycles = 1\n[stage.drive]\nGamma = 3.5\n", {"drive.Gamma=2.5", "drive.fstar=0.25"},
        &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("--set drive.Gamma=2.5 has no effect"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("stage 1 sets drive.Gamma itself"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("stage.1.drive.Gamma=..."), std::string::npos) << warnings[0];

  warnings.clear();
  parse("[[stage]]\ncycles = 1\nramp = { key = \"grains.mu\", from = 0.5, to = 0, step = -0.5 }\n",
        {"grains.mu=0.1", "plate.mu=0.1"}, &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("--set grains.mu=0.1 has no effect: stage 1 ramps grains.mu"), std::string::npos)
      << warnings[0];

  warnings.clear();
  parse("[[stage]]\ncycles = 1\n[stage.drive]\nA = 1\nf = 0.5\n", {"drive.fstar=0.25"}, &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("gives the drive in the (A, f) form"), std::string::npos) << warnings[0];
}

// ---- warnings ----------------------------------------------------------------------------------

// Gamma < 1 is legal but warns, in either drive form; a normal run gives no warnings.
TEST(run_file, GammaBelowOneWarns) {
  std::vector<std::string> warnings;
  const RunConfig c = parse("cycles = 1\n[drive]\nGamma = 0.8\n", {}, &warnings);
  EXPECT_EQ(c.stages[0].params.drive.Gamma, 0.8);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("Gamma = 0.8 < 1"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("'run'"), std::string::npos) << warnings[0];

  warnings.clear();
  parse("cycles = 1\n[drive]\nA = 0.1\nf = 0.5\n", {}, &warnings);  // Gamma = 0.1 pi^2 = 0.99
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("Gamma = A (2 pi f)^2 / g = 0.987"), std::string::npos) << warnings[0];

  warnings.clear();
  parse("[[stage]]\ncycles = 1\nramp = { key = \"drive.Gamma\", from = 1.2, to = 0.8, step = -0.2 }\n", {},
        &warnings);
  EXPECT_EQ(warnings.size(), 1u);  // only the stage at 0.8

  warnings.clear();
  parse("cycles = 1\n", {}, &warnings);
  EXPECT_TRUE(warnings.empty());
  EXPECT_NO_THROW(parse("cycles = 1\n[drive]\nGamma = 0.5\n"));  // no warnings vector: fine
}

// ---- round trips -------------------------------------------------------------------------------

// A configuration with every feature, for the round trips.
RunConfig rich_config() {
  return parse(R"(
[system]
depth = 4.4
Lx = 100.3
Ly = 3
seed = 9007199254740993
walls = "y"
lid = 12.5
diameter = 1.0000000000000002
K = 0.3333333333333333
gravity = 0.981
initial_speed = 1e-7
initial_state = "dir/with \"quotes\" and \\ backslash\tand tab.h5"
[grains]
e0 = 0.30000000000000004
law = "constant"
tc = 1e-5
[sidewalls]
mu = 0
beta0 = -1
[drive]
Gamma = 2.9
fstar = 0.27
[output]
strobe_phase = 0.95
gsd_every = 0
field_phases = 13
progress_seconds = 1e300

[[stage]]
name = "warm up"
cycles = 10
[[stage]]
name = "down"
cycles = 2
ramp = { key = "drive.Gamma", from = 3.5, to = 2.1, step = -0.1 }
[[stage]]
name = "amplitude"
cycles = 3
[stage.drive]
A = 1.7
f = 0.123456789
[stage.plate]
e0 = 0.5
mu = 0
)");
}

// parse_run_file(to_toml(c)) reproduces c exactly, and writing is stable.
TEST(run_file, TomlRoundTripIsExact) {
  for (const RunConfig& c : {osc::io::demo_config(), rich_config(), parse("cycles = 3\n")}) {
    const std::string text = osc::io::to_toml(c);
    const RunConfig back = parse_run_file(text, {}, "written.toml");
    EXPECT_SAME_CONFIG(back, c);
    EXPECT_EQ(osc::io::to_toml(back), text);
  }
  const RunConfig rich = rich_config();
  EXPECT_EQ(rich.stages.size(), 17u);
  EXPECT_EQ(rich.system.N, std::llround(4.4 * 0.58 * 100.3 * 3 / (std::numbers::pi / 6)));

  // The written file is readable TOML with every stage fully written out.
  const std::string text = osc::io::to_toml(osc::io::demo_config());
  for (const char* part : {"[system]", "N = 8900", "walls = \"none\"", "[output]", "[[stage]]",
                           "name = \"pattern\"", "cycles = 60", "[stage.grains]", "[stage.plate]",
                           "[stage.sidewalls]", "[stage.drive]", "Gamma = 3.0", "fstar = 0.3", "depth = 0.0"})
    EXPECT_NE(text.find(part), std::string::npos) << part << " in\n" << text;
  EXPECT_EQ(text.find("A = "), std::string::npos) << "inactive drive keys are not written";

  RunConfig huge_seed = osc::io::demo_config();
  huge_seed.system.seed = ~0ull;
  EXPECT_THROW(osc::io::to_toml(huge_seed), ConfigError);
}

// to_json writes the same document; every value reads back equal.
TEST(run_file, JsonHasTheSameValues) {
  const RunConfig c = rich_config();
  const auto j = nlohmann::json::parse(osc::io::to_json(c));
  EXPECT_EQ(j["system"]["N"].get<std::int64_t>(), c.system.N);
  EXPECT_EQ(j["system"]["K"].get<double>(), c.system.K);
  EXPECT_EQ(j["system"]["walls"].get<std::string>(), "y");
  EXPECT_EQ(j["system"]["initial_state"].get<std::string>(), c.system.initial_state);
  EXPECT_EQ(j["output"]["field_phases"].get<std::int64_t>(), 13);
  ASSERT_EQ(j["stage"].size(), c.stages.size());
  for (std::size_t i = 0; i < c.stages.size(); ++i) {
    const auto& js = j["stage"][i];
    const Stage& s = c.stages[i];
    EXPECT_EQ(js["name"].get<std::string>(), s.name);
    EXPECT_EQ(js["cycles"].get<std::int64_t>(), s.cycles);
    EXPECT_EQ(js["grains"]["e0"].get<double>(), s.params.grains.e0);
    EXPECT_EQ(js["grains"]["law"].get<std::string>(), "constant");
    EXPECT_EQ(js["plate"]["mu"].get<double>(), s.params.plate.mu);
    EXPECT_EQ(js["sidewalls"]["beta0"].get<double>(), s.params.sidewalls.beta0);
    if (s.params.drive.by_amplitude) {
      EXPECT_EQ(js["drive"]["A"].get<double>(), s.params.drive.A);
      EXPECT_EQ(js["drive"]["f"].get<double>(), s.params.drive.f);
      EXPECT_FALSE(js["drive"].contains("Gamma"));
    } else {
      EXPECT_EQ(js["drive"]["Gamma"].get<double>(), s.params.drive.Gamma);
      EXPECT_EQ(js["drive"]["fstar"].get<double>(), s.params.drive.fstar);
      EXPECT_FALSE(js["drive"].contains("A"));
    }
  }
}

// ---- demo and files ----------------------------------------------------------------------------

// The demo is the paper's quasi-2D frictional layer.
TEST(run_file, DemoConfigIsThePapersQuasi2DLayer) {
  const RunConfig c = osc::io::demo_config();
  EXPECT_EQ(c.system.N, 8900);
  EXPECT_EQ(c.system.Lx, 200.0);
  EXPECT_EQ(c.system.Ly, 10.0);
  EXPECT_FALSE(c.system.walls_x);
  EXPECT_FALSE(c.system.walls_y);
  EXPECT_EQ(c.system.depth, 0.0);  // derived: H = 8900 (pi/6) / (0.58 * 2000) = 4.0
  EXPECT_NEAR(8900 * (std::numbers::pi / 6) / (0.58 * 200 * 10), 4.0, 0.02);
  ASSERT_EQ(c.stages.size(), 1u);
  const Stage& s = c.stages[0];
  EXPECT_EQ(s.name, "pattern");
  EXPECT_EQ(s.cycles, 60);
  for (const Material* m : {&s.params.grains, &s.params.plate}) {
    EXPECT_EQ(m->e0, 0.7);
    EXPECT_EQ(m->beta0, 0.35);
    EXPECT_EQ(m->mu, 0.5);
    EXPECT_EQ(m->law, RestitutionLaw::VelocityDependent);
    EXPECT_EQ(m->tc, 0.0);
  }
  EXPECT_FALSE(s.params.drive.by_amplitude);
  EXPECT_EQ(s.params.drive.Gamma, 3.0);
  EXPECT_EQ(s.params.drive.fstar, 0.3);
  EXPECT_EQ(c.output.strobe_every, 1);  // consecutive cycles: the f/2 response shows
}

// load_run_file reads a file (naming it in messages) and names a missing path.
TEST(run_file, LoadRunFile) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("osc_run_file_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "run.toml").string();
  { std::ofstream(path) << "[system]\nN = 123\n[[stage]]\ncycles = 4\n[stage.grains]\ne0 = 2\n"; }
  try {
    osc::io::load_run_file(path);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":6: stage.1.grains.e0 = 2 is out of range"),
              std::string::npos)
        << e.what();
  }
  const RunConfig c = osc::io::load_run_file(path, {"stage.1.grains.e0=0.9"});
  EXPECT_EQ(c.system.N, 123);
  EXPECT_EQ(c.stages[0].params.grains.e0, 0.9);

  const std::string missing = (dir / "nope.toml").string();
  try {
    osc::io::load_run_file(missing);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

// RunFileOptions: the run may be one table of a larger document (a sweep file's [base]), read
// with the same checks and the document's line numbers; overrides may carry another label.
TEST(run_file, RunFromATableOfTheDocument) {
  const std::string text =
      "[axes]\n"                      // 1
      "x = [1]\n"                     // 2
      "[base.system]\n"               // 3
      "N = 321\n"                     // 4
      "[base.grains]\n"               // 5
      "mu = 0.25\n"                   // 6
      "[[base.stage]]\n"              // 7
      "cycles = 3\n";                 // 8
  osc::io::RunFileOptions table;
  table.table = "base";
  const RunConfig c = parse_run_file(text, {"drive.Gamma=2.5"}, "s.toml", nullptr, table);
  EXPECT_EQ(c.system.N, 321);
  ASSERT_EQ(c.stages.size(), 1u);
  EXPECT_EQ(c.stages[0].params.grains.mu, 0.25);
  EXPECT_EQ(c.stages[0].params.drive.Gamma, 2.5);

  // Errors inside the table keep the document's lines; keys are named relative to the table.
  try {
    parse_run_file("[base.grains]\n\ne0 = 3\n[[base.stage]]\ncycles = 1\n", {}, "s.toml", nullptr, table);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("s.toml:3: grains.e0 = 3 is out of range"), std::string::npos) << e.what();
    EXPECT_EQ(e.key(), "grains.e0");
  }
  // A missing table is named.
  try {
    parse_run_file("[axes]\nx = [1]\n", {}, "s.toml", nullptr, table);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no [base] table"), std::string::npos) << e.what();
  }
  // The override label replaces "--set" in messages and warnings.
  osc::io::RunFileOptions labelled = table;
  labelled.override_label = "s.toml: axis";
  try {
    parse_run_file(text, {"drive.Gama=2"}, "s.toml", nullptr, labelled);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).find("s.toml: axis drive.Gama=2: unknown key 'drive.Gama'"), 0u) << e.what();
  }
  std::vector<std::string> warnings;
  parse_run_file("[[base.stage]]\ncycles = 1\n[base.stage.drive]\nGamma = 3.5\n", {"drive.Gamma=2"}, "s.toml",
                 &warnings, labelled);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].find("s.toml: axis drive.Gamma=2 has no effect"), 0u) << warnings[0];
}

// A message about one key that points at another key's overridden value names the override
// (it used to say "<file>:1", the line of the override's own one-line document).
TEST(run_file, MessageAboutAnOverriddenValueNamesTheOverride) {
  try {
    parse_run_file("[[stage]]\ncycles = 1\n", {"drive.A=0.5"}, "run.toml");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).find("--set drive.A=0.5: drive.A is given without drive.f"), 0u) << e.what();
  }
}

// A mid-run change (the Python module's Simulation.change) is read like a stage's tables: the
// same checks and messages, keys by their dotted path, the stages' rule for the drive's forms.
TEST(run_file, ChangeParametersByTheRulesOfStages) {
  Parameters p;  // Gamma 3, fstar 0.3, mu 0.5
  const Parameters q = osc::io::change_parameters(p, {"drive.Gamma=2.5", "plate.mu=0"});
  EXPECT_EQ(q.drive.Gamma, 2.5);
  EXPECT_EQ(q.drive.fstar, 0.3);  // within a form a missing key keeps its value
  EXPECT_EQ(q.plate.mu, 0.0);
  EXPECT_EQ(q.grains.mu, 0.5);
  const Parameters r = osc::io::change_parameters(p, {"drive.A=0.2", "drive.f=0.4"});
  EXPECT_TRUE(r.drive.by_amplitude);
  EXPECT_EQ(r.drive.A, 0.2);
  const auto error = [&](std::vector<std::string> changes) {
    try {
      osc::io::change_parameters(p, changes);
    } catch (const ConfigError& e) {
      return std::pair<std::string, std::string>{e.what(), e.key()};
    }
    return std::pair<std::string, std::string>{"no error", ""};
  };
  EXPECT_EQ(error({"grains.e0=1.5"}),
            (std::pair<std::string, std::string>{"change grains.e0=1.5: grains.e0 = 1.5 is out of range: allowed [0, 1]",
                                                 "grains.e0"}));
  EXPECT_EQ(error({"grains.e00=1"}).second, "grains.e00");
  EXPECT_EQ(error({"drive.A=0.2"}).second.rfind("drive.", 0), 0u);  // switching form needs both keys
  EXPECT_EQ(error({"system.N=10"}).second, "system.N");             // not a parameter
  EXPECT_EQ(error({"cycles=3"}).second, "cycles");
}

}  // namespace
