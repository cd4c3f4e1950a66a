#pragma once
// The files of a run directory (documented in docs/outputs.md).
#include <string>

namespace osc::output {

struct RunDirectory {
  std::string dir;
  std::string config_toml() const { return dir + "/config.toml"; }   // resolved configuration
  std::string config_json() const { return dir + "/config.json"; }
  std::string metadata() const { return dir + "/metadata.json"; }    // version, commit, seed
  std::string log() const { return dir + "/log.txt"; }
  std::string status() const { return dir + "/status.json"; }        // running/stopped/finished
  std::string results() const { return dir + "/results.h5"; }        // time series, strobed fields
  std::string trajectory() const { return dir + "/trajectory.gsd"; } // strobed particle snapshots
  std::string checkpoint() const { return dir + "/checkpoint.bin"; }
  std::string images() const { return dir + "/images"; }
};

}  // namespace osc::output
