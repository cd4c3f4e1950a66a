#pragma once
// `oscillon check`: the compact summary of a resolved run and its estimated cost.
#include <string>

#include "core/config.hpp"

namespace osc::app {

// What a run is, in a few lines: N, the box, H, the drive (Gamma, f*, A, f), the materials, one
// line per stage with only what it changes, the total number of cycles, and the cost estimate.
// `source` names the run ("examples/fig1.toml", "built-in demo").
std::string run_summary(const RunConfig& config, const std::string& source);

// The estimated cost of a run, from the measured runs of paper/REPORT.md (CostCalibration in
// check.cpp): for each stage, N x cycles x the collisions per grain per cycle of the nearest
// measured run (by H, f*, N and whether the grains are frictional), at that run's collisions per
// second on one core of this project's machine.
struct CostEstimate {
  double collisions = 0.0;    // collision events (a pair once, plus plate and wall collisions)
  double core_seconds = 0.0;  // on one core of this project's machine
  std::string calibration;    // which measured run(s) and numbers it used
};
CostEstimate estimate_cost(const RunConfig& config);

}  // namespace osc::app
