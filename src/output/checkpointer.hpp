#pragma once
// Observer that writes checkpoints: every `every` cycles, at every stage boundary and when the
// run stops. Each checkpoint replaces the previous one atomically.
#include <functional>
#include <string>
#include <vector>

#include "io/checkpoint.hpp"
#include "sim/observer.hpp"

namespace osc::output {

class Checkpointer : public sim::Observer {
 public:
  Checkpointer(std::string path, std::int64_t every, std::string config_toml)
      : path_(std::move(path)), every_(every), config_toml_(std::move(config_toml)) {}

  // Called just before each checkpoint is written (the results file snapshots itself, the
  // status file records the position).
  void before_write(std::function<void(const sim::RunPosition&)> f) { before_write_ = std::move(f); }
  // Observers whose state goes into the checkpoint with the engine.
  void keep_state_of(sim::Observer* o) { stateful_.push_back(o); }
  // The configuration the next checkpoints belong to (it changed during the run).
  void set_config_toml(std::string toml) { config_toml_ = std::move(toml); }

  void on_cycle_end(const sim::Engine& e, const sim::Context& ctx) override;
  void on_finish(const sim::Engine& e, const sim::Context& ctx) override { write(e, ctx.position); }

  void write(const sim::Engine& e, const sim::RunPosition& pos);
  std::int64_t written() const { return written_; }

 private:
  std::string path_;
  std::int64_t every_;
  std::string config_toml_;
  std::vector<sim::Observer*> stateful_;
  std::function<void(const sim::RunPosition&)> before_write_;
  std::int64_t written_ = 0;
  std::int64_t last_cycle_ = -1;
};

}  // namespace osc::output
