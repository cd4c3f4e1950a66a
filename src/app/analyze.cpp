// oscillon analyze DIR: every strobed measurement again, from the saved particle frames of
// trajectory.gsd, with the same functions as the live observers (output/strobe_measure.hpp);
// a per-stage table (Fig. 1's amplitude rule, wavelength, pattern labels, E_rot/E_trans, the
// impact phase of Fig. 5); and a comparison with what the run recorded in results.h5.
// Output format: docs/outputs.md, "analysis.h5 and analysis.csv".
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <tuple>

#include "analysis/fourier.hpp"
#include "analysis/hydro.hpp"
#include "analysis/kinetic.hpp"
#include "analysis/pattern.hpp"
#include "app/commands.hpp"
#include "io/atomic_file.hpp"
#include "io/gsd_reader.hpp"
#include "io/h5.hpp"
#include "io/run_file.hpp"
#include "output/contact_sheet.hpp"
#include "output/run_directory.hpp"
#include "output/strobe_measure.hpp"
#include "sim/setup.hpp"

namespace osc::app {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kPatternKinds = analysis::kPatternTypes;
constexpr std::size_t kFig1Frames = 10;
constexpr std::size_t kSheetPanels = 36;  // frames on images/contact_sheet.png  // Fig. 1: amplitude averaged over ten strobed frames

// The scalar columns of frames/ in analysis.h5, in order (units as in docs/outputs.md).
const std::pair<const char*, const char*> kFrameColumns[] = {
    {"time", "sqrt(sigma/g)"}, {"cycle", "1"}, {"stage", "1"}, {"gsd_frame", "1"},
    {"amplitude", "sigma"}, {"wavelength", "sigma"}, {"kx", "1/sigma"}, {"ky", "1/sigma"},
    {"pattern", "1"}, {"psi2", "1"}, {"psi4", "1"}, {"psi6", "1"},
    {"pattern_wavelength", "sigma"}, {"contrast", "1"}, {"plate_z", "sigma"}, {"phase", "rad"},
    {"E_trans", "m g sigma"}, {"E_rot", "m g sigma"}, {"ratio", "1"},
};
// The columns shared with results.h5 /strobe (compared when results.h5 is there).
const char* const kStrobeCompared[] = {"time", "amplitude", "wavelength", "kx", "ky",
                                       "psi2", "psi4", "psi6", "pattern_wavelength", "contrast",
                                       "plate_z", "phase"};

struct FrameResult {
  std::int64_t cycle = 0;
  int stage = 0;
  double amplitude = 0, wavelength = 0;
  int pattern = 0;
  std::string label, response;  // the pattern label and the response of the frame
  double confidence = 0;
  analysis::KineticEnergies energies;
};

struct StageRow {
  int index = 0;
  std::string name;
  std::int64_t first_cycle = 0, cycles = 0;
  double Gamma = 0, A = 0, f = 0;
  std::size_t frames = 0, fig1_frames = 0;
  double amp_mean = kNaN, amp_std = kNaN, wl_mean = kNaN, wl_std = kNaN;
  std::array<int, kPatternKinds> patterns{};
  double rot_trans = kNaN;
  double impact_ft = kNaN;
  double collisions_per_grain = kNaN;
};

// Largest differences between the recomputed frames and results.h5 /strobe.
struct Comparison {
  std::size_t frames = 0;  // frames with a strobe row at the same cycle
  std::map<std::string, double> max_abs;  // per scalar column and field
  std::size_t pattern_mismatch = 0;
  std::size_t cd_cells = 0, cd_cells_differ = 0;
  double cd_moved = 0;  // grains that changed cell: sum |diff| / 2
  std::size_t energy_frames = 0;
  double energy_rel = 0;  // max relative difference of E_trans, E_rot vs /timeseries
  void note(const std::string& name, double d) {
    auto& m = max_abs[name];
    if (!(d <= m)) m = d;  // NaN-safe: a NaN difference is kept
  }
};

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string num(double v, int prec = 6) {
  if (std::isnan(v)) return "nan";
  return fmt::format("{:.{}g}", v, prec);
}

// results.h5 read-only, or its checkpoint copy when the run holds it open (HDF5 1.10 locks).
std::optional<io::H5File> open_results(const output::RunDirectory& d, std::string* used) {
  for (const std::string& p : {d.results(), d.results() + ".ckpt"}) {
    if (!fs::exists(p)) continue;
    try {
      auto f = io::H5File::open_read(p);
      *used = p;
      return f;
    } catch (const std::exception& e) {
      fmt::print(stderr, "oscillon analyze: warning: cannot read {}: {}\n", p, e.what());
    }
  }
  return std::nullopt;
}

}  // namespace

int analyze_command(const AnalyzeOptions& o) {
  const output::RunDirectory d{o.dir};
  auto refuse = [](const std::string& msg) {
    fmt::print(stderr, "oscillon analyze: error: {}\n", msg);
    return kExitBadInput;
  };
  if (!fs::is_directory(o.dir)) return refuse(o.dir + " is not a directory");
  if (!fs::exists(d.config_toml()))
    return refuse(o.dir + " is not a run directory (no config.toml)");
  if (o.every < 1) return refuse("--every must be >= 1");
  const RunConfig cfg = io::parse_run_file(io::read_file(d.config_toml()), {}, d.config_toml());
  if (cfg.output.gsd_every <= 0)
    return refuse(o.dir + " has no trajectory: the run was made with output.gsd_every = 0");
  if (!fs::exists(d.trajectory()))
    return refuse(o.dir + " has no trajectory.gsd (output.gsd_every = " +
                  std::to_string(cfg.output.gsd_every) + "; has the run started?)");

  io::GsdReader gsd(d.trajectory());
  gsd.set_exact_box(cfg.system.Lx, cfg.system.Ly);
  if (gsd.frames() == 0) return refuse(d.trajectory() + " holds no frames yet");

  // Stages: first cycle, drive.
  const double H = sim::layer_depth(cfg.system);
  std::vector<StageRow> stages;
  std::int64_t total = 0;
  for (std::size_t k = 0; k < cfg.stages.size(); ++k) {
    StageRow r;
    r.index = static_cast<int>(k);
    r.name = cfg.stages[k].name;
    r.first_cycle = total;
    r.cycles = cfg.stages[k].cycles;
    std::tie(r.A, r.f) = sim::amplitude_frequency(cfg.stages[k].params.drive, H, cfg.system.gravity);
    r.Gamma = r.A * std::pow(2 * M_PI * r.f, 2) / cfg.system.gravity;
    total += r.cycles;
    stages.push_back(r);
  }
  auto stage_of = [&](std::int64_t cycle) {
    for (const auto& s : stages)
      if (cycle < s.first_cycle + s.cycles) return s.index;
    return stages.back().index;
  };

  const output::StrobeGrids grids = output::strobe_grids(cfg.output, cfg.system.Lx, cfg.system.Ly,
                                                                {cfg.system.walls_x, cfg.system.walls_y});

  // results.h5: the strobe rows by cycle, the time series.
  std::string results_path;
  std::optional<io::H5File> results = open_results(d, &results_path);
  std::map<std::int64_t, hsize_t> strobe_row;
  std::map<std::string, std::vector<double>> strobe_cols;
  std::optional<io::H5Series> strobe_cd, strobe_env, strobe_profile;
  std::map<std::int64_t, hsize_t> series_row;
  std::vector<double> ts_cycle, ts_stage, ts_Etrans, ts_Erot, ts_cpg, ts_plate_by_phase;
  std::vector<hsize_t> plate_shape;
  if (results) {
    try {
      if (results->exists("strobe/cycle")) {
        const auto c = results->read_double("strobe/cycle");
        for (hsize_t i = 0; i < c.size(); ++i) strobe_row.emplace(static_cast<std::int64_t>(c[i]), i);
        for (const char* n : kStrobeCompared) strobe_cols[n] = results->read_double(std::string("strobe/") + n);
        strobe_cols["pattern"] = results->read_double("strobe/pattern");
        strobe_cd = io::H5Series::open(*results, "strobe/column_density");
        strobe_env = io::H5Series::open(*results, "strobe/envelope");
        strobe_profile = io::H5Series::open(*results, "strobe/profile");
        if (strobe_cd->row_size() != grids.column.size() || strobe_env->row_size() != grids.envelope.size() ||
            strobe_profile->row_size() != static_cast<std::size_t>(grids.column.nx)) {
          fmt::print(stderr, "oscillon analyze: warning: {}: /strobe fields are on other grids than "
                             "config.toml gives; no comparison\n", results_path);
          strobe_row.clear();
        }
      }
      if (results->exists("timeseries/cycle")) {
        ts_cycle = results->read_double("timeseries/cycle");
        ts_stage = results->read_double("timeseries/stage");
        ts_Etrans = results->read_double("timeseries/E_trans");
        ts_Erot = results->read_double("timeseries/E_rot");
        ts_cpg = results->read_double("timeseries/collisions_per_grain");
        for (hsize_t i = 0; i < ts_cycle.size(); ++i) series_row.emplace(static_cast<std::int64_t>(ts_cycle[i]), i);
        if (results->exists("timeseries/plate_collisions_by_phase"))
          ts_plate_by_phase = results->read_double("timeseries/plate_collisions_by_phase", &plate_shape);
      }
    } catch (const std::exception& e) {
      fmt::print(stderr, "oscillon analyze: warning: {}: {}; no comparison\n", results_path, e.what());
      strobe_row.clear();
      series_row.clear();
      ts_cycle.clear();
      ts_plate_by_phase.clear();
    }
  }

  // analysis.h5, written to a temporary name and renamed when complete.
  const std::string h5_path = o.dir + "/analysis.h5", h5_tmp = h5_path + ".tmp";
  std::vector<FrameResult> frames;
  std::vector<output::SheetPanel> panels;  // the contact sheet
  Comparison cmp;
  struct RemoveOnError {  // no half-written analysis.h5.tmp left behind
    std::string path;
    bool done = false;
    ~RemoveOnError() { if (!done) { std::error_code ec; fs::remove(path, ec); } }
  } tmp_guard{h5_tmp};
  {
    io::H5File out = io::H5File::create(h5_tmp);
    std::vector<io::H5Series> cols;
    for (const auto& [n, unit] : kFrameColumns)
      cols.push_back(io::H5Series::create(out, std::string("frames/") + n, {}, unit));
    const auto& cg = grids.column;
    const auto& eg = grids.envelope;
    auto cd_series = io::H5Series::create(out, "frames/column_density", {hsize_t(cg.ny), hsize_t(cg.nx)}, "grains per cell");
    auto env_series = io::H5Series::create(out, "frames/envelope", {hsize_t(eg.ny), hsize_t(eg.nx)}, "sigma");
    auto prof_series = io::H5Series::create(out, "frames/profile", {hsize_t(cg.nx)}, "grains per cell");
    std::vector<io::H5Series> evidence;  // the classifier's evidence, as in /strobe
    for (const auto& [n, unit] : output::kPatternEvidence)
      evidence.push_back(io::H5Series::create(out, std::string("frames/") + n, {}, unit));
    output::ResponseTracker response;

    bool warned_K = false;
    for (std::uint64_t k = 0; k < gsd.frames(); k += static_cast<std::uint64_t>(o.every)) {
      Snapshot s;
      try {
        s = gsd.read(k);
      } catch (const std::runtime_error& e) {
        // A killed run can leave a last frame whose index entries were only partly written
        // (resume repairs it): skip that one, refuse damage anywhere else.
        if (k + 1 != gsd.frames()) throw;
        fmt::print(stderr, "oscillon analyze: warning: skipping the last frame: {}\n", e.what());
        break;
      }
      // The exact K and diameter of the run (the file holds them in float).
      if (std::abs(s.K - cfg.system.K) <= 1e-6 * cfg.system.K &&
          std::abs(s.diameter - cfg.system.diameter) <= 1e-6 * cfg.system.diameter) {
        s.K = cfg.system.K;
        s.diameter = cfg.system.diameter;
      } else if (!s.r.empty() && !warned_K) {
        fmt::print(stderr, "oscillon analyze: warning: frame {}: K = {}, d = {} differ from config.toml ({}, {})\n",
                   k, s.K, s.diameter, cfg.system.K, cfg.system.diameter);
        warned_K = true;
      }
      const output::StrobeMeasures m = output::measure_strobe(s, grids);
      FrameResult fr;
      fr.cycle = s.cycle;
      fr.stage = stage_of(s.cycle);
      fr.amplitude = m.mode.amplitude;
      fr.wavelength = m.mode.wavelength;
      fr.pattern = static_cast<int>(m.pattern.type);
      fr.energies = analysis::kinetic_energies(s);
      const double row[] = {s.time, static_cast<double>(s.cycle), static_cast<double>(fr.stage),
                            static_cast<double>(k), m.mode.amplitude, m.mode.wavelength, m.mode.kx,
                            m.mode.ky, static_cast<double>(fr.pattern), m.pattern.psi2,
                            m.pattern.psi4, m.pattern.psi6, m.pattern.wavelength, m.pattern.contrast,
                            s.plate_z, s.phase, fr.energies.translational, fr.energies.rotational,
                            fr.energies.ratio};
      static_assert(std::size(row) == std::size(kFrameColumns));
      for (std::size_t c = 0; c < cols.size(); ++c) cols[c].append(&row[c]);
      const auto resp = response.add(s.cycle, m.column_density.data, m.pattern.type == analysis::PatternType::Flat);
      const std::vector<double> ev = output::pattern_evidence(m.pattern, resp);
      for (std::size_t c = 0; c < evidence.size(); ++c) evidence[c].append(&ev[c]);
      fr.label = m.pattern.label;
      fr.confidence = m.pattern.confidence;
      fr.response = analysis::to_string(resp.response);
      panels.push_back({m.column_density, fmt::format("c {} {} {:.2f}", s.cycle, fr.label, fr.confidence),
                        fmt::format("{}{}lambda {:.1f}", fr.response, fr.response.empty() ? "" : " ",
                                    m.pattern.wavelength)});
      cd_series.append(m.column_density.data);
      env_series.append(m.envelope.data);
      prof_series.append(m.profile.data);
      frames.push_back(fr);

      // Against results.h5 /strobe at the same cycle.
      if (const auto it = strobe_row.find(s.cycle); it != strobe_row.end()) {
        const hsize_t r = it->second;
        ++cmp.frames;
        const std::map<std::string, double> mine = {
            {"time", s.time}, {"amplitude", m.mode.amplitude}, {"wavelength", m.mode.wavelength},
            {"kx", m.mode.kx}, {"ky", m.mode.ky}, {"psi2", m.pattern.psi2}, {"psi4", m.pattern.psi4},
            {"psi6", m.pattern.psi6}, {"pattern_wavelength", m.pattern.wavelength},
            {"contrast", m.pattern.contrast}, {"plate_z", s.plate_z}, {"phase", s.phase}};
        for (const auto& [n, v] : mine) cmp.note(n, std::abs(v - strobe_cols[n].at(r)));
        if (strobe_cols["pattern"].at(r) != fr.pattern) ++cmp.pattern_mismatch;
        const auto cd = strobe_cd->read_row(r);
        const auto env = strobe_env->read_row(r);
        const auto prof = strobe_profile->read_row(r);
        double cd_max = 0, env_max = 0, prof_max = 0;
        for (std::size_t i = 0; i < cd.size(); ++i) {
          const double diff = std::abs(cd[i] - m.column_density.data[i]);
          cd_max = std::max(cd_max, diff);
          cmp.cd_moved += 0.5 * diff;
          if (diff != 0) ++cmp.cd_cells_differ;
        }
        cmp.cd_cells += cd.size();
        for (std::size_t i = 0; i < env.size(); ++i) env_max = std::max(env_max, std::abs(env[i] - m.envelope.data[i]));
        for (std::size_t i = 0; i < prof.size(); ++i) prof_max = std::max(prof_max, std::abs(prof[i] - m.profile.data[i]));
        cmp.note("column_density", cd_max);
        cmp.note("envelope", env_max);
        cmp.note("profile", prof_max);
      }
      // Energies at phase 0 are those at the end of the previous cycle (/timeseries).
      if (cfg.output.strobe_phase == 0.0 && s.cycle > 0) {
        if (const auto it = series_row.find(s.cycle); it != series_row.end()) {
          const double et = ts_Etrans.at(it->second), er = ts_Erot.at(it->second);
          ++cmp.energy_frames;
          if (et > 0) cmp.energy_rel = std::max(cmp.energy_rel, std::abs(fr.energies.translational - et) / et);
          if (er > 0) cmp.energy_rel = std::max(cmp.energy_rel, std::abs(fr.energies.rotational - er) / er);
        }
      }
    }

    // Per-stage table.
    const int n_phase = plate_shape.size() == 2 ? static_cast<int>(plate_shape[1]) : 0;
    for (auto& st : stages) {
      std::vector<const FrameResult*> in_stage;
      analysis::EnergyRatio ratio;
      for (const auto& f : frames) {
        if (f.stage != st.index) continue;
        in_stage.push_back(&f);
        ratio.add(f.energies);
        if (f.pattern >= 0 && f.pattern < kPatternKinds) ++st.patterns[f.pattern];
      }
      st.frames = in_stage.size();
      if (!in_stage.empty()) {
        analysis::PatternAmplitude amp;
        const std::size_t first = in_stage.size() > kFig1Frames ? in_stage.size() - kFig1Frames : 0;
        for (std::size_t i = first; i < in_stage.size(); ++i) amp.add(in_stage[i]->amplitude, in_stage[i]->wavelength);
        st.fig1_frames = amp.count();
        st.amp_mean = amp.mean();
        st.amp_std = amp.stddev();
        st.wl_mean = amp.mean_wavelength();
        st.wl_std = amp.stddev_wavelength();
        st.rot_trans = ratio.ratio();
      }
      // Cycles of the stage in /timeseries: mean collisions per grain, mean plate collisions per
      // phase bin -> impact phase, bins in fractions of the cycle from phase 0, converted to the
      // paper's ft = (phase / 2 pi + 1/4) mod 1.
      std::vector<double> rate(static_cast<std::size_t>(n_phase), 0.0);
      std::size_t rows = 0, cpg_rows = 0;
      double cpg = 0;
      for (std::size_t i = 0; i < ts_stage.size(); ++i) {
        if (static_cast<int>(ts_stage[i]) != st.index) continue;
        cpg += ts_cpg[i];
        ++cpg_rows;
        if (n_phase == 0 || (i + 1) * static_cast<std::size_t>(n_phase) > ts_plate_by_phase.size()) continue;
        const double* row = &ts_plate_by_phase[i * static_cast<std::size_t>(n_phase)];
        if (std::isnan(row[0])) continue;  // a cycle run before the dataset existed
        for (int p = 0; p < n_phase; ++p) rate[p] += row[p];
        ++rows;
      }
      if (cpg_rows) st.collisions_per_grain = cpg / static_cast<double>(cpg_rows);
      if (rows > 0) {
        for (double& r : rate) r /= static_cast<double>(rows);
        const auto imp = analysis::impact_phase_from_rate(rate);
        if (imp.found) st.impact_ft = std::fmod(imp.ft + 0.25, 1.0);
      }
    }

    // stages/ in analysis.h5: the table's numeric columns.
    const auto ns = static_cast<hsize_t>(stages.size());
    auto stage_col = [&](const char* name, const char* unit, auto get) {
      std::vector<double> v;
      for (const auto& s : stages) v.push_back(static_cast<double>(get(s)));
      out.write_dataset(std::string("stages/") + name, v, {ns}, unit);
    };
    stage_col("first_cycle", "1", [](const StageRow& s) { return s.first_cycle; });
    stage_col("cycles", "1", [](const StageRow& s) { return s.cycles; });
    stage_col("Gamma", "1", [](const StageRow& s) { return s.Gamma; });
    stage_col("frames", "1", [](const StageRow& s) { return s.frames; });
    stage_col("amplitude_frames", "1", [](const StageRow& s) { return s.fig1_frames; });
    stage_col("amplitude_mean", "sigma", [](const StageRow& s) { return s.amp_mean; });
    stage_col("amplitude_std", "sigma", [](const StageRow& s) { return s.amp_std; });
    stage_col("wavelength_mean", "sigma", [](const StageRow& s) { return s.wl_mean; });
    stage_col("wavelength_std", "sigma", [](const StageRow& s) { return s.wl_std; });
    for (int p = 0; p < kPatternKinds; ++p) {
      const std::string n = std::string("n_") + analysis::to_string(static_cast<analysis::PatternType>(p));
      stage_col(n.c_str(), "1", [p](const StageRow& s) { return s.patterns[p]; });
    }
    stage_col("rot_trans_ratio", "1", [](const StageRow& s) { return s.rot_trans; });
    stage_col("impact_ft", "1", [](const StageRow& s) { return s.impact_ft; });
    stage_col("collisions_per_grain", "1", [](const StageRow& s) { return s.collisions_per_grain; });
    std::string names;
    for (const auto& s : stages) names += (names.empty() ? "" : "\n") + s.name;
    out.set_attr("stages", "names", names);
    out.set_attr("stages", "description",
                 "one row per stage of config.toml; amplitude_*/wavelength_*: dominant envelope mode over "
                 "the last amplitude_frames (<= 10) frames of the stage (paper Fig. 1); n_<pattern>: "
                 "frames per pattern label; rot_trans_ratio: sum E_rot / sum E_trans over the stage's "
                 "frames; impact_ft: impact phase (paper Fig. 5 convention, ft = 0 at the plate's lowest "
                 "point) from the stage's mean timeseries/plate_collisions_by_phase; "
                 "collisions_per_grain: mean of timeseries/collisions_per_grain over the stage");
    out.set_attr("frames", "description",
                 "one row per analysed trajectory.gsd frame (gsd_frame), recomputed with the functions of "
                 "the live /strobe recorder (same grids, same pattern rule); E_trans, E_rot, ratio: "
                 "kinetic energies of the frame (float-precision velocities)");
    out.set_attr("frames", "grid", grids.grid);
    out.set_attr("frames", "envelope_dx", eg.dx);
    out.set_attr("frames", "envelope_dy", eg.dy);
    out.set_attr("frames", "envelope_dz", grids.envelope_dz);
    out.set_attr("/", "source", d.trajectory());
    out.set_attr("/", "gsd_frames", static_cast<std::int64_t>(gsd.frames()));
    out.set_attr("/", "every", static_cast<std::int64_t>(o.every));
    out.set_attr("/", "oscillon_version", std::string(OSC_VERSION) + " (" + OSC_GIT_COMMIT + ")");
  }
  fs::rename(h5_tmp, h5_path);
  tmp_guard.done = true;

  // The contact sheet: at most kSheetPanels frames, evenly spaced, the last one included.
  const std::string sheet = o.dir + "/images/contact_sheet.png";
  {
    std::vector<output::SheetPanel> shown;
    const std::size_t n = panels.size(), every = std::max<std::size_t>(1, (n + kSheetPanels - 1) / kSheetPanels);
    for (std::size_t i = n == 0 ? 0 : (n - 1) % every; i < n; i += every) shown.push_back(std::move(panels[i]));
    fs::create_directories(o.dir + "/images");
    output::write_contact_sheet(sheet, "strobed frames: cycle, pattern label, confidence", shown);
  }

  // analysis.csv and the table on stdout.
  std::string csv =
      "stage,name,first_cycle,cycles,Gamma,frames,amplitude_frames,amplitude_mean,amplitude_std,"
      "wavelength_mean,wavelength_std,n_flat,n_stripes,n_squares,n_hexagons,n_disordered,n_cellular,"
      "rot_trans_ratio,impact_ft,collisions_per_grain\n";
  for (const auto& s : stages) {
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", s.index,
                       csv_field(s.name), s.first_cycle, s.cycles, num(s.Gamma, 10), s.frames,
                       s.fig1_frames, num(s.amp_mean, 10), num(s.amp_std, 10), num(s.wl_mean, 10),
                       num(s.wl_std, 10), s.patterns[0], s.patterns[1], s.patterns[2], s.patterns[3],
                       s.patterns[4], s.patterns[5], num(s.rot_trans, 10), num(s.impact_ft, 10),
                       num(s.collisions_per_grain, 10));
  }
  io::atomic_write_file(o.dir + "/analysis.csv", csv);

  fmt::print("{}: {} of {} trajectory frames (every {}), {} grains, {} x {} box\n", o.dir,
             frames.size(), gsd.frames(), o.every, cfg.system.N, cfg.system.Lx, cfg.system.Ly);
  std::size_t name_w = 5;
  for (const auto& s : stages) name_w = std::max(name_w, s.name.size());
  fmt::print("{:>5}  {:<{}}  {:>6}  {:>6}  {:>6}  {:>22}  {:>10}  {:>9}  {:>9}  {:>8}  {}\n", "stage",
             "name", name_w, "cycles", "Gamma", "frames", "amplitude (last <=10)", "wavelength",
             "Erot/Etr", "impact_ft", "coll/gr", "patterns");
  for (const auto& s : stages) {
    std::string pats;
    for (int p = 0; p < kPatternKinds; ++p)
      if (s.patterns[p])
        pats += fmt::format("{}{} {}", pats.empty() ? "" : ", ",
                            analysis::to_string(static_cast<analysis::PatternType>(p)), s.patterns[p]);
    fmt::print("{:>5}  {:<{}}  {:>6}  {:>6.3f}  {:>6}  {:>22}  {:>10}  {:>9}  {:>9}  {:>8}  {}\n", s.index,
               s.name, name_w, s.cycles, s.Gamma, s.frames,
               s.frames ? fmt::format("{:.4f} +- {:.4f} ({})", s.amp_mean, s.amp_std, s.fig1_frames) : "-",
               s.frames ? fmt::format("{:.2f}", s.wl_mean) : "-", s.frames ? fmt::format("{:.4f}", s.rot_trans) : "-",
               std::isnan(s.impact_ft) ? "-" : fmt::format("{:.3f}", s.impact_ft),
               std::isnan(s.collisions_per_grain) ? "-" : fmt::format("{:.1f}", s.collisions_per_grain),
               pats.empty() ? "-" : pats);
  }

  if (!results) {
    fmt::print("no results.h5: nothing to compare\n");
  } else if (cmp.frames == 0) {
    fmt::print("{}: no /strobe row at the cycle of an analysed frame: nothing to compare\n", results_path);
  } else {
    fmt::print("against {} /strobe ({} frames at the same cycles; GSD positions are float32):\n",
               results_path, cmp.frames);
    fmt::print("  column_density: {} of {} cells differ, {} grain(s) changed cell, max |diff| {}\n",
               cmp.cd_cells_differ, cmp.cd_cells, num(cmp.cd_moved), num(cmp.max_abs["column_density"]));
    fmt::print("  pattern label differs in {} frame(s)\n", cmp.pattern_mismatch);
    std::string line = "  max |diff|:";
    for (const auto& [n, v] : cmp.max_abs)
      if (n != "column_density") line += fmt::format(" {} {}", n, num(v, 3));
    fmt::print("{}\n", line);
    if (cmp.energy_frames)
      fmt::print("  E_trans, E_rot vs /timeseries at the same instant ({} frames): max relative diff {}\n",
                 cmp.energy_frames, num(cmp.energy_rel, 3));
  }
  fmt::print("wrote {}, {} and {}\n", h5_path, o.dir + "/analysis.csv", sheet);
  return kExitOk;
}

}  // namespace osc::app
