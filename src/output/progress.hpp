#pragma once
// Progress of a long run: on a terminal a live line (stage, cycle/total, simulated time,
// collisions/s, ETA) rewritten in place; elsewhere one line every `interval` seconds. The last
// line ends "finished in 41 s" or "stopped after 12 s" (this session's wall-clock time).
#include <chrono>
#include <cstdio>
#include <cstdint>

#include "sim/observer.hpp"

namespace osc::output {

class ProgressReporter : public sim::Observer {
 public:
  ProgressReporter(std::int64_t total_cycles, double interval_seconds, bool quiet, std::FILE* out = stderr);
  void on_session_start(const sim::Engine& e, const sim::Context& ctx) override;
  void on_cycle_end(const sim::Engine& e, const sim::Context& ctx) override;
  void on_finish(const sim::Engine& e, const sim::Context& ctx) override;

 private:
  void print(const sim::Engine& e, const sim::Context& ctx, bool final);
  using Clock = std::chrono::steady_clock;
  std::int64_t total_;
  double interval_;
  bool quiet_, tty_;
  std::FILE* out_;
  Clock::time_point session_start_;      // when this session's reporter was made
  Clock::time_point start_, last_print_;  // start_: the session's first cycle began (rates count from it)
  std::uint64_t start_collisions_ = 0;  // when the session's first cycle began
  std::int64_t start_cycle_ = 0;
};

}  // namespace osc::output
