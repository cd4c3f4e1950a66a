#pragma once
// The files of a sweep directory (documented in docs/outputs.md, "Sweep directories") and the
// state of one point's run directory.
#include <string>

#include "sweep/sweep_file.hpp"

namespace osc::sweep {

struct SweepDirectory {
  std::string dir;
  std::string sweep_toml() const { return dir + "/sweep.toml"; }    // copy of the sweep file
  std::string points_csv() const { return dir + "/points.csv"; }    // index -> axis values
  std::string summary_csv() const { return dir + "/summary.csv"; }  // one row per point
  std::string summary_h5() const { return dir + "/summary.h5"; }
  std::string log() const { return dir + "/sweep.log"; }            // the progress lines
  std::string slurm() const { return dir + "/sweep.slurm"; }        // `--slurm`: job array
  std::string phase_diagram() const { return dir + "/phase-diagram.png"; }
  std::string wavelength_plot() const { return dir + "/wavelength.png"; }
  std::string points() const { return dir + "/points"; }
  std::string logs() const { return dir + "/logs"; }
  // A point's run directory, and the file that receives its process's stdout and stderr.
  std::string point(const std::string& name) const { return dir + "/points/" + name; }
  std::string point_log(const std::string& name) const { return dir + "/logs/" + name + ".log"; }
  // The lock a point's process holds while it runs (flock; see app/sweep.cpp).
  std::string point_lock(const std::string& name) const { return point(name) + "/sweep.lock"; }
};

// Where a point's run directory stands:
//   Absent   no config.toml: nothing has run (`oscillon run`)
//   Fresh    config.toml but no checkpoint.bin: stopped before its first checkpoint (`run --force`)
//   Running  status.json says running and the process that holds the run directory (the PID in
//            its .lock, see io/dir_lock.hpp) is alive
//   Interrupted  status.json says running or interrupted, but that process is gone (killed:
//            `resume`)
//   Stopped  stopped by a signal with a checkpoint (`resume`)
//   Finished status.json says finished: skipped
//   Failed   status.json says failed (the dynamics could not go on, or the run was refused before
//            its first checkpoint): not retried, a resumed run would fail the same way
enum class PointState { Absent, Fresh, Running, Interrupted, Stopped, Finished, Failed };
// "absent", "fresh", "running", "interrupted", "stopped", "finished", "failed"
const char* to_string(PointState s);
PointState point_state(const std::string& point_dir);

// status.json's wall_s: seconds the run has computed over all its sessions; NaN when unknown.
double point_wall_seconds(const std::string& point_dir);

// status.json's settle field of a finished run with the settle rule on, for the sweep's lines:
// "settled after N cycles", "unsettled at the cap"; "" when there is none.
std::string point_settle(const std::string& point_dir);

// points.csv: "index,point,<axis key>,..." then one row per point with the axis values.
std::string points_csv(const Sweep& sweep);

// Writes `bytes` to `path` unless it already holds exactly them. The temporary file's name is
// unique to the process, so that several processes may do this at once (Slurm array tasks).
void write_if_changed(const std::string& path, const std::string& bytes);

// A CSV field: quoted (RFC 4180) when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& s);

}  // namespace osc::sweep
