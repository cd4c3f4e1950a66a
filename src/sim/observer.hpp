#pragma once
// Output and analysis are observers (HOOMD's triggers): the simulation fires them at chosen drive
// phases and at cycle boundaries; they read the engine, never change it.
#include <cstdint>
#include <string>
#include <string_view>

#include "core/config.hpp"
#include "sim/engine.hpp"

namespace osc::sim {

// Where the run stands: stage index, cycles done in the stage and in the whole run.
struct RunPosition {
  std::int32_t stage = 0;
  std::int64_t stage_cycle = 0;  // cycles completed in the current stage
  std::int64_t cycle = 0;        // cycles completed since the start of the run
};

struct Sample {
  std::int32_t index = 0;  // k of the trigger's phases
  double phase = 0.0;      // fraction of the cycle
};

// Fire every `every` cycles (on cycles with cycle % every == 0) at the drive phases
// phase + k / count, k = 0 .. count-1 (fractions of a cycle in [0, 1); 0 = plate at mid-point
// moving up). every = 0: never.
struct Trigger {
  std::int64_t every = 0;
  double phase = 0.0;
  std::int32_t count = 1;
  bool fires_on(std::int64_t cycle) const { return every > 0 && cycle % every == 0; }
  double phase_of(std::int32_t k) const { return phase + static_cast<double>(k) / count; }
};

struct Context {
  const RunConfig& config;
  const Stage& stage;
  RunPosition position;
};

class Observer {
 public:
  virtual ~Observer() = default;
  // When on_sample is wanted (default: never).
  virtual Trigger trigger() const { return {}; }
  virtual void on_sample(const Engine&, const Context&, const Sample&) {}
  // When a session of the run begins (fresh or resumed), before its first cycle.
  virtual void on_session_start(const Engine&, const Context&) {}
  // After every completed cycle (the engine is synchronized at the boundary).
  virtual void on_cycle_end(const Engine&, const Context&) {}
  // At the start of each stage, after its parameters took effect.
  virtual void on_stage_start(const Engine&, const Context&) {}
  // At the end of the run (or of this session of it).
  virtual void on_finish(const Engine&, const Context&) {}
  // Asked at every cycle boundary within the run's last stage (also before the first cycle a
  // session runs there, so a resumed run that had ended stays ended): true ends the run at this
  // boundary, before the stage's cycles are done (the settle rule, output::StrobeRecorder).
  virtual bool ends_run(const Context&) const { return false; }
  // Observers that accumulate across cycles save and restore their state in checkpoints.
  virtual std::string name() const { return {}; }
  virtual std::string save_state() const { return {}; }
  virtual void restore_state(std::string_view) {}
};

}  // namespace osc::sim
