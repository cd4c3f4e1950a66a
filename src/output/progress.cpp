#include "output/progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

namespace osc::output {

ProgressReporter::ProgressReporter(std::int64_t total_cycles, double interval_seconds, bool quiet,
                                   std::FILE* out)
    : total_(total_cycles), interval_(interval_seconds), quiet_(quiet),
      tty_(isatty(fileno(out)) != 0), out_(out), start_(Clock::now()), last_print_(start_) {}

void ProgressReporter::on_cycle_end(const sim::Engine& e, const sim::Context& ctx) {
  if (quiet_) return;
  if (start_cycle_ < 0) {  // first cycle of this session: rates count from here
    start_cycle_ = ctx.position.cycle - 1;
    start_collisions_ = 0;
  }
  const auto now = Clock::now();
  const double since = std::chrono::duration<double>(now - last_print_).count();
  if (since >= (tty_ ? 0.25 : interval_)) {
    print(e, ctx, false);
    last_print_ = now;
  }
}

void ProgressReporter::on_finish(const sim::Engine& e, const sim::Context& ctx) {
  if (quiet_) return;
  print(e, ctx, true);
  if (tty_) std::fputc('\n', out_);
  std::fflush(out_);
}

void ProgressReporter::print(const sim::Engine& e, const sim::Context& ctx, bool final) {
  const double wall = std::chrono::duration<double>(Clock::now() - start_).count();
  if (start_collisions_ == 0 && !final) start_collisions_ = 1;  // marks "started"
  const auto done = ctx.position.cycle;
  const double cycles_here = static_cast<double>(done - std::max<std::int64_t>(start_cycle_, 0));
  const double rate_cycles = wall > 0 ? cycles_here / wall : 0.0;
  const double eta = rate_cycles > 0 ? static_cast<double>(total_ - done) / rate_cycles : 0.0;
  const double coll_rate = wall > 0 ? static_cast<double>(e.counters().collisions()) / wall : 0.0;
  const std::string line = fmt::format(
      "stage {} '{}' | cycle {}/{} | t = {:.1f} | {:.3g} collisions/s | {:.1f} cycles/s | ETA {:.0f} s",
      std::min<std::int64_t>(ctx.position.stage + 1, static_cast<std::int64_t>(ctx.config.stages.size())),
      ctx.stage.name, done, total_, e.time(), coll_rate, rate_cycles,
      final ? 0.0 : eta);
  if (tty_) fmt::print(out_, "\r\033[K{}", line);
  else fmt::print(out_, "{}\n", line);
  std::fflush(out_);
}

}  // namespace osc::output
