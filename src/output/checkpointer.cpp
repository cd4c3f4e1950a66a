#include "output/checkpointer.hpp"

namespace osc::output {

void Checkpointer::on_cycle_end(const sim::Engine& e, const sim::Context& ctx) {
  const bool stage_end = ctx.position.stage_cycle == ctx.stage.cycles;
  if (stage_end || (every_ > 0 && ctx.position.cycle % every_ == 0)) write(e, ctx.position);
}

void Checkpointer::write(const sim::Engine& e, const sim::RunPosition& pos) {
  if (pos.cycle == last_cycle_) return;  // already written at this boundary
  if (before_write_) before_write_(pos);
  io::Checkpoint c = io::capture(e, pos, config_toml_);
  for (const auto* o : stateful_) c.observers[o->name()] = o->save_state();
  io::write_checkpoint(path_, c);
  last_cycle_ = pos.cycle;
  ++written_;
}

}  // namespace osc::output
