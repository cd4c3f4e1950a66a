// Tests of sweep files: axis ranges and lists, expansion into points, and the refusals
// (sweep/sweep_file.hpp). The suite is named sweep_file (`ctest -R sweep_file`).
#include "sweep/sweep_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "io/run_file.hpp"
#include "sweep/sweep_dir.hpp"

namespace {

using osc::io::ConfigError;
using osc::sweep::Axis;
using osc::sweep::parse_sweep_file;
using osc::sweep::Sweep;

const std::string kBase =
    "[base.system]\n"   // 1
    "N = 200\n"         // 2
    "Lx = 10\n"         // 3
    "Ly = 10\n"         // 4
    "[[base.stage]]\n"  // 5
    "name = \"warm\"\n" // 6
    "cycles = 2\n"      // 7
    "[[base.stage]]\n"  // 8
    "name = \"measure\"\n"  // 9
    "cycles = 4\n";     // 10

Sweep with_axes(const std::string& axes) { return parse_sweep_file(kBase + "[axes]\n" + axes, "s.toml"); }

// The message of the ConfigError that parsing `axes` (after kBase) throws; "" when none.
std::string refusal(const std::string& axes, std::string* key = nullptr) {
  try {
    with_axes(axes);
  } catch (const ConfigError& e) {
    if (key) *key = e.key();
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

Axis range(const std::string& r) {
  Axis a;
  osc::sweep::expand_range(r, "where", "drive.Gamma", a);
  return a;
}

TEST(sweep_file, RangeIncludesItsEndAndSnapsRounding) {
  const Axis a = range("2.0:0.5:7.0");
  ASSERT_EQ(a.values.size(), 11u);
  EXPECT_EQ(a.values.front(), "2.0");
  EXPECT_EQ(a.values[1], "2.5");
  EXPECT_EQ(a.values.back(), "7.0");
  EXPECT_EQ(a.labels.front(), "2");
  EXPECT_EQ(a.labels.back(), "7");
  EXPECT_TRUE(a.numeric);

  const Axis b = range("0.1:0.1:0.5");  // 0.1 + 2 x 0.1 is 0.30000000000000004 unsnapped
  ASSERT_EQ(b.numbers.size(), 5u);
  EXPECT_EQ(b.numbers[2], 0.3);
  EXPECT_EQ(b.values[2], "0.3");
  EXPECT_EQ(b.numbers[4], 0.5);

  const Axis c = range("7:-0.5:2");  // counting down
  ASSERT_EQ(c.values.size(), 11u);
  EXPECT_EQ(c.numbers.front(), 7.0);
  EXPECT_EQ(c.numbers.back(), 2.0);

  const Axis d = range("2:0.5:2.9");  // never past stop
  ASSERT_EQ(d.numbers.size(), 2u);
  EXPECT_EQ(d.numbers.back(), 2.5);

  const Axis e = range("3.5:1:3.5");  // start = stop: one value
  ASSERT_EQ(e.values.size(), 1u);
  EXPECT_EQ(e.values[0], "3.5");
}

TEST(sweep_file, IntegerRangeGivesIntegers) {
  const Axis a = range("1:2:8");
  EXPECT_EQ(a.values, (std::vector<std::string>{"1", "3", "5", "7"}));
  const Axis b = range(" 4 : -1 : 2 ");
  EXPECT_EQ(b.values, (std::vector<std::string>{"4", "3", "2"}));
}

TEST(sweep_file, EmptyOrMalformedRangesAreRefused) {
  const auto message = [](const std::string& r) {
    try {
      range(r);
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), "drive.Gamma");
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_TRUE(contains(message("3:0.5:2"), "is empty: from 3 in steps of 0.5 it never reaches 2"))
      << message("3:0.5:2");
  EXPECT_TRUE(contains(message("3:0.5:2"), "\"3:-0.5:2\""));  // the fix is suggested
  EXPECT_TRUE(contains(message("2:-1:5"), "is empty"));
  EXPECT_TRUE(contains(message("3:1:2"), "is empty"));  // integers too
  EXPECT_TRUE(contains(message("2:0:7"), "the step must not be 0"));
  EXPECT_TRUE(contains(message("2:0.0:7"), "the step must not be 0"));
  EXPECT_TRUE(contains(message("2-7"), "a range is \"start:step:stop\""));
  EXPECT_TRUE(contains(message("2:0.5"), "expected 3 numbers"));
  EXPECT_TRUE(contains(message("a:1:2"), "'a' is not a number"));
  EXPECT_TRUE(contains(message("1:inf:2"), "not a finite number"));
  EXPECT_TRUE(contains(message("0:1e-9:1"), "values: at most 100000"));
}

TEST(sweep_file, PointsAreTheProductFirstAxisSlowest) {
  const Sweep s = with_axes("\"drive.Gamma\" = \"2.0:0.5:3.0\"\ndrive.fstar = [0.3, 0.5]\n");
  ASSERT_EQ(s.axes.size(), 2u);
  EXPECT_EQ(s.axes[0].key, "drive.Gamma");
  EXPECT_EQ(s.axes[0].line, 12);
  EXPECT_EQ(s.axes[1].key, "drive.fstar");  // an unquoted dotted key
  ASSERT_EQ(s.points.size(), 6u);
  const double gamma[] = {2.0, 2.0, 2.5, 2.5, 3.0, 3.0};
  const double fstar[] = {0.3, 0.5, 0.3, 0.5, 0.3, 0.5};
  for (std::size_t i = 0; i < 6; ++i) {
    const auto& p = s.points[i];
    EXPECT_EQ(p.index, i);
    EXPECT_EQ(p.name, osc::sweep::point_name(i, 6));
    ASSERT_EQ(p.config.stages.size(), 2u);
    for (const auto& st : p.config.stages) {  // a top-level parameter reaches every stage
      EXPECT_EQ(st.params.drive.Gamma, gamma[i]) << i;
      EXPECT_EQ(st.params.drive.fstar, fstar[i]) << i;
    }
    EXPECT_EQ(p.config.system.N, 200);
    EXPECT_EQ(p.config.system.seed, 1u);  // the base's seed for every point
    EXPECT_EQ(p.config_toml, osc::io::to_toml(p.config));
  }
  EXPECT_EQ(s.points[3].overrides, (std::vector<std::string>{"drive.Gamma=2.5", "drive.fstar=0.5"}));
  EXPECT_EQ(s.describe(3), "drive.Gamma=2.5 drive.fstar=0.5");
  EXPECT_EQ(s.points[0].name, "0000");
  EXPECT_TRUE(s.warnings.empty());
}

TEST(sweep_file, AnyRunKeyIsAnAxis) {
  const Sweep s = with_axes(
      "\"grains.mu\" = [0, 0.5]\n"
      "\"stage.2.plate.e0\" = [0.5, 0.9]\n"
      "\"system.walls\" = [\"none\", \"xy\"]\n"
      "\"system.seed\" = \"1:1:2\"\n");
  ASSERT_EQ(s.points.size(), 16u);
  const auto& last = s.points.back();
  EXPECT_EQ(last.config.stages[0].params.grains.mu, 0.5);
  EXPECT_EQ(last.config.stages[0].params.plate.e0, 0.7);  // stage 1 keeps the default
  EXPECT_EQ(last.config.stages[1].params.plate.e0, 0.9);
  EXPECT_TRUE(last.config.system.walls_x && last.config.system.walls_y);
  EXPECT_EQ(last.config.system.seed, 2u);
  EXPECT_FALSE(s.axes[2].numeric);
  EXPECT_EQ(s.axes[2].values[1], "\"xy\"");
  EXPECT_EQ(s.axes[2].labels[1], "xy");
  EXPECT_EQ(s.axes[3].values, (std::vector<std::string>{"1", "2"}));
}

TEST(sweep_file, BadAxisKeysAreRefusedNamingTheKeyAndLine) {
  std::string key;
  std::string m = refusal("\"drive.Gama\" = [2, 3]\n", &key);
  EXPECT_EQ(m.find("s.toml:12: axis drive.Gama=2: unknown key 'drive.Gama' in [drive]"), 0u) << m;
  EXPECT_EQ(key, "drive.Gama");
  m = refusal("grains.muu = [0]\n", &key);
  EXPECT_TRUE(contains(m, "unknown key 'grains.muu'")) << m;
  m = refusal("\"bogus\" = [1]\n");
  EXPECT_TRUE(contains(m, "unknown key 'bogus' at the top level")) << m;
  m = refusal("\"stage.9.cycles\" = [1, 2]\n");
  EXPECT_TRUE(contains(m, "there is no stage 9")) << m;
  m = refusal("\"drive.Gamma\" = [0, 3]\n", &key);
  EXPECT_TRUE(contains(m, "s.toml:12: axis drive.Gamma=0: drive.Gamma = 0 is out of range: allowed (0, 1000]")) << m;
  EXPECT_EQ(key, "drive.Gamma");
  m = refusal("\"system.N\" = [1.5]\n");
  EXPECT_TRUE(contains(m, "system.N must be an integer")) << m;
  m = refusal("\"system.walls\" = [\"q\"]\n");
  EXPECT_TRUE(contains(m, "system.walls = \"q\" is not allowed")) << m;
}

TEST(sweep_file, EmptyAndMalformedAxesAreRefused) {
  std::string m = refusal("\"drive.Gamma\" = []\n");
  EXPECT_TRUE(contains(m, "s.toml:12: axis \"drive.Gamma\" = [] is empty")) << m;
  m = refusal("\"drive.Gamma\" = \"3:0.5:2\"\n");
  EXPECT_TRUE(contains(m, "s.toml:12: axis \"drive.Gamma\" = \"3:0.5:2\" is empty")) << m;
  m = refusal("\"drive.Gamma\" = 3.0\n");
  EXPECT_TRUE(contains(m, "an axis is a list of values [a, b, ...] or a range")) << m;
  EXPECT_TRUE(contains(m, "(one value: [3.0])")) << m;
  m = refusal("\"drive.Gamma\" = [[1, 2]]\n");
  EXPECT_TRUE(contains(m, "is not a value an axis can take")) << m;
  m = refusal("");
  EXPECT_TRUE(contains(m, "[axes] has no axes")) << m;
  m = refusal("\"drive.Gamma\" = [2]\ndrive.Gamma = [3]\n");
  EXPECT_TRUE(contains(m, "axis \"drive.Gamma\" is given twice")) << m;
}

TEST(sweep_file, AxesThatChangeNothingOrRepeatAPointAreRefused) {
  // Stage 1 changes drive.Gamma itself: the top-level axis would have no effect (a stage that
  // only restated the inherited Gamma = 3 would not pin it: test_io_run_file_restate.cpp).
  const std::string masked =
      "[base.system]\nN = 200\nLx = 10\nLy = 10\n[[base.stage]]\ncycles = 2\n[base.stage.drive]\nGamma = 3.5\n"
      "[axes]\n\"drive.Gamma\" = [2, 4]\n";
  try {
    parse_sweep_file(masked, "s.toml");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_TRUE(contains(e.what(), "s.toml:10: axis drive.Gamma=2 has no effect: stage 1 sets drive.Gamma itself"))
        << e.what();
    EXPECT_TRUE(contains(e.what(), "stage.1.drive.Gamma")) << e.what();  // where to put it instead
    EXPECT_EQ(e.key(), "drive.Gamma");
  }
  const std::string m = refusal("\"drive.Gamma\" = [3, 3.0]\n");
  EXPECT_TRUE(contains(m, "points 0000 (drive.Gamma=3) and 0001 (drive.Gamma=3.0) are the same run")) << m;
}

TEST(sweep_file, TheFileNeedsBaseAndAxesAndNothingElse) {
  const auto m = [](const std::string& text) {
    try {
      parse_sweep_file(text, "s.toml");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_TRUE(contains(m("[axes]\n\"drive.Gamma\" = [2]\n"), "needs a [base] table")) << m("[axes]\n");
  EXPECT_TRUE(contains(m(kBase), "needs an [axes] table"));
  EXPECT_TRUE(contains(m(kBase + "[axes]\n\"drive.Gamma\" = [2]\n[system]\nN = 3\n"),
                       "unknown key 'system' at the top level of a sweep file"));
  EXPECT_TRUE(contains(m("base = 3\n[axes]\nx = [1]\n"), "base must be a table"));
  EXPECT_TRUE(contains(m("[base\n"), "invalid TOML"));
  // The base is checked like a run file, with the sweep file's lines.
  const std::string bad_base = "[base.grains]\ne0 = 1.3\n[[base.stage]]\ncycles = 2\n[axes]\n\"drive.Gamma\" = [2]\n";
  EXPECT_TRUE(contains(m(bad_base), "s.toml:2: grains.e0 = 1.3 is out of range")) << m(bad_base);
  EXPECT_TRUE(contains(m("[base.system]\nN = 3\n[axes]\n\"drive.Gamma\" = [2]\n"), "no stages")) << m("");
  // Too many points.
  EXPECT_TRUE(contains(m(kBase + "[axes]\n\"system.seed\" = \"0:1:999\"\n\"grains.mu\" = \"0:0.001:0.2\"\n"),
                       "points: at most 100000"));
}

TEST(sweep_file, WarningsArePassedOnOnce) {
  const Sweep s = with_axes("\"drive.Gamma\" = [0.5, 2]\n\"grains.mu\" = [0, 0.5]\n");
  ASSERT_EQ(s.warnings.size(), 2u);  // Gamma < 1, once per stage, not once per point
  EXPECT_TRUE(contains(s.warnings[0], "point 0000 (drive.Gamma=0.5 grains.mu=0): stage 1")) << s.warnings[0];
  EXPECT_TRUE(contains(s.warnings[0], "< 1")) << s.warnings[0];
}

TEST(sweep_file, NamesAndDetection) {
  EXPECT_EQ(osc::sweep::point_name(7, 12), "0007");
  EXPECT_EQ(osc::sweep::point_name(7, 10000), "0007");
  EXPECT_EQ(osc::sweep::point_name(7, 10001), "00007");
  EXPECT_TRUE(osc::sweep::looks_like_sweep_file(kBase + "[axes]\n"));
  EXPECT_FALSE(osc::sweep::looks_like_sweep_file("[system]\nN = 3\ncycles = 2\n"));
  EXPECT_FALSE(osc::sweep::looks_like_sweep_file("[[[ not toml"));
}

TEST(sweep_file, PointsCsvListsTheAxisValues) {
  const Sweep s = with_axes("\"drive.Gamma\" = [2, 3]\n\"system.walls\" = [\"x\", \"y\"]\n");
  EXPECT_EQ(osc::sweep::points_csv(s),
            "index,point,drive.Gamma,system.walls\n"
            "0,0000,2,x\n1,0001,2,y\n2,0002,3,x\n3,0003,3,y\n");
}

}  // namespace
