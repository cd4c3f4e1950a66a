// A change of parameters during a run splits the running stage (sim/simulation.hpp,
// change_parameters): the plan keeps its total length and its later stages, the part already run
// keeps its parameters, and a change at a stage's start replaces its parameters.
#include <gtest/gtest.h>

#include <stdexcept>

#include "sim/simulation.hpp"

namespace {

osc::RunConfig two_stages() {
  osc::RunConfig c;
  osc::Stage a, b;
  a.name = "a";
  a.cycles = 10;
  b.name = "b";
  b.cycles = 5;
  b.params.drive.Gamma = 2.5;
  c.stages = {a, b};
  return c;
}

TEST(stage_change, SplitsTheRunningStageAtTheBoundary) {
  osc::RunConfig c = two_stages();
  osc::Parameters p = c.stages[0].params;
  p.drive.Gamma = 2.0;
  EXPECT_EQ(osc::sim::change_parameters(c, 0, 4, 4, p), 1);
  ASSERT_EQ(c.stages.size(), 3u);
  EXPECT_EQ(c.stages[0].name, "a");
  EXPECT_EQ(c.stages[0].cycles, 4);
  EXPECT_EQ(c.stages[0].params.drive.Gamma, 3.0);
  EXPECT_EQ(c.stages[1].name, "a@4");
  EXPECT_EQ(c.stages[1].cycles, 6);
  EXPECT_EQ(c.stages[1].params.drive.Gamma, 2.0);
  EXPECT_EQ(c.stages[2].params.drive.Gamma, 2.5);  // the plan's next stage keeps its own
  // A second change in the split part is named after the stage, not after the split.
  EXPECT_EQ(osc::sim::change_parameters(c, 1, 2, 6, p), 2);
  EXPECT_EQ(c.stages[2].name, "a@6");
  EXPECT_EQ(c.stages[1].cycles + c.stages[2].cycles, 6);
}

TEST(stage_change, AtAStagesStartReplacesItsParameters) {
  osc::RunConfig c = two_stages();
  osc::Parameters p = c.stages[1].params;
  p.grains.mu = 0.0;
  EXPECT_EQ(osc::sim::change_parameters(c, 1, 0, 10, p), 1);
  EXPECT_EQ(c.stages.size(), 2u);
  EXPECT_EQ(c.stages[1].params.grains.mu, 0.0);
  EXPECT_THROW(osc::sim::change_parameters(c, 1, 5, 15, p), std::invalid_argument);  // past the stage
  EXPECT_THROW(osc::sim::change_parameters(c, 2, 0, 15, p), std::invalid_argument);  // no stage left
}

}  // namespace
