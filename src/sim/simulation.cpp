#include "sim/simulation.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

#include <fmt/format.h>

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

Context Simulation::context() const {
  const auto n_stages = static_cast<std::int32_t>(config_.stages.size());
  return Context{config_, config_.stages[std::min(pos_.stage, n_stages - 1)], pos_};
}

void Simulation::to_next_stage_if_done() {
  const auto n_stages = static_cast<std::int32_t>(config_.stages.size());
  while (pos_.stage < n_stages && pos_.stage_cycle >= config_.stages[pos_.stage].cycles) {
    ++pos_.stage;
    pos_.stage_cycle = 0;
  }
}

Simulation::Outcome Simulation::run(const std::function<bool()>& stop) {
  const auto n_stages = static_cast<std::int32_t>(config_.stages.size());
  to_next_stage_if_done();
  for (auto* o : observers_) o->on_session_start(engine_, context());
  while (pos_.stage < n_stages) {
    if (!cycle_ && an_observer_ends_run()) {
      ended_early_ = true;
      break;
    }
    if (!cycle_) begin_cycle();
    end_cycle();
    const bool last =
        (pos_.stage_cycle == config_.stages[pos_.stage].cycles && pos_.stage + 1 == n_stages) || an_observer_ends_run();
    if (!last && stop()) {
      to_next_stage_if_done();  // stopped exactly at a stage boundary: the next stage is where it stands
      for (auto* o : observers_) o->on_finish(engine_, context());
      return Outcome::Stopped;
    }
    to_next_stage_if_done();
  }
  for (auto* o : observers_) o->on_finish(engine_, context());
  return Outcome::Finished;
}

bool Simulation::an_observer_ends_run() const {
  if (pos_.stage + 1 != static_cast<std::int32_t>(config_.stages.size())) return false;
  const Context ctx = context();
  return std::any_of(observers_.begin(), observers_.end(), [&](const Observer* o) { return o->ends_run(ctx); });
}

void Simulation::begin_cycle() {
  const Stage& stage = config_.stages[pos_.stage];
  if (pos_.stage_cycle == 0) {
    apply_stage(config_, stage, engine_);
    for (auto* o : observers_) o->on_stage_start(engine_, context());
  }
  // The cycle starts at phase 0 (the drive was rebased there); samples at their phases, in order.
  CycleInProgress c;
  c.t0 = engine_.time();
  c.period = 1.0 / engine_.drive().frequency();
  for (auto* o : observers_) {
    const Trigger tr = o->trigger();
    if (!tr.fires_on(pos_.cycle)) continue;
    for (std::int32_t k = 0; k < tr.count; ++k) c.samples.push_back({Sample{k, tr.phase_of(k)}, o});
  }
  std::stable_sort(c.samples.begin(), c.samples.end(),
                   [](const auto& a, const auto& b) { return a.first.phase < b.first.phase; });
  cycle_ = std::move(c);
}

void Simulation::fire_samples_up_to(double phase) {
  CycleInProgress& c = *cycle_;
  const Context ctx = context();
  for (; c.next < c.samples.size() && c.samples[c.next].first.phase <= phase; ++c.next) {
    const auto& [sample, o] = c.samples[c.next];
    engine_.advance_to(c.t0 + sample.phase * c.period);
    o->on_sample(engine_, ctx, sample);
  }
}

void Simulation::advance_to_phase(double phase) {
  if (!(phase >= 0.0 && phase < 1.0))
    throw std::invalid_argument(fmt::format("phase {} is outside a cycle: allowed [0, 1)", phase));
  to_next_stage_if_done();
  if (finished()) throw std::logic_error("the run has finished: no cycle left to advance in");
  if (!cycle_) begin_cycle();
  if (phase < cycle_->reached)
    throw std::invalid_argument(
        fmt::format("the cycle in progress is already at phase {}: cannot go back to {}", cycle_->reached, phase));
  fire_samples_up_to(phase);
  engine_.advance_to(cycle_->t0 + phase * cycle_->period);
  cycle_->reached = phase;
}

void Simulation::end_cycle() {
  fire_samples_up_to(1.0);
  engine_.advance_to(cycle_->t0 + cycle_->period);
  engine_.rebase_drive(0.0);
  engine_.synchronize();
  cycle_.reset();
  ++pos_.stage_cycle;
  ++pos_.cycle;
  const Context end = context();
  for (auto* o : observers_) o->on_cycle_end(engine_, end);
}

std::int32_t change_parameters(RunConfig& config, std::int32_t stage, std::int64_t at_cycle, std::int64_t run_cycle,
                               const Parameters& params) {
  if (stage < 0 || stage >= static_cast<std::int32_t>(config.stages.size()) || at_cycle < 0 ||
      at_cycle >= config.stages[stage].cycles)
    throw std::invalid_argument("a change of parameters must fall inside a stage: the run has no cycles left");
  Stage& current = config.stages[stage];
  if (at_cycle == 0) {
    current.params = params;
    return stage;
  }
  Stage rest;
  rest.name = current.name.substr(0, current.name.find('@')) + "@" + std::to_string(run_cycle);
  rest.cycles = current.cycles - at_cycle;
  rest.params = params;
  current.cycles = at_cycle;
  config.stages.insert(config.stages.begin() + stage + 1, std::move(rest));
  return stage + 1;
}

}  // namespace osc::sim
