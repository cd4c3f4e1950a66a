// The sweep summary: per point, the measurements of its run's last stage (rules in summary.hpp).
#include "sweep/summary.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <variant>

#include "analysis/pattern.hpp"
#include "analysis/response.hpp"
#include "analysis/settle.hpp"
#include "io/atomic_file.hpp"
#include "io/h5.hpp"
#include "output/run_directory.hpp"
#include "sim/setup.hpp"

namespace osc::sweep {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string pattern_label(double code) {
  if (!(code >= 0 && code < analysis::kPatternTypes)) return "";
  return analysis::to_string(static_cast<analysis::PatternType>(static_cast<int>(code)));
}

double mean_of(const std::vector<double>& v, const std::vector<std::size_t>& at) {
  if (at.empty()) return kNaN;
  double sum = 0;
  for (const std::size_t i : at) sum += v.at(i);
  return sum / static_cast<double>(at.size());
}

double sample_std(const std::vector<double>& v, const std::vector<std::size_t>& at) {
  if (at.size() < 2) return kNaN;
  const double m = mean_of(v, at);
  double ss = 0;
  for (const std::size_t i : at) ss += (v.at(i) - m) * (v.at(i) - m);
  return std::sqrt(ss / static_cast<double>(at.size() - 1));
}

std::vector<double> read_or_empty(const io::H5File& f, const std::string& name) {
  return f.exists(name) ? f.read_double(name) : std::vector<double>{};
}

// The drive of stage `k` of `config` as (Gamma, fstar, A, f).
void set_drive(const RunConfig& config, std::size_t k, PointSummary& s) {
  const Stage& stage = config.stages.at(std::min(k, config.stages.size() - 1));
  const DriveSpec& d = stage.params.drive;
  const double g = config.system.gravity;
  s.H = sim::layer_depth(config.system);
  const auto [A, f] = sim::amplitude_frequency(d, s.H, g);
  s.A = A;
  s.f = f;
  s.Gamma = d.by_amplitude ? A * std::pow(2.0 * std::numbers::pi * f, 2) / g : d.Gamma;
  s.fstar = d.by_amplitude ? f * std::sqrt(s.H / g) : d.fstar;
  s.grains_e0 = stage.params.grains.e0;
  s.grains_beta0 = stage.params.grains.beta0;
  s.grains_mu = stage.params.grains.mu;
  s.plate_mu = stage.params.plate.mu;
}

// ---- columns ---------------------------------------------------------------------------------

using Cell = std::variant<double, std::int64_t, std::string>;
struct Column {
  std::string name, unit;
  std::function<Cell(const PointSummary&)> get;
};

const std::vector<Column>& columns() {
  using S = PointSummary;
  static const std::vector<Column> cols = {
      {"state", "", [](const S& s) -> Cell { return s.state; }},
      {"Gamma", "1", [](const S& s) -> Cell { return s.Gamma; }},
      {"fstar", "1", [](const S& s) -> Cell { return s.fstar; }},
      {"A", "sigma", [](const S& s) -> Cell { return s.A; }},
      {"f", "sqrt(g/sigma)", [](const S& s) -> Cell { return s.f; }},
      {"H", "sigma", [](const S& s) -> Cell { return s.H; }},
      {"grains_e0", "1", [](const S& s) -> Cell { return s.grains_e0; }},
      {"grains_beta0", "1", [](const S& s) -> Cell { return s.grains_beta0; }},
      {"grains_mu", "1", [](const S& s) -> Cell { return s.grains_mu; }},
      {"plate_mu", "1", [](const S& s) -> Cell { return s.plate_mu; }},
      {"stage", "1", [](const S& s) -> Cell { return s.stage; }},
      {"frames", "1", [](const S& s) -> Cell { return s.frames; }},
      {"last_frame_cycle", "1", [](const S& s) -> Cell { return s.last_frame_cycle; }},
      {"pattern", "", [](const S& s) -> Cell { return s.pattern; }},
      {"pattern_fraction", "1", [](const S& s) -> Cell { return s.pattern_fraction; }},
      {"response", "", [](const S& s) -> Cell { return s.response; }},
      {"frame_correlation", "1", [](const S& s) -> Cell { return s.frame_correlation; }},
      {"pattern_wavelength", "sigma", [](const S& s) -> Cell { return s.pattern_wavelength; }},
      {"wavelength", "sigma", [](const S& s) -> Cell { return s.wavelength; }},
      {"amplitude", "sigma", [](const S& s) -> Cell { return s.amplitude; }},
      {"amplitude_std", "sigma", [](const S& s) -> Cell { return s.amplitude_std; }},
      {"psi2", "1", [](const S& s) -> Cell { return s.psi2; }},
      {"psi4", "1", [](const S& s) -> Cell { return s.psi4; }},
      {"psi6", "1", [](const S& s) -> Cell { return s.psi6; }},
      {"contrast", "1", [](const S& s) -> Cell { return s.contrast; }},
      {"collisions_per_grain", "1", [](const S& s) -> Cell { return s.collisions_per_grain; }},
      {"rot_trans_ratio", "1", [](const S& s) -> Cell { return s.rot_trans_ratio; }},
      {"cycles_done", "1", [](const S& s) -> Cell { return s.cycles_done; }},
      {"cycles", "1", [](const S& s) -> Cell { return s.cycles; }},
      {"settle", "", [](const S& s) -> Cell { return s.settle; }},
      {"settle_frames", "1", [](const S& s) -> Cell { return s.settle_frames; }},
      {"settle_wavelength_tol", "1", [](const S& s) -> Cell { return s.settle_wavelength_tol; }},
      {"settled_cycle", "1", [](const S& s) -> Cell { return s.settled_cycle; }},
      {"wall_s", "s", [](const S& s) -> Cell { return s.wall_s; }},
  };
  return cols;
}

std::string csv_number(double v) {
  if (std::isnan(v)) return "nan";
  return fmt::format("{:.10g}", v);
}

}  // namespace

void measure_results(const std::string& results_path, const RunConfig& config, PointSummary& s) {
  io::H5File f = io::H5File::open_read(results_path);

  const std::vector<double> ts_stage = read_or_empty(f, "timeseries/stage");
  s.cycles_done = static_cast<std::int64_t>(ts_stage.size());
  const std::vector<double> st_stage = read_or_empty(f, "strobe/stage");

  std::int64_t k = -1;  // the stage measured
  if (!st_stage.empty()) k = static_cast<std::int64_t>(*std::max_element(st_stage.begin(), st_stage.end()));
  s.stage = k;
  const std::size_t drive_stage =
      k >= 0 ? static_cast<std::size_t>(k)
             : (!ts_stage.empty() ? static_cast<std::size_t>(*std::max_element(ts_stage.begin(), ts_stage.end()))
                                  : config.stages.size() - 1);
  set_drive(config, drive_stage, s);

  // Time series over the measured stage's cycles.
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < ts_stage.size(); ++i)
    if (static_cast<std::size_t>(ts_stage[i]) == drive_stage) rows.push_back(i);
  s.collisions_per_grain = mean_of(read_or_empty(f, "timeseries/collisions_per_grain"), rows);
  s.rot_trans_ratio = mean_of(read_or_empty(f, "timeseries/rot_trans_ratio"), rows);

  // The frames of the measured stage; the settle rule on those of the last stage.
  std::vector<std::size_t> sel;
  for (std::size_t i = 0; i < st_stage.size(); ++i)
    if (static_cast<std::int64_t>(st_stage[i]) == k) sel.push_back(i);
  const std::vector<double> pattern = read_or_empty(f, "strobe/pattern");
  const std::vector<double> cycle = read_or_empty(f, "strobe/cycle");
  s.settle_frames = config.settle.frames;
  s.settle_wavelength_tol = config.settle.frames > 0 ? config.settle.wavelength_tol : kNaN;
  const bool last_stage = k + 1 == static_cast<std::int64_t>(config.stages.size());
  std::vector<analysis::SettleFrame> frames;  // the last stage's, for the settle rule
  if (config.settle.frames > 0 && last_stage) {
    const std::vector<double> wavelength = read_or_empty(f, "strobe/pattern_wavelength");
    const std::vector<double> snr = read_or_empty(f, "strobe/snr");
    for (const std::size_t i : sel)
      frames.push_back({static_cast<analysis::PatternType>(static_cast<int>(pattern.at(i))), wavelength.at(i),
                        static_cast<std::int64_t>(cycle.at(i)), i < snr.size() ? snr[i] : kNaN});
  }
  if (config.settle.frames > 0) {
    if (last_stage) {
      const std::ptrdiff_t at = analysis::settled_at(frames, config.settle);
      if (at >= 0) {
        s.settle = "settled";
        s.settled_cycle = frames[static_cast<std::size_t>(at)].cycle;
      }
    }
    if (s.settle.empty()) s.settle = s.state == "finished" ? "unsettled" : "not yet";
  }
  // The window measured: the settle rule's (its last window, and with parity "best" the frames of
  // the parity it looks at), else the last kSummaryFrames frames.
  const std::size_t n_frames = config.settle.frames > 0 ? analysis::window_length(config.settle) : kSummaryFrames;
  if (sel.size() > n_frames) {
    sel.erase(sel.begin(), sel.end() - static_cast<std::ptrdiff_t>(n_frames));
    frames.erase(frames.begin(), frames.end() - std::min(frames.size(), n_frames));
  }
  if (config.settle.frames > 0 && last_stage && config.settle.parity == SettleParity::Best) {
    std::vector<std::size_t> kept;
    for (const std::size_t q : analysis::best_parity(frames)) kept.push_back(sel.at(q));
    sel = kept;
  }
  s.frames = static_cast<std::int64_t>(sel.size());
  if (!sel.empty()) s.last_frame_cycle = static_cast<std::int64_t>(cycle.at(sel.back()));
  if (sel.empty()) {
    s.note = "no strobed frames yet";
    return;
  }

  std::map<int, std::pair<int, std::size_t>> votes;  // code -> (count, last position)
  for (std::size_t q = 0; q < sel.size(); ++q) {
    auto& v = votes[static_cast<int>(pattern.at(sel[q]))];
    ++v.first;
    v.second = q;
  }
  int best = -1;
  std::pair<int, std::size_t> best_vote{0, 0};
  for (const auto& [code, vote] : votes)
    if (best < 0 || vote > best_vote) best = code, best_vote = vote;
  s.pattern_fraction = static_cast<double>(best_vote.first) / static_cast<double>(sel.size());
  s.pattern = 2 * best_vote.first > static_cast<int>(sel.size()) ? pattern_label(best) : "mixed";

  s.pattern_wavelength = mean_of(f.read_double("strobe/pattern_wavelength"), sel);
  s.wavelength = mean_of(f.read_double("strobe/wavelength"), sel);
  const std::vector<double> amplitude = f.read_double("strobe/amplitude");
  s.amplitude = mean_of(amplitude, sel);
  s.amplitude_std = sample_std(amplitude, sel);
  s.psi2 = mean_of(f.read_double("strobe/psi2"), sel);
  s.psi4 = mean_of(f.read_double("strobe/psi4"), sel);
  s.psi6 = mean_of(f.read_double("strobe/psi6"), sel);
  s.contrast = mean_of(f.read_double("strobe/contrast"), sel);

  // f/2 or f/4: frames 2 cycles apart alike or inverted (pairs of the window 2 cycles apart).
  s.frame_correlation = kNaN;
  const std::int64_t every = config.output.strobe_every;
  if ((every == 1 || every == 2) && f.exists("strobe/column_density")) {
    io::H5Series cd = io::H5Series::open(f, "strobe/column_density");
    std::map<std::size_t, std::vector<double>> field;
    const auto row = [&](std::size_t i) -> const std::vector<double>& {
      auto it = field.find(i);
      if (it == field.end()) it = field.emplace(i, cd.read_row(i)).first;
      return it->second;
    };
    double sum = 0;
    int pairs = 0;
    for (std::size_t q = 0; q < sel.size(); ++q) {
      for (std::size_t r = q + 1; r < sel.size() && r <= q + 2; ++r) {
        const std::size_t i = sel[q], j = sel[r];
        if (cycle.at(j) - cycle.at(i) != 2.0 || j >= cd.size()) continue;
        const double c = analysis::pearson_correlation(row(i), row(j));
        if (std::isnan(c)) continue;
        sum += c;
        ++pairs;
      }
    }
    if (pairs > 0) s.frame_correlation = sum / pairs;
  }
  s.response = s.pattern == "flat" ? "" : analysis::to_string(analysis::response_from_correlation(s.frame_correlation));
}

PointSummary summarize_point(const Sweep& sweep, const SweepDirectory& dir, std::size_t index) {
  const Point& p = sweep.points.at(index);
  PointSummary s;
  s.index = p.index;
  s.name = p.name;
  const std::string run_dir = dir.point(p.name);
  s.state = to_string(point_state(run_dir));
  for (const Stage& stage : p.config.stages) s.cycles += stage.cycles;
  set_drive(p.config, p.config.stages.size() - 1, s);
  s.pattern_fraction = s.frame_correlation = s.pattern_wavelength = s.wavelength = s.amplitude = s.amplitude_std =
      s.psi2 = s.psi4 = s.psi6 = s.contrast = s.collisions_per_grain = s.rot_trans_ratio = kNaN;
  s.settle_frames = p.config.settle.frames;
  s.settle_wavelength_tol = p.config.settle.frames > 0 ? p.config.settle.wavelength_tol : kNaN;
  s.wall_s = point_wall_seconds(run_dir);
  if (s.state == "absent") {
    s.note = "not run";
    return s;
  }
  const output::RunDirectory d{run_dir};
  std::string why = "no results.h5";
  for (const std::string& path : {d.results(), d.results() + ".ckpt"}) {
    std::error_code ec;
    if (!fs::exists(path, ec)) continue;
    try {
      measure_results(path, p.config, s);
      return s;
    } catch (const std::exception& e) {  // e.g. locked by the run that is writing it
      why = e.what();
    }
  }
  s.note = why;
  return s;
}

std::vector<PointSummary> summarize(const Sweep& sweep, const SweepDirectory& dir) {
  std::vector<PointSummary> rows;
  for (std::size_t i = 0; i < sweep.points.size(); ++i) rows.push_back(summarize_point(sweep, dir, i));
  return rows;
}

std::string summary_csv(const Sweep& sweep, const std::vector<PointSummary>& rows) {
  std::string out = "index,point";
  for (const Axis& a : sweep.axes) out += "," + csv_field(a.key);
  for (const Column& c : columns()) out += "," + c.name;
  out += "\n";
  for (const PointSummary& s : rows) {
    out += fmt::format("{},{}", s.index, s.name);
    const Point& p = sweep.points.at(s.index);
    for (std::size_t a = 0; a < sweep.axes.size(); ++a)
      out += "," + csv_field(sweep.axes[a].labels[p.value_index[a]]);
    for (const Column& c : columns()) {
      const Cell v = c.get(s);
      if (const auto* x = std::get_if<double>(&v))
        out += "," + csv_number(*x);
      else if (const auto* i = std::get_if<std::int64_t>(&v))
        out += fmt::format(",{}", *i);
      else
        out += "," + csv_field(std::get<std::string>(v));
    }
    out += "\n";
  }
  return out;
}

void write_summary_h5(const std::string& path, const Sweep& sweep, const std::vector<PointSummary>& rows) {
  const std::string tmp = path + ".tmp";
  {
    io::H5File f = io::H5File::create(tmp);
    const hsize_t n = rows.size();
    f.set_attr("/", "description",
               "oscillon sweep summary: one row per point (docs/outputs.md, Sweep directories)");
    f.set_attr("/", "source", sweep.source);
    f.set_attr("/", "points", static_cast<std::int64_t>(sweep.points.size()));
    f.set_attr("/", "frames", static_cast<std::int64_t>(kSummaryFrames));
    std::string keys;
    for (const Axis& a : sweep.axes) keys += (keys.empty() ? "" : "\n") + a.key;
    f.set_attr("/", "axes", keys);
    f.set_attr("/", "oscillon_version", OSC_VERSION);

    std::vector<std::int64_t> index;
    std::vector<std::string> names;
    for (const PointSummary& s : rows) index.push_back(static_cast<std::int64_t>(s.index)), names.push_back(s.name);
    f.write_dataset("index", index, {n}, "1");
    f.write_strings("point", names);
    f.create_group("axes");
    for (std::size_t a = 0; a < sweep.axes.size(); ++a) {
      const Axis& axis = sweep.axes[a];
      const std::string name = "axes/" + axis.key;
      if (axis.numeric) {
        std::vector<double> v;
        for (const PointSummary& s : rows) v.push_back(axis.numbers[sweep.points.at(s.index).value_index[a]]);
        f.write_dataset(name, v, {n});
      } else {
        std::vector<std::string> v;
        for (const PointSummary& s : rows) v.push_back(axis.labels[sweep.points.at(s.index).value_index[a]]);
        f.write_strings(name, v);
      }
    }
    for (const Column& c : columns()) {
      const Cell proto = c.get(PointSummary{});  // each column has one type
      if (std::holds_alternative<double>(proto)) {
        std::vector<double> v;
        for (const PointSummary& s : rows) v.push_back(std::get<double>(c.get(s)));
        f.write_dataset(c.name, v, {n}, c.unit);
      } else if (std::holds_alternative<std::int64_t>(proto)) {
        std::vector<std::int64_t> v;
        for (const PointSummary& s : rows) v.push_back(std::get<std::int64_t>(c.get(s)));
        f.write_dataset(c.name, v, {n}, c.unit);
      } else {
        std::vector<std::string> v;
        for (const PointSummary& s : rows) v.push_back(std::get<std::string>(c.get(s)));
        f.write_strings(c.name, v);
      }
    }
  }
  fs::rename(tmp, path);
}

}  // namespace osc::sweep
