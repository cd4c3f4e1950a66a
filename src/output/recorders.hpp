#pragma once
// The observers that fill a run directory. Each reads the engine at its trigger and writes to
// results.h5 (layout in docs/outputs.md), trajectory.gsd or images/.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "analysis/fields.hpp"
#include "analysis/hydro.hpp"
#include "io/gsd.hpp"
#include "io/h5.hpp"
#include "output/results_file.hpp"
#include "analysis/settle.hpp"
#include "output/strobe_measure.hpp"
#include "sim/observer.hpp"

namespace osc::output {

// Per-cycle time series (/timeseries): time, energies at the cycle boundary, collisions in the
// cycle (a grain-grain collision counted once per pair), energy injected and dissipated, the
// cycle average of E_rot / E_trans, and collisions (all, and grain-plate ones) resolved in
// drive phase.
class SeriesRecorder : public sim::Observer {
 public:
  SeriesRecorder(ResultsFile& file, std::int32_t n_phase, bool fresh);
  sim::Trigger trigger() const override { return {1, 0.0, n_phase_}; }
  void on_sample(const sim::Engine& e, const sim::Context&, const sim::Sample& s) override;
  void on_cycle_end(const sim::Engine& e, const sim::Context& ctx) override;
  std::string name() const override { return "series"; }
  std::string save_state() const override;
  void restore_state(std::string_view state) override;

  // Calls f on every series this recorder appends to, in checkpoint order.
  template <class Self, class F>
  static void for_each_series(Self& self, F&& f) {
    for (auto& s : self.series_) f(s);
    f(*self.by_phase_);
    f(*self.plate_by_phase_);
  }

 private:
  ResultsFile& file_;
  std::int32_t n_phase_;
  std::vector<std::string> names_;
  std::vector<io::H5Series> series_;
  std::optional<io::H5Series> by_phase_;
  std::optional<io::H5Series> plate_by_phase_;
  // Within the current cycle: counters at each sample (and at the cycle's end).
  std::vector<double> phase_counts_, plate_counts_;
  double sum_trans_ = 0, sum_rot_ = 0;
  int samples_ = 0;
  sim::Counters at_cycle_start_;
  bool have_start_ = false;
};

// Strobed frames (/strobe): column density, envelope height, the y-averaged profile, the most
// intense Fourier mode of the envelope and the pattern label, at the strobe phase every
// `every` cycles (the paper's f/2 strobing: every 2 cycles at phase 0).
class StrobeRecorder : public sim::Observer {
 public:
  // `settle`: the settle rule (analysis/settle.hpp) watched over the frames of the run's last
  // stage; `settle_stage` is its index when the recorder is made (a resumed run's window is
  // rebuilt from the stored frames of that stage); settle.frames = 0: never ends the run.
  StrobeRecorder(ResultsFile& file, const OutputSpec& out, double Lx, double Ly, bool fresh,
                 const SettleSpec& settle = {}, std::int32_t settle_stage = -1);
  sim::Trigger trigger() const override { return {every_, phase_, 1}; }
  void on_sample(const sim::Engine& e, const sim::Context& ctx, const sim::Sample&) override;
  void on_stage_start(const sim::Engine&, const sim::Context&) override { settle_.reset(); }
  bool ends_run(const sim::Context&) const override { return settle_.settled(); }
  std::string name() const override { return "strobe"; }
  std::string save_state() const override;
  void restore_state(std::string_view state) override;
  // The settle rule holds over the last frames of the settle stage.
  bool settled() const { return settle_.settled(); }

  // Calls f on every series this recorder appends to, in checkpoint order.
  template <class Self, class F>
  static void for_each_series(Self& self, F&& f) {
    for (auto& s : self.scalars_) f(s);
    for (auto& s : self.fields_) f(s);
  }

 private:
  ResultsFile& file_;
  std::int64_t every_;
  double phase_, grid_, dz_;
  std::int32_t nx_ = 0, ny_ = 0;
  StrobeGrids grids_;
  std::vector<std::string> names_;
  std::vector<io::H5Series> scalars_;
  std::vector<io::H5Series> fields_;  // column_density, envelope, profile
  ResponseTracker response_;          // the last two frames, for /strobe/response
  analysis::SettleTracker settle_;    // the last settle.frames frames of the settle stage
  std::int32_t settle_stage_ = -1;
};

// GSD trajectory of strobed particle snapshots (OVITO, python3-gsd).
class TrajectoryWriter : public sim::Observer {
 public:
  TrajectoryWriter(const std::string& path, std::int64_t every, double phase, bool fresh);
  sim::Trigger trigger() const override { return {every_, phase_, 1}; }
  void on_sample(const sim::Engine& e, const sim::Context& ctx, const sim::Sample&) override;
  std::string name() const override { return "gsd"; }
  std::string save_state() const override;
  void restore_state(std::string_view state) override;
  // After restore_state: what was lost when the file held fewer frames than the checkpoint
  // recorded (a truncated trajectory.gsd); empty when nothing was.
  const std::string& lost() const { return lost_; }

 private:
  std::string path_;
  std::string lost_;
  std::int64_t every_;
  double phase_;
  std::optional<io::GsdWriter> gsd_;
};

// Phase-resolved hydrodynamic fields (paper Fig. 5): volume fraction nu(z) and granular
// temperature T_g(z) in slabs above the plate's lowest point, binned in drive phase, averaged
// over every cycle of a stage. Written to /hydro/<stage name>/ at the stage's end and when the
// session ends; the running sums are part of the checkpoint.
class HydroRecorder : public sim::Observer {
 public:
  HydroRecorder(ResultsFile& file, double dz, std::int32_t n_phase);
  // Samples at the centres of the phase bins (never on their edges).
  sim::Trigger trigger() const override { return {1, 0.5 / n_phase_, n_phase_}; }
  void on_sample(const sim::Engine& e, const sim::Context&, const sim::Sample&) override;
  void on_stage_start(const sim::Engine&, const sim::Context&) override;
  void on_cycle_end(const sim::Engine&, const sim::Context& ctx) override;
  void on_finish(const sim::Engine&, const sim::Context& ctx) override { write(ctx); }
  std::string name() const override { return "hydro"; }
  std::string save_state() const override { return profiles_.save(); }
  void restore_state(std::string_view state) override { profiles_.restore(state); }

 private:
  void write(const sim::Context& ctx);
  ResultsFile& file_;
  double dz_;
  std::int32_t n_phase_;
  analysis::HydroProfiles profiles_;
  std::string stage_name_;  // the stage being accumulated
};

}  // namespace osc::output
