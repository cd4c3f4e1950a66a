// Tests of the sweep summary (sweep/summary.hpp) on synthetic results.h5 files: the frames and
// cycles it averages, the pattern vote, the f/2 / f/4 response, the CSV and HDF5 tables.
#include "sweep/summary.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "io/h5.hpp"
#include "sweep/sweep_dir.hpp"
#include "sweep/sweep_file.hpp"
#include "unit/test_support.hpp"

namespace {

namespace fs = std::filesystem;
using osc::io::H5File;
using osc::io::H5Series;
using osc::sweep::PointSummary;

const std::string kSweep =
    "[base.system]\nN = 200\nLx = 10\nLy = 10\n"
    "[base.output]\nstrobe_every = 2\n"
    "[[base.stage]]\nname = \"warm\"\ncycles = 6\n"
    "[[base.stage]]\nname = \"measure\"\ncycles = 24\n"
    "[axes]\n\"drive.Gamma\" = [2, 3]\n\"drive.fstar\" = [0.4]\n";

struct Frame {
  int stage;
  int cycle;
  int pattern;
  double amplitude;
  double sign;  // column density = 5 + sign cos(2 pi x / 5)
  double snr = 0;
};

constexpr int kNx = 10, kNy = 10;

// A results.h5 with the datasets the summary reads, laid out as the recorders write them.
void write_results(const std::string& path, const std::vector<Frame>& frames, const std::vector<int>& ts_stage) {
  H5File f = H5File::create(path);
  auto ts = [&](const std::string& name) { return H5Series::create(f, "timeseries/" + name, {}, "1"); };
  H5Series stage = ts("stage"), cpg = ts("collisions_per_grain"), ratio = ts("rot_trans_ratio");
  for (std::size_t i = 0; i < ts_stage.size(); ++i) {
    stage.append({static_cast<double>(ts_stage[i])});
    cpg.append({ts_stage[i] == 0 ? 1000.0 : 10.0 + static_cast<double>(i % 2)});  // last stage: mean 10.5
    ratio.append({ts_stage[i] == 0 ? 9.0 : 0.03});
  }
  auto st = [&](const std::string& name) { return H5Series::create(f, "strobe/" + name, {}, "1"); };
  H5Series s_stage = st("stage"), s_cycle = st("cycle"), s_pattern = st("pattern"), s_amp = st("amplitude"),
           s_wl = st("wavelength"), s_pwl = st("pattern_wavelength"), s_p2 = st("psi2"), s_p4 = st("psi4"),
           s_p6 = st("psi6"), s_contrast = st("contrast"), s_snr = st("snr");
  H5Series cd = H5Series::create(f, "strobe/column_density", {kNy, kNx}, "grains per cell");
  for (const Frame& fr : frames) {
    s_stage.append({static_cast<double>(fr.stage)});
    s_cycle.append({static_cast<double>(fr.cycle)});
    s_pattern.append({static_cast<double>(fr.pattern)});
    s_amp.append({fr.amplitude});
    s_wl.append({5.0});
    s_pwl.append({fr.stage == 0 ? 99.0 : 4.0});
    s_p2.append({0.1});
    s_p4.append({0.9});
    s_p6.append({0.2});
    s_contrast.append({50.0});
    s_snr.append({fr.snr});
    std::vector<double> field;
    for (int y = 0; y < kNy; ++y)
      for (int x = 0; x < kNx; ++x) field.push_back(5.0 + fr.sign * std::cos(2 * std::numbers::pi * x / 5.0));
    cd.append(field);
  }
}

// 3 frames of stage 0 (cycles 0, 2, 4), then 12 of stage 1 (cycles 6 ... 28).
std::vector<Frame> frames(const std::vector<int>& patterns_of_stage1, bool alternate) {
  std::vector<Frame> out;
  for (int c = 0; c < 6; c += 2) out.push_back({0, c, 2, 100.0, 1.0});
  for (int k = 0; k < 12; ++k)
    out.push_back({1, 6 + 2 * k, patterns_of_stage1[static_cast<std::size_t>(k)], static_cast<double>(k),
                   alternate && k % 2 ? -1.0 : 1.0});
  return out;
}

std::vector<int> stages_of_cycles() {
  std::vector<int> s(6, 0);
  s.resize(30, 1);
  return s;
}

class SweepSummary : public osc::test::ScratchDirTest {
 protected:
  osc::sweep::Sweep sweep = osc::sweep::parse_sweep_file(kSweep, "s.toml");

  // The summary of results.h5 for a run in `state` with configuration `config`.
  PointSummary measured(const osc::RunConfig& config, const std::string& state = "finished") {
    PointSummary s;
    s.state = state;
    osc::sweep::measure_results(file("results.h5"), config, s);
    return s;
  }
};

TEST_F(SweepSummary, MeasuresTheLastFramesOfTheLastStage) {
  // The last 10 frames of stage 1 are k = 2..11: 7 hexagons (3) and 3 squares (2).
  const std::vector<int> p = {0, 0, 2, 3, 3, 2, 3, 3, 2, 3, 3, 3};
  write_results(file("results.h5"), frames(p, false), stages_of_cycles());
  PointSummary s;
  osc::sweep::measure_results(file("results.h5"), sweep.points[0].config, s);
  EXPECT_EQ(s.stage, 1);
  EXPECT_EQ(s.frames, 10);
  EXPECT_EQ(s.pattern, "hexagons");
  EXPECT_DOUBLE_EQ(s.pattern_fraction, 0.7);
  EXPECT_DOUBLE_EQ(s.amplitude, 6.5);  // mean of 2..11
  EXPECT_NEAR(s.amplitude_std, std::sqrt(110.0 / 12.0), 1e-12);  // sample std of 10 consecutive integers
  EXPECT_DOUBLE_EQ(s.pattern_wavelength, 4.0);  // stage 0's 99 is not averaged
  EXPECT_DOUBLE_EQ(s.wavelength, 5.0);
  EXPECT_DOUBLE_EQ(s.psi4, 0.9);
  EXPECT_DOUBLE_EQ(s.contrast, 50.0);
  EXPECT_DOUBLE_EQ(s.collisions_per_grain, 10.5);  // stage 1's cycles only
  EXPECT_NEAR(s.rot_trans_ratio, 0.03, 1e-15);
  EXPECT_EQ(s.cycles_done, 30);
  EXPECT_NEAR(s.frame_correlation, 1.0, 1e-12);
  EXPECT_EQ(s.response, "f/2");
  EXPECT_DOUBLE_EQ(s.Gamma, 2.0);
  EXPECT_DOUBLE_EQ(s.fstar, 0.4);
  EXPECT_DOUBLE_EQ(s.H, 200 * std::numbers::pi / 6 / (0.58 * 100));
  EXPECT_DOUBLE_EQ(s.grains_mu, 0.5);
}

// The settle rule's columns (analysis/settle.hpp): recomputed from the frames of the last stage.
TEST_F(SweepSummary, SettleColumnsFollowTheRuleOnTheLastStage) {
  // stage 1 frames k = 0..11 at cycles 6 + 2k: flat, flat, then squares from k = 2 on, except a
  // hexagons frame at k = 5; with 4 frames the rule first holds at k = 9 (6, 7, 8, 9): cycle 24
  const std::vector<int> p = {0, 0, 2, 2, 2, 3, 2, 2, 2, 2, 2, 2};
  write_results(file("results.h5"), frames(p, false), stages_of_cycles());
  osc::RunConfig config = sweep.points[0].config;
  EXPECT_EQ(PointSummary{}.settle, "");
  config.settle.frames = 4;
  const PointSummary s = measured(config);
  EXPECT_EQ(s.settle, "settled");
  EXPECT_EQ(s.settled_cycle, 24);
  EXPECT_EQ(s.settle_frames, 4);
  EXPECT_DOUBLE_EQ(s.settle_wavelength_tol, 0.1);
  EXPECT_EQ(s.frames, 4);  // the summary measures the settle window
  EXPECT_EQ(s.pattern, "squares");

  config.settle.frames = 8;  // never 8 squares in a row: finished at the cap, unsettled
  const PointSummary u = measured(config);
  EXPECT_EQ(u.settle, "unsettled");
  EXPECT_EQ(u.settled_cycle, -1);
  const PointSummary r = measured(config, "running");
  EXPECT_EQ(r.settle, "not yet");

  PointSummary off;  // rule off: no verdict, the last 10 frames
  osc::sweep::measure_results(file("results.h5"), sweep.points[0].config, off);
  EXPECT_EQ(off.settle, "");
  EXPECT_EQ(off.settle_frames, 0);
  EXPECT_TRUE(std::isnan(off.settle_wavelength_tol));
  EXPECT_EQ(off.frames, 10);

  const std::string csv = osc::sweep::summary_csv(sweep, {s});
  EXPECT_NE(csv.find(",cycles,settle,settle_frames,settle_wavelength_tol,settled_cycle,wall_s\n"), std::string::npos)
      << csv;
  EXPECT_NE(csv.find(",settled,4,0.1,24,"), std::string::npos) << csv;
}

TEST_F(SweepSummary, WithParityBestTheWindowIsTheFramesOfTheBetterParity) {
  // Reference: settle.hpp, Parity. Stage 1 strobed every cycle (cycles 6 ... 29) as an f/4
  // pattern gives it: stripes (1) at snr 6 on even cycles, inverted every 2 cycles; "flat" at snr
  // 1.8 on odd ones. With 4 frames of one parity out of 8, the rule first holds at the first
  // full window, cycles 6 ... 13 (its even frames 6, 8, 10, 12): settled at the frame of cycle 13,
  // the window's last; the summary measures the last window's even
  // frames (22 ... 28): stripes, 4 frames, the last at cycle 28, f/4.
  std::vector<Frame> f;
  for (int c = 0; c < 6; ++c) f.push_back({0, c, 0, 1.0, 1.0, 1.0});
  for (int c = 6; c < 30; ++c)
    f.push_back(c % 2 == 0 ? Frame{1, c, 1, 2.0, (c / 2) % 2 ? -1.0 : 1.0, 6.0} : Frame{1, c, 0, 0.1, 0.0, 1.8});
  write_results(file("results.h5"), f, stages_of_cycles());
  osc::RunConfig config = sweep.points[0].config;
  config.output.strobe_every = 1;
  config.settle.frames = 4;
  config.settle.parity = osc::SettleParity::Best;
  const PointSummary s = measured(config);
  EXPECT_EQ(s.settle, "settled");
  EXPECT_EQ(s.settled_cycle, 13);
  EXPECT_EQ(s.frames, 4);
  EXPECT_EQ(s.last_frame_cycle, 28);
  EXPECT_EQ(s.pattern, "stripes");
  EXPECT_EQ(s.response, "f/4");
  config.settle.parity = osc::SettleParity::Strobed;  // every frame: the labels alternate
  const PointSummary t = measured(config);
  EXPECT_EQ(t.settle, "unsettled");
  EXPECT_EQ(t.last_frame_cycle, 29);
}

TEST_F(SweepSummary, AnInvertedPatternAfterTwoCyclesIsF4) {
  write_results(file("results.h5"), frames(std::vector<int>(12, 2), true), stages_of_cycles());
  PointSummary s;
  osc::sweep::measure_results(file("results.h5"), sweep.points[1].config, s);
  EXPECT_EQ(s.pattern, "squares");
  EXPECT_NEAR(s.frame_correlation, -1.0, 1e-12);
  EXPECT_EQ(s.response, "f/4");
  EXPECT_DOUBLE_EQ(s.Gamma, 3.0);
}

TEST_F(SweepSummary, FlatLayersAndOtherStrobeIntervalsHaveNoResponse) {
  write_results(file("flat.h5"), frames(std::vector<int>(12, 0), true), stages_of_cycles());
  PointSummary s;
  osc::sweep::measure_results(file("flat.h5"), sweep.points[0].config, s);
  EXPECT_EQ(s.pattern, "flat");
  EXPECT_EQ(s.response, "");

  // Frames 4 cycles apart (strobe_every = 4) cannot tell f/2 from f/4.
  osc::RunConfig every4 = sweep.points[0].config;
  every4.output.strobe_every = 4;
  write_results(file("r.h5"), frames(std::vector<int>(12, 1), false), stages_of_cycles());
  PointSummary t;
  osc::sweep::measure_results(file("r.h5"), every4, t);
  EXPECT_EQ(t.pattern, "stripes");
  EXPECT_TRUE(std::isnan(t.frame_correlation));
  EXPECT_EQ(t.response, "");
}

// Issue 18: the label of the point is the majority (more than half) of its last frames' labels,
// else "mixed"; pattern_fraction is the share of the most frequent one.
TEST_F(SweepSummary, MajorityLabelOrMixed) {
  const std::vector<int> p = {0, 0, 1, 1, 1, 1, 1, 3, 3, 3, 3, 3};  // last 10: 5 stripes, 5 hexagons
  write_results(file("results.h5"), frames(p, false), stages_of_cycles());
  PointSummary s;
  osc::sweep::measure_results(file("results.h5"), sweep.points[0].config, s);
  EXPECT_EQ(s.pattern, "mixed");
  EXPECT_DOUBLE_EQ(s.pattern_fraction, 0.5);
  const std::vector<int> q = {0, 0, 1, 1, 1, 1, 5, 5, 5, 5, 5, 5};  // last 10: 4 stripes, 6 cellular
  write_results(file("results2.h5"), frames(q, false), stages_of_cycles());
  PointSummary t;
  osc::sweep::measure_results(file("results2.h5"), sweep.points[0].config, t);
  EXPECT_EQ(t.pattern, "cellular");
  EXPECT_DOUBLE_EQ(t.pattern_fraction, 0.6);
}

TEST_F(SweepSummary, PointsFromTheirDirectoriesAndTheTables) {
  const osc::sweep::SweepDirectory dir{dir_.string()};
  // Point 0 finished: its config, status (with wall time) and results.
  const std::string p0 = dir.point("0000");
  fs::create_directories(p0);
  std::ofstream(p0 + "/config.toml") << sweep.points[0].config_toml;
  std::ofstream(p0 + "/checkpoint.bin") << "x";
  std::ofstream(p0 + "/status.json") << R"({"state": "finished", "stage": 2, "cycle": 30, "wall_s": 12.5})";
  write_results(p0 + "/results.h5", frames(std::vector<int>(12, 2), false), stages_of_cycles());
  // Point 1 never ran.
  const auto rows = osc::sweep::summarize(sweep, dir);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].state, "finished");
  EXPECT_DOUBLE_EQ(rows[0].wall_s, 12.5);
  EXPECT_EQ(rows[0].pattern, "squares");
  EXPECT_EQ(rows[0].cycles, 30);
  EXPECT_EQ(rows[1].state, "absent");
  EXPECT_TRUE(std::isnan(rows[1].amplitude));
  EXPECT_EQ(rows[1].pattern, "");
  EXPECT_DOUBLE_EQ(rows[1].Gamma, 3.0);  // the drive is known before the point runs
  EXPECT_EQ(osc::sweep::point_state(dir.point("0001")), osc::sweep::PointState::Absent);

  const std::string csv = osc::sweep::summary_csv(sweep, rows);
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_EQ(header.find("index,point,drive.Gamma,drive.fstar,state,Gamma,fstar,"), 0u) << header;
  EXPECT_NE(header.find(",pattern,pattern_fraction,response,frame_correlation,pattern_wavelength,wavelength,"
                        "amplitude,amplitude_std,psi2,psi4,psi6,contrast,collisions_per_grain,rot_trans_ratio,"
                        "cycles_done,cycles,settle,settle_frames,settle_wavelength_tol,settled_cycle,wall_s"),
            std::string::npos)
      << header;
  EXPECT_NE(csv.find("\n0,0000,2,0.4,finished,2,0.4,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n1,0001,3,0.4,absent,3,0.4,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",12.5\n"), std::string::npos) << csv;

  osc::sweep::write_summary_h5(file("summary.h5"), sweep, rows);
  const H5File h = H5File::open_read(file("summary.h5"));
  EXPECT_EQ(h.read_strings("point"), (std::vector<std::string>{"0000", "0001"}));
  EXPECT_EQ(h.read_strings("state"), (std::vector<std::string>{"finished", "absent"}));
  EXPECT_EQ(h.read_strings("pattern"), (std::vector<std::string>{"squares", ""}));
  EXPECT_EQ(h.read_double("axes/drive.Gamma"), (std::vector<double>{2.0, 3.0}));
  EXPECT_EQ(h.read_double("Gamma"), (std::vector<double>{2.0, 3.0}));
  EXPECT_EQ(h.read_int64("cycles"), (std::vector<std::int64_t>{30, 30}));
  EXPECT_EQ(h.attr_string("/", "axes"), "drive.Gamma\ndrive.fstar");
  EXPECT_EQ(h.attr_string("amplitude", "unit"), "sigma");
  OSC_REQUIRE_DEPENDENCY(osc::test::python_can_import("h5py"),
                         "/usr/bin/python3 cannot import h5py (apt-get install python3-h5py)");
  EXPECT_PYTHON_OK(osc::test::run_python(dir_, "import sys, h5py\n", file("summary.h5"), R"(
with h5py.File(sys.argv[1], "r") as f:
    assert [s.decode() for s in f["pattern"][()]] == ["squares", ""], f["pattern"][()]
    assert list(f["axes/drive.Gamma"][()]) == [2.0, 3.0]
    assert f["wall_s"][0] == 12.5
)"));
}

}  // namespace
