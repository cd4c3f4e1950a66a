#include "output/progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>

namespace osc::output {

ProgressReporter::ProgressReporter(std::int64_t total_cycles, double interval_seconds, bool quiet,
                                   std::FILE* out)
    : total_(total_cycles), interval_(interval_seconds), quiet_(quiet),
      tty_(isatty(fileno(out)) != 0), out_(out), session_start_(Clock::now()), start_(session_start_),
      last_print_(start_) {}

void ProgressReporter::on_session_start(const sim::Engine& e, const sim::Context& ctx) {
  start_cycle_ = ctx.position.cycle;  // rates count from here: not the checkpoint's loading
  start_collisions_ = e.counters().collisions();
  start_ = last_print_ = Clock::now();
}

void ProgressReporter::on_cycle_end(const sim::Engine& e, const sim::Context& ctx) {
  if (quiet_) return;
  const auto now = Clock::now();
  if (std::chrono::duration<double>(now - last_print_).count() >= (tty_ ? 0.25 : interval_)) {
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
  const std::int64_t done = ctx.position.cycle;
  const double cycles = static_cast<double>(done - start_cycle_);
  const double collisions = static_cast<double>(e.counters().collisions() - start_collisions_);
  const double cycle_rate = wall > 0 ? cycles / wall : 0.0;
  const double eta = cycle_rate > 0 ? static_cast<double>(total_ - done) / cycle_rate : 0.0;
  const auto stage = std::min<std::int64_t>(ctx.position.stage + 1,
                                            static_cast<std::int64_t>(ctx.config.stages.size()));
  // The last field: the time still to go while running; at the end, how the session ended.
  const double session = std::chrono::duration<double>(Clock::now() - session_start_).count();
  const std::string last = !final              ? (cycle_rate > 0 ? fmt::format("ETA {:.0f} s", eta) : std::string("ETA -"))
                           : done >= total_    ? fmt::format("finished in {:.0f} s", session)
                                               : fmt::format("stopped after {:.0f} s", session);
  const std::string line = fmt::format("stage {} '{}' | cycle {}/{} | t = {:.1f} | {:.3g} collisions/s | {}", stage,
                                       ctx.stage.name, done, total_, e.time(), wall > 0 ? collisions / wall : 0.0, last);
  if (tty_) fmt::print(out_, "\r\033[K{}", line);
  else fmt::print(out_, "{}\n", line);
  std::fflush(out_);
}

}  // namespace osc::output
