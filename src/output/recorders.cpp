#include "output/recorders.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <type_traits>
#include <filesystem>
#include <limits>

#include "analysis/fields.hpp"
#include "analysis/fourier.hpp"
#include "analysis/kinetic.hpp"
#include "analysis/pattern.hpp"
#include "output/strobe_measure.hpp"

namespace osc::output {

namespace {
// Observer state in checkpoints: a list of row counts.
std::string save_counts(const std::vector<std::uint64_t>& n) {
  return std::string(reinterpret_cast<const char*>(n.data()), n.size() * sizeof(std::uint64_t));
}
std::vector<std::uint64_t> load_counts(std::string_view s) {
  std::vector<std::uint64_t> n(s.size() / sizeof(std::uint64_t));
  std::memcpy(n.data(), s.data(), n.size() * sizeof(std::uint64_t));
  return n;
}
// The row count of every series, in order, and back: results.h5 is truncated on resume to the
// rows that existed when the checkpoint was taken. A series without a saved count is left alone.
std::string save_rows(const std::vector<const io::H5Series*>& series) {
  std::vector<std::uint64_t> n;
  for (const auto* s : series) n.push_back(s->size());
  return save_counts(n);
}
void truncate_rows(const std::vector<io::H5Series*>& series, std::string_view state) {
  const auto n = load_counts(state);
  for (std::size_t k = 0; k < series.size() && k < n.size(); ++k)
    if (series[k]->size() > n[k]) series[k]->truncate(n[k]);
}
template <class Self>
auto all_series(Self& self) {
  using Ptr = std::conditional_t<std::is_const_v<Self>, const io::H5Series*, io::H5Series*>;
  std::vector<Ptr> out;
  Self::for_each_series(self, [&](auto& s) { out.push_back(&s); });
  return out;
}
io::H5Series open_series(io::H5File& f, const std::string& name, const std::vector<hsize_t>& shape,
                         const std::string& unit, bool fresh) {
  return fresh ? io::H5Series::create(f, name, shape, unit) : io::H5Series::open(f, name);
}
}  // namespace

// --- SeriesRecorder ---------------------------------------------------------------------------

SeriesRecorder::SeriesRecorder(ResultsFile& file, std::int32_t n_phase, bool fresh)
    : file_(file), n_phase_(n_phase) {
  const std::pair<const char*, const char*> columns[] = {
      {"time", "sqrt(sigma/g)"},       {"cycle", "1"},
      {"stage", "1"},                  {"E_trans", "m g sigma"},
      {"E_rot", "m g sigma"},          {"E_pot", "m g sigma"},
      {"pair_collisions", "1"},        {"plate_collisions", "1"},
      {"wall_collisions", "1"},        {"collisions_per_grain", "1"},
      {"injected", "m g sigma"},       {"dissipated", "m g sigma"},
      {"rot_trans_ratio", "1"},        {"amplitude", "sigma"},
      {"frequency", "sqrt(g/sigma)"},
  };
  for (const auto& [n, unit] : columns) {
    names_.push_back(n);
    series_.push_back(open_series(file_.h5(), std::string("timeseries/") + n, {}, unit, fresh));
  }
  by_phase_ = open_series(file_.h5(), "timeseries/collisions_by_phase",
                          {static_cast<hsize_t>(n_phase_)}, "1", fresh);
  // Added after the first runs: a run resumed from an older results.h5 creates it and pads the
  // cycles already run with NaN rows, so that row k is cycle k + 1 as in every other series.
  const char* plate_name = "timeseries/plate_collisions_by_phase";
  const bool plate_new = fresh || !file_.h5().exists(plate_name);
  plate_by_phase_ = open_series(file_.h5(), plate_name, {static_cast<hsize_t>(n_phase_)}, "1", plate_new);
  if (plate_new && !fresh) {
    const std::vector<double> nan_row(n_phase_, std::numeric_limits<double>::quiet_NaN());
    while (plate_by_phase_->size() < by_phase_->size()) plate_by_phase_->append(nan_row);
  }
  if (fresh) {
    file_.h5().set_attr("timeseries", "description",
                        "one row per drive cycle, written at the cycle's end (phase 0). "
                        "pair_collisions counts each grain-grain collision once; "
                        "collisions_per_grain = (2 pair + plate + wall) / N, the collisions "
                        "a grain takes part in per cycle; rot_trans_ratio = <E_rot>/<E_trans> "
                        "over field_phases samples of the cycle; collisions_by_phase[k] counts "
                        "all collisions with drive phase in [k, k+1)/field_phases of a cycle, "
                        "plate_collisions_by_phase[k] the grain-plate collisions among them.");
  }
  phase_counts_.assign(n_phase_ + 1, 0.0);
  plate_counts_.assign(n_phase_ + 1, 0.0);
}

void SeriesRecorder::on_sample(const sim::Engine& e, const sim::Context&, const sim::Sample& s) {
  if (s.index == 0) {
    at_cycle_start_ = e.counters();
    have_start_ = true;
    sum_trans_ = sum_rot_ = 0;
    samples_ = 0;
  }
  phase_counts_[s.index] = static_cast<double>(e.counters().collisions());
  plate_counts_[s.index] = static_cast<double>(e.counters().plate);
  const auto k = analysis::kinetic_energies(e.snapshot());
  sum_trans_ += k.translational;
  sum_rot_ += k.rotational;
  ++samples_;
}

void SeriesRecorder::on_cycle_end(const sim::Engine& e, const sim::Context& ctx) {
  if (!have_start_) return;
  const sim::Counters& c = e.counters();
  const sim::Counters& c0 = at_cycle_start_;
  const auto E = e.energies();
  const double n = e.size();
  const double pair = static_cast<double>(c.pair - c0.pair);
  const double plate = static_cast<double>(c.plate - c0.plate);
  const double wall = static_cast<double>((c.sidewall + c.lid) - (c0.sidewall + c0.lid));
  const double row[] = {e.time(), static_cast<double>(ctx.position.cycle),
                        static_cast<double>(ctx.position.stage), E.translational, E.rotational,
                        E.potential, pair, plate, wall, (2 * pair + plate + wall) / n,
                        c.injected - c0.injected, c.dissipated - c0.dissipated,
                        sum_trans_ > 0 ? sum_rot_ / sum_trans_ : 0.0, e.drive().amplitude(),
                        e.drive().frequency()};
  for (std::size_t k = 0; k < series_.size(); ++k) series_[k].append(&row[k]);
  phase_counts_[n_phase_] = static_cast<double>(c.collisions());
  std::vector<double> bins(n_phase_);
  for (int k = 0; k < n_phase_; ++k) bins[k] = phase_counts_[k + 1] - phase_counts_[k];
  by_phase_->append(bins);
  plate_counts_[n_phase_] = static_cast<double>(c.plate);
  for (int k = 0; k < n_phase_; ++k) bins[k] = plate_counts_[k + 1] - plate_counts_[k];
  plate_by_phase_->append(bins);
  have_start_ = false;
}

std::string SeriesRecorder::save_state() const { return save_rows(all_series(*this)); }

void SeriesRecorder::restore_state(std::string_view state) { truncate_rows(all_series(*this), state); }

// --- StrobeRecorder ---------------------------------------------------------------------------

StrobeRecorder::StrobeRecorder(ResultsFile& file, const OutputSpec& out, double Lx, double Ly, bool fresh,
                               const SettleSpec& settle, std::int32_t settle_stage)
    : file_(file), every_(out.strobe_every), phase_(out.strobe_phase), grid_(out.grid),
      dz_(out.envelope_dz), settle_(settle), settle_stage_(settle_stage) {
  grids_ = strobe_grids(out, Lx, Ly);
  const auto& cd = grids_.column;
  const auto& env = grids_.envelope;
  nx_ = cd.nx;
  ny_ = cd.ny;
  const std::pair<const char*, const char*> columns[] = {
      {"time", "sqrt(sigma/g)"}, {"cycle", "1"}, {"stage", "1"},
      {"amplitude", "sigma"}, {"wavelength", "sigma"}, {"kx", "1/sigma"}, {"ky", "1/sigma"},
      {"pattern", "1"}, {"psi2", "1"}, {"psi4", "1"}, {"psi6", "1"},
      {"pattern_wavelength", "sigma"}, {"contrast", "1"}, {"plate_z", "sigma"}, {"phase", "rad"},
  };
  for (const auto& [n, unit] : columns) {
    names_.push_back(n);
    scalars_.push_back(open_series(file_.h5(), std::string("strobe/") + n, {}, unit, fresh));
  }
  for (const auto& [n, unit] : kPatternEvidence) {
    names_.push_back(n);
    scalars_.push_back(open_series(file_.h5(), std::string("strobe/") + n, {}, unit, fresh));
  }
  auto dims = [](int ny, int nx) { return std::vector<hsize_t>{static_cast<hsize_t>(ny), static_cast<hsize_t>(nx)}; };
  fields_.push_back(open_series(file_.h5(), "strobe/column_density", dims(ny_, nx_), "grains per cell", fresh));
  fields_.push_back(open_series(file_.h5(), "strobe/envelope", dims(env.ny, env.nx), "sigma", fresh));
  fields_.push_back(open_series(file_.h5(), "strobe/profile", {static_cast<hsize_t>(nx_)}, "grains per cell", fresh));
  if (fresh) {
    auto& h = file_.h5();
    h.set_attr("strobe", "description",
               "strobed frames at phase strobe_phase every strobe_every cycles. column_density: "
               "grains per grid cell (row = y); envelope: height above the plate where the "
               "coarse-grained volume fraction drops to 0.2 (paper Sec. IV A); profile: column "
               "density averaged over y; amplitude/wavelength/kx/ky: the most intense Fourier "
               "mode of the envelope (paper Fig. 1); pattern: 0 flat, 1 stripes, 2 squares, "
               "3 hexagons, 4 disordered, 5 cellular, from the column density (src/analysis/pattern.hpp; "
               "confidence, snr, coherence, psi4_local, psi6_local, cell_fraction: its evidence); "
               "response: 2 f/2, 4 f/4, 0 undetermined, from corr2 (correlation with the frame 2 cycles "
               "before; corr1: 1 cycle before)");
    h.set_attr("strobe", "grid", grid_);
    h.set_attr("strobe", "envelope_dx", env.dx);
    h.set_attr("strobe", "envelope_dy", env.dy);
    h.set_attr("strobe", "envelope_dz", dz_);
  }
}

void StrobeRecorder::on_sample(const sim::Engine& e, const sim::Context& ctx, const sim::Sample&) {
  const Snapshot s = e.snapshot();
  grids_.walls = {e.geometry().walls_x, e.geometry().walls_y};
  const StrobeMeasures m = measure_strobe(s, grids_);  // shared with `oscillon analyze`
  const auto& [cd, profile, env, mode, pat] = m;
  const FrameResponse resp = response_.add(ctx.position.cycle, cd.data, pat.type == analysis::PatternType::Flat);
  std::vector<double> row = {s.time, static_cast<double>(ctx.position.cycle),
                             static_cast<double>(ctx.position.stage), mode.amplitude, mode.wavelength,
                             mode.kx, mode.ky, static_cast<double>(static_cast<int>(pat.type)),
                             pat.psi2, pat.psi4, pat.psi6, pat.wavelength, pat.contrast, s.plate_z, s.phase};
  for (double v : pattern_evidence(pat, resp)) row.push_back(v);
  for (std::size_t k = 0; k < scalars_.size(); ++k) scalars_[k].append(&row[k]);
  fields_[0].append(cd.data);
  fields_[1].append(env.data);
  fields_[2].append(profile.data);
  // The rule watches the run's last stage (the current configuration's: a mid-run change that
  // splits it, sim/simulation.hpp, starts the count afresh in its new last part).
  if (ctx.position.stage + 1 == static_cast<std::int32_t>(ctx.config.stages.size()))
    settle_.add({pat.type, pat.wavelength, ctx.position.cycle, pat.snr});
}

std::string StrobeRecorder::save_state() const { return save_rows(all_series(*this)); }

void StrobeRecorder::restore_state(std::string_view state) {
  truncate_rows(all_series(*this), state);
  // The response of the next frames needs the last two stored ones (bit-exact resume).
  response_ = {};
  const io::H5Series& cycle = scalars_.at(1);
  const io::H5Series& cd = fields_.at(0);
  const hsize_t n = std::min(cycle.size(), cd.size());
  for (hsize_t i = n > 2 ? n - 2 : 0; i < n; ++i)
    response_.add(static_cast<std::int64_t>(cycle.read_row(i).at(0)), cd.read_row(i), false);
  // The settle rule's window: the last stored frames of the settle stage, oldest first.
  settle_.reset();
  const auto window = static_cast<hsize_t>(analysis::window_length(settle_.rule()));
  const auto column = [&](const char* name) -> const io::H5Series& {
    return scalars_.at(static_cast<std::size_t>(std::find(names_.begin(), names_.end(), name) - names_.begin()));
  };
  const io::H5Series &stage = column("stage"), &pattern = column("pattern"), &wavelength = column("pattern_wavelength"),
                     &snr = column("snr");
  hsize_t first = stage.size();
  while (first > 0 && stage.size() - first < window &&
         static_cast<std::int32_t>(stage.read_row(first - 1).at(0)) == settle_stage_)
    --first;
  for (hsize_t i = first; i < stage.size(); ++i)
    settle_.add({static_cast<analysis::PatternType>(static_cast<int>(pattern.read_row(i).at(0))),
                 wavelength.read_row(i).at(0), static_cast<std::int64_t>(cycle.read_row(i).at(0)),
                 snr.read_row(i).at(0)});
}

// --- TrajectoryWriter -------------------------------------------------------------------------

TrajectoryWriter::TrajectoryWriter(const std::string& path, std::int64_t every, double phase, bool fresh)
    : path_(path), every_(every), phase_(phase) {
  if (every_ <= 0) return;
  if (fresh || !std::filesystem::exists(path)) gsd_.emplace(io::GsdWriter::create(path));
  else gsd_.emplace(io::GsdWriter::open_append(path));
}

void TrajectoryWriter::on_sample(const sim::Engine& e, const sim::Context& ctx, const sim::Sample&) {
  Snapshot s = e.snapshot();
  s.cycle = ctx.position.cycle;
  gsd_->write_frame(s, static_cast<std::uint64_t>(ctx.position.cycle));
}

std::string TrajectoryWriter::save_state() const {
  return save_counts({gsd_ ? gsd_->frames() : 0});
}

void TrajectoryWriter::restore_state(std::string_view state) {
  const auto n = load_counts(state);
  if (gsd_ && !n.empty() && gsd_->frames() < n[0])
    lost_ = fmt::format("{} holds {} frames, the checkpoint recorded {}: frames {} to {} are lost (the file was "
                        "truncated); the run continues, appending after frame {}",
                        path_, gsd_->frames(), n[0], gsd_->frames(), n[0] - 1, gsd_->frames() - 1);
  if (gsd_ && !n.empty() && gsd_->frames() > n[0]) {
    gsd_.reset();
    gsd_.emplace(io::GsdWriter::open_append(path_, n[0]));
  }
}

// --- HydroRecorder ----------------------------------------------------------------------------

HydroRecorder::HydroRecorder(ResultsFile& file, double dz, std::int32_t n_phase)
    : file_(file), dz_(dz), n_phase_(n_phase), profiles_(dz, n_phase) {}

void HydroRecorder::on_stage_start(const sim::Engine&, const sim::Context& ctx) {
  profiles_ = analysis::HydroProfiles(dz_, n_phase_);
  stage_name_ = ctx.stage.name;
}

void HydroRecorder::on_sample(const sim::Engine& e, const sim::Context& ctx, const sim::Sample&) {
  stage_name_ = ctx.stage.name;
  profiles_.add(e.snapshot());
}

void HydroRecorder::on_cycle_end(const sim::Engine&, const sim::Context& ctx) {
  if (ctx.position.stage_cycle == ctx.stage.cycles) write(ctx);
}

void HydroRecorder::write(const sim::Context& ctx) {
  if (profiles_.n_z() == 0) return;
  auto& h = file_.h5();
  (void)ctx;
  std::string name = stage_name_;
  std::replace(name.begin(), name.end(), '/', '_');  // one group per stage, never nested
  const std::string g = "hydro/" + name;
  const auto np = static_cast<hsize_t>(profiles_.n_phase()), nz = static_cast<hsize_t>(profiles_.n_z());
  std::vector<double> nu, T;
  for (const auto& row : profiles_.nu()) nu.insert(nu.end(), row.begin(), row.end());
  for (const auto& row : profiles_.T()) T.insert(T.end(), row.begin(), row.end());
  std::vector<double> ft(np), z(nz);
  for (hsize_t p = 0; p < np; ++p) ft[p] = profiles_.ft_centre(static_cast<int>(p));
  for (hsize_t k = 0; k < nz; ++k) z[k] = profiles_.z_centre(static_cast<int>(k));
  h.write_dataset(g + "/nu", nu, {np, nz}, "1");
  h.write_dataset(g + "/T", T, {np, nz}, "g sigma");
  h.write_dataset(g + "/ft", ft, {np}, "1");
  h.write_dataset(g + "/z", z, {nz}, "sigma");
  h.set_attr(g, "description",
             "volume fraction nu[ft][z] and granular temperature T[ft][z] = <|v-u|^2>/3, z "
             "above the plate's lowest point, ft = 0 at the plate's lowest point (paper Fig. 5)");
  h.set_attr(g, "samples", static_cast<std::int64_t>(profiles_.snapshots().empty() ? 0 : profiles_.snapshots()[0]));
}

}  // namespace osc::output
