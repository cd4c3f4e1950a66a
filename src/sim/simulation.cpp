#include "sim/simulation.hpp"

#include <algorithm>
#include <utility>

#include "sim/setup.hpp"

namespace osc::sim {

Simulation::Simulation(const RunConfig& config, Engine& engine, RunPosition position)
    : config_(config), engine_(engine), pos_(position) {}

std::int64_t Simulation::total_cycles() const {
  std::int64_t n = 0;
  for (const auto& s : config_.stages) n += s.cycles;
  return n;
}

void Simulation::apply_stage(const RunConfig& config, const Stage& stage, Engine& engine) {
  engine.set_materials(materials_of(stage.params));
  const auto [A, f] =
      amplitude_frequency(stage.params.drive, layer_depth(config.system), config.system.gravity);
  engine.set_drive(A, f);  // synchronizes
}

Simulation::Outcome Simulation::run(const std::function<bool()>& stop) {
  const auto n_stages = static_cast<std::int32_t>(config_.stages.size());
  for (; pos_.stage < n_stages; ++pos_.stage, pos_.stage_cycle = 0) {
    const Stage& stage = config_.stages[pos_.stage];
    const Context start{config_, stage, pos_};
    if (pos_.stage_cycle == 0) {
      apply_stage(config_, stage, engine_);
      for (auto* o : observers_) o->on_stage_start(engine_, start);
    }
    while (pos_.stage_cycle < stage.cycles) {
      run_cycle(Context{config_, stage, pos_});
      ++pos_.stage_cycle;
      ++pos_.cycle;
      const Context end{config_, stage, pos_};
      for (auto* o : observers_) o->on_cycle_end(engine_, end);
      const bool last = pos_.stage_cycle == stage.cycles && pos_.stage + 1 == n_stages;
      if (!last && stop()) {
        if (pos_.stage_cycle == stage.cycles) {  // stopped exactly at a stage boundary
          ++pos_.stage;
          pos_.stage_cycle = 0;
        }
        for (auto* o : observers_) o->on_finish(engine_, Context{config_, config_.stages[std::min(pos_.stage, n_stages - 1)], pos_});
        return Outcome::Stopped;
      }
    }
  }
  const Context done{config_, config_.stages.back(), pos_};
  for (auto* o : observers_) o->on_finish(engine_, done);
  return Outcome::Finished;
}

void Simulation::run_cycle(const Context& ctx) {
  // The cycle starts at phase 0 (the drive was rebased there); samples at their phases, in order.
  const double t0 = engine_.time();
  const double period = 1.0 / engine_.drive().frequency();
  std::vector<std::pair<Sample, Observer*>> samples;
  for (auto* o : observers_) {
    const Trigger tr = o->trigger();
    if (!tr.fires_on(ctx.position.cycle)) continue;
    for (std::int32_t k = 0; k < tr.count; ++k) samples.push_back({Sample{k, tr.phase_of(k)}, o});
  }
  std::stable_sort(samples.begin(), samples.end(),
                   [](const auto& a, const auto& b) { return a.first.phase < b.first.phase; });
  for (const auto& [sample, o] : samples) {
    engine_.advance_to(t0 + sample.phase * period);
    o->on_sample(engine_, ctx, sample);
  }
  engine_.advance_to(t0 + period);
  engine_.rebase_drive(0.0);
  engine_.synchronize();
}

}  // namespace osc::sim
