// --set on a top-level parameter against stages that restate it (io/run_file.hpp, "Overrides"):
// a stage key equal to the value the stage inherits is no change and must not pin the value; a
// stage that really changes it keeps its value, and the override that cannot reach stage 1 warns.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "io/run_file.hpp"

namespace osc::io {
namespace {

struct Parsed {
  RunConfig config;
  std::vector<std::string> warnings;
};

Parsed parse(const std::string& text, const std::vector<std::string>& overrides) {
  Parsed p;
  p.config = parse_run_file(text, overrides, "test.toml", &p.warnings);
  return p;
}

TEST(RunFileRestate, DemoFollowsTopLevelDriveOverride) {
  // The demo is read from to_toml(demo_config()), whose stage writes out every parameter: the
  // README's `oscillon run --set drive.Gamma=2.5` must run at 2.5 (it ran at 3 with a warning).
  const Parsed p = parse(to_toml(demo_config()), {"drive.Gamma=2.5", "system.N=4000"});
  ASSERT_EQ(p.config.stages.size(), 1u);
  EXPECT_DOUBLE_EQ(p.config.stages[0].params.drive.Gamma, 2.5);
  EXPECT_DOUBLE_EQ(p.config.stages[0].params.drive.fstar, 0.3);
  EXPECT_EQ(p.config.system.N, 4000);
  EXPECT_TRUE(p.warnings.empty()) << p.warnings.front();
}

TEST(RunFileRestate, DemoFollowsTopLevelMaterialOverride) {
  const Parsed p = parse(to_toml(demo_config()), {"grains.mu=0", "plate.e0=0.9"});
  EXPECT_DOUBLE_EQ(p.config.stages[0].params.grains.mu, 0.0);
  EXPECT_DOUBLE_EQ(p.config.stages[0].params.plate.e0, 0.9);
  EXPECT_DOUBLE_EQ(p.config.stages[0].params.plate.mu, 0.5);  // untouched
  EXPECT_TRUE(p.warnings.empty());
}

TEST(RunFileRestate, RestatementIsDroppedRealChangeKept) {
  // Stage 1 restates Gamma = 3 (no change), stage 2 changes it to 2, stage 3 restates fstar.
  const std::string text = R"(
[drive]
Gamma = 3.0
fstar = 0.3
[[stage]]
cycles = 5
[stage.drive]
Gamma = 3.0
[[stage]]
cycles = 5
[stage.drive]
Gamma = 2.0
[[stage]]
cycles = 5
[stage.drive]
fstar = 0.3
)";
  const Parsed p = parse(text, {"drive.Gamma=2.5", "drive.fstar=0.4"});
  ASSERT_EQ(p.config.stages.size(), 3u);
  EXPECT_DOUBLE_EQ(p.config.stages[0].params.drive.Gamma, 2.5);
  EXPECT_DOUBLE_EQ(p.config.stages[1].params.drive.Gamma, 2.0);  // a real change stays
  EXPECT_DOUBLE_EQ(p.config.stages[2].params.drive.Gamma, 2.0);
  for (const auto& s : p.config.stages) EXPECT_DOUBLE_EQ(s.params.drive.fstar, 0.4);
  EXPECT_TRUE(p.warnings.empty());
}

TEST(RunFileRestate, RealConflictStillWarns) {
  const std::string text = R"(
[drive]
Gamma = 3.0
[[stage]]
cycles = 5
[stage.drive]
Gamma = 3.5
)";
  const Parsed p = parse(text, {"drive.Gamma=2.5"});
  EXPECT_DOUBLE_EQ(p.config.stages[0].params.drive.Gamma, 3.5);
  ASSERT_EQ(p.warnings.size(), 1u);
  EXPECT_NE(p.warnings[0].find("has no effect: stage 1 sets drive.Gamma itself"), std::string::npos) << p.warnings[0];
}

TEST(RunFileRestate, RampedKeyStillWarns) {
  const std::string text = R"(
[drive]
Gamma = 3.5
[[stage]]
cycles = 5
ramp = { key = "drive.Gamma", from = 3.5, to = 3.3, step = -0.1 }
)";
  const Parsed p = parse(text, {"drive.Gamma=2.5"});
  EXPECT_DOUBLE_EQ(p.config.stages[0].params.drive.Gamma, 3.5);
  ASSERT_EQ(p.warnings.size(), 1u);
  EXPECT_NE(p.warnings[0].find("stage 1 ramps drive.Gamma"), std::string::npos) << p.warnings[0];
}

TEST(RunFileRestate, RestatementIsJudgedOnTheFileNotTheOverride) {
  // Stage 1 gives Gamma = 2.5 against a top-level 3: a change, whatever the override says.
  const std::string text = R"(
[drive]
Gamma = 3.0
[[stage]]
cycles = 5
[stage.drive]
Gamma = 2.5
)";
  for (const char* o : {"drive.Gamma=4.0", "drive.Gamma=2.5"}) {
    const Parsed p = parse(text, {o});
    EXPECT_DOUBLE_EQ(p.config.stages[0].params.drive.Gamma, 2.5);
    EXPECT_EQ(p.warnings.size(), 1u) << o;
  }
}

TEST(RunFileRestate, StageOverrideOfARestatedKeyApplies) {
  // fig4's second stage restates fstar = 0.27; the paper pipeline sets it per stage.
  const std::string text = R"(
[drive]
Gamma = 2.0
fstar = 0.27
[[stage]]
cycles = 5
[[stage]]
cycles = 5
[stage.drive]
Gamma = 3.0
fstar = 0.27
)";
  const Parsed p = parse(text, {"stage.2.drive.fstar=0.44"});
  EXPECT_DOUBLE_EQ(p.config.stages[0].params.drive.fstar, 0.27);
  EXPECT_DOUBLE_EQ(p.config.stages[1].params.drive.fstar, 0.44);
  EXPECT_DOUBLE_EQ(p.config.stages[1].params.drive.Gamma, 3.0);
  const Parsed q = parse(text, {"drive.fstar=0.4"});
  EXPECT_DOUBLE_EQ(q.config.stages[1].params.drive.fstar, 0.4);
  EXPECT_DOUBLE_EQ(q.config.stages[1].params.drive.Gamma, 3.0);
}

TEST(RunFileRestate, DriveFormSwitchIsNotARestatement) {
  // A stage in the (A, f) form is a change of form even when it gives the same motion.
  const std::string text = R"(
[drive]
Gamma = 3.0
[[stage]]
cycles = 5
[stage.drive]
A = 1.0
f = 0.2
)";
  const Parsed p = parse(text, {"drive.Gamma=2.5"});
  EXPECT_TRUE(p.config.stages[0].params.drive.by_amplitude);
  EXPECT_EQ(p.warnings.size(), 1u);
}

TEST(RunFileRestate, WithoutOverridesNothingChanges) {
  const RunConfig demo = demo_config();
  EXPECT_EQ(to_toml(parse_run_file(to_toml(demo))), to_toml(demo));
}

}  // namespace
}  // namespace osc::io
