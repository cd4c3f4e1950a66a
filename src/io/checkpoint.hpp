#pragma once
// Checkpoints: everything needed to continue a run bit for bit, taken at a cycle boundary where
// the engine is synchronized. Binary, versioned, written atomically (tmp + fsync + rename).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/snapshot.hpp"
#include "sim/engine.hpp"
#include "sim/observer.hpp"

namespace osc::io {

struct Checkpoint {
  std::string config_toml;          // the resolved run configuration it belongs to
  sim::RunPosition position;
  double time = 0.0;
  double A = 0.0, f = 0.0, t_ref = 0.0, phase_ref = 0.0;  // the drive
  sim::Counters counters;
  Snapshot state;                   // r, v, w in grain-id order at `time`
  std::vector<double> last_collision;  // TC model clocks (grain-id order)
  std::map<std::string, std::string> observers;  // observer name -> saved state
};

// Capture the engine (must be synchronized) and the run position.
Checkpoint capture(const sim::Engine& engine, const sim::RunPosition& pos, const std::string& config_toml);
// Rebuild the engine exactly as it was when captured.
sim::Engine restore_engine(const Checkpoint& c, const sim::Geometry& geometry, const sim::Materials& materials);
// The same, taking the checkpoint's state instead of copying it (less peak memory).
sim::Engine restore_engine(Checkpoint&& c, const sim::Geometry& geometry, const sim::Materials& materials);

// Format 2: "OSCCKPT2", the fields in the order of Checkpoint, a CRC-32 of everything before it.
void write_checkpoint(const std::string& path, const Checkpoint& c);
// Throws std::runtime_error naming the path if the file is missing, truncated, damaged (its
// checksum does not match), of another format version, or not a checkpoint.
Checkpoint read_checkpoint(const std::string& path);

// Throws std::runtime_error naming the path and what is wrong if `c` is not a state of the run
// `config` at a cycle boundary: stage and cycle within the stages (and consistent), N, the
// drive of its stage, and the grains (sim::state_problems: finite, inside the box, between
// plate and lid, no overlap).
void validate_checkpoint(const Checkpoint& c, const RunConfig& config, const std::string& path);

}  // namespace osc::io
