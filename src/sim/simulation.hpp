#pragma once
// A run: its stages executed in order on one engine, cycle by cycle, with observers fired at
// their drive phases. Parameters change only at cycle boundaries (phase 0, plate at mid-point),
// where the engine is synchronized; that makes every boundary a valid, bit-exact restart point.
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "core/config.hpp"
#include "sim/engine.hpp"
#include "sim/observer.hpp"

namespace osc::sim {

class Simulation {
 public:
  // `position` is where the engine's state stands (zero for a new run; from a checkpoint when
  // resuming). The engine must be synchronized at a cycle boundary (phase 0). The configuration
  // is read at every call (its stages may change between calls, see change_parameters).
  Simulation(const RunConfig& config, Engine& engine, RunPosition position = {});

  void add_observer(Observer* o) { observers_.push_back(o); }

  enum class Outcome { Finished, Stopped };
  // Runs to the end, or until stop() returns true at a cycle boundary (a cycle in progress,
  // see advance_to_phase, is completed first). The observers' on_finish is called either way.
  // The end is the last stage's last cycle, or an earlier boundary of the last stage where an
  // observer's ends_run() says so (the settle rule): then ended_early() is true.
  Outcome run(const std::function<bool()>& stop = [] { return false; });

  // Advances within the cycle in progress (the next cycle is begun when none is: at a stage's
  // start its parameters take effect first) to `phase`, a fraction of the cycle in [0, 1),
  // firing the observers' samples at phases up to and including it. The cycle is completed by
  // the next run(). Throws std::invalid_argument for a phase outside [0, 1) or behind the
  // cycle's, std::logic_error when the run has finished.
  void advance_to_phase(double phase);
  // Whether a cycle is in progress (advance_to_phase began one), and how far it got.
  bool in_cycle() const { return cycle_.has_value(); }
  double cycle_phase() const { return cycle_ ? cycle_->reached : 0.0; }

  const RunPosition& position() const { return pos_; }
  std::int64_t total_cycles() const;
  bool finished() const { return ended_early_ || pos_.cycle >= total_cycles(); }
  bool ended_early() const { return ended_early_; }

  // The engine parameters of a stage: materials and drive (A, f).
  static void apply_stage(const RunConfig& config, const Stage& stage, Engine& engine);

 private:
  struct CycleInProgress {
    double t0 = 0.0, period = 0.0;
    std::vector<std::pair<Sample, Observer*>> samples;  // in phase order
    std::size_t next = 0;                               // the first not fired yet
    double reached = 0.0;                               // phase the engine stands at
  };
  void begin_cycle();
  void fire_samples_up_to(double phase);
  void end_cycle();
  void to_next_stage_if_done();  // a completed stage: on to the next (position only)
  bool an_observer_ends_run() const;  // in the last stage, between cycles
  Context context() const;

  const RunConfig& config_;
  Engine& engine_;
  RunPosition pos_;
  std::vector<Observer*> observers_;
  std::optional<CycleInProgress> cycle_;
  bool ended_early_ = false;
};

// A change of parameters during a run, by the rules of stages: it takes effect at a cycle
// boundary, `at_cycle` cycles into stage `stage` (0 <= at_cycle < the stage's cycles). At the
// stage's start (at_cycle = 0) the stage's parameters are replaced; otherwise the stage ends
// there and its remaining cycles become a new stage with `params`, named "<name>@<cycle>"
// (<name> without an earlier "@..." suffix, <cycle> = `run_cycle`, the run's cycle count at the
// boundary). Later stages keep their own parameters. Returns the index of the stage that starts
// with `params`. Throws std::invalid_argument when at_cycle is outside the stage.
std::int32_t change_parameters(RunConfig& config, std::int32_t stage, std::int64_t at_cycle, std::int64_t run_cycle,
                               const Parameters& params);

}  // namespace osc::sim
