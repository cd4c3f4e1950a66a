#pragma once
// A run: its stages executed in order on one engine, cycle by cycle, with observers fired at
// their drive phases. Parameters change only at cycle boundaries (phase 0, plate at mid-point),
// where the engine is synchronized; that makes every boundary a valid, bit-exact restart point.
#include <functional>
#include <memory>
#include <vector>

#include "core/config.hpp"
#include "sim/engine.hpp"
#include "sim/observer.hpp"

namespace osc::sim {

class Simulation {
 public:
  // `position` is where the engine's state stands (zero for a new run; from a checkpoint when
  // resuming). The engine must be synchronized at a cycle boundary (phase 0).
  Simulation(const RunConfig& config, Engine& engine, RunPosition position = {});

  void add_observer(Observer* o) { observers_.push_back(o); }

  enum class Outcome { Finished, Stopped };
  // Runs to the end, or until stop() returns true at a cycle boundary.
  Outcome run(const std::function<bool()>& stop = [] { return false; });

  const RunPosition& position() const { return pos_; }
  std::int64_t total_cycles() const;

  // The engine parameters of a stage: materials and drive (A, f).
  static void apply_stage(const RunConfig& config, const Stage& stage, Engine& engine);

 private:
  void run_cycle(const Context& ctx);

  const RunConfig& config_;
  Engine& engine_;
  RunPosition pos_;
  std::vector<Observer*> observers_;
};

}  // namespace osc::sim
