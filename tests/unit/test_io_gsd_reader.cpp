// Tests of osc::io::GsdReader: frames written by GsdWriter read back in lab coordinates
// (positions to float precision), the log values exactly, and clear errors for damaged files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include "core/snapshot.hpp"
#include "io/gsd.hpp"
#include "io/gsd_reader.hpp"

#include "unit/test_support.hpp"

namespace fs = std::filesystem;
using osc::Snapshot;
using osc::Vec3;
using osc::io::GsdReader;
using osc::io::GsdWriter;

namespace {

// A deterministic snapshot for frame k: grains spread over the box, some on its edges.
Snapshot make_snapshot(int k, int n = 40, double Lx = 20.0, double Ly = 10.0, double d = 1.0,
                       double K = 0.4) {
  Snapshot s;
  s.time = 0.25 * k + 0.125;
  s.cycle = 2 * k;
  s.phase = 0.5 + 0.1 * k;
  s.amplitude = 0.8;
  s.frequency = 1.5;
  s.plate_z = s.amplitude * std::sin(s.phase);
  s.plate_v = 2 * M_PI * s.frequency * s.amplitude * std::cos(s.phase);
  s.Lx = Lx;
  s.Ly = Ly;
  s.diameter = d;
  s.K = K;
  for (int i = 0; i < n; ++i) {
    const double x = std::fmod(0.37 + 1.713 * i + 0.01 * k, Lx);
    const double y = std::fmod(0.11 + 0.917 * i * i, Ly);
    s.r.push_back({x, y, 0.5 + 0.25 * i + 0.1 * k - 0.3 * (i % 3)});
    s.v.push_back({0.1 * i - 1.0, -0.2 * i, 0.3 + k});
    s.w.push_back({0.5 * i, 1.0 - 0.03 * i, -0.25 * i * k});
  }
  // Grains on the box edges: x = 0, just inside Lx, y just inside Ly, z below the plate.
  if (n < 3) return s;
  s.r[0] = {0.0, 0.0, -0.2};
  s.r[1] = {std::nextafter(Lx, 0.0), std::nextafter(Ly, 0.0), 3.0};
  s.r[2] = {Lx - 1e-9, 0.5 * Ly, 1.0};
  return s;
}

class GsdReaderTest : public osc::test::ScratchDirTest {};

// Float precision of a value stored as float(v - shift) and shifted back: half an ulp.
double float_tol(double v, double shift) { return std::abs(v - shift) * 0x1p-24 + 1e-12; }

// Periodic distance in [0, L/2].
double periodic_diff(double a, double b, double L) {
  double d = std::abs(a - b);
  return std::min(d, L - d);
}

void expect_frame(const Snapshot& got, const Snapshot& want, const char* where) {
  SCOPED_TRACE(where);
  EXPECT_EQ(got.time, want.time);
  EXPECT_EQ(got.cycle, want.cycle);
  EXPECT_EQ(got.phase, want.phase);
  EXPECT_EQ(got.plate_z, want.plate_z);
  EXPECT_EQ(got.plate_v, want.plate_v);
  EXPECT_EQ(got.amplitude, want.amplitude);
  EXPECT_EQ(got.frequency, want.frequency);
  EXPECT_EQ(static_cast<float>(got.Lx), static_cast<float>(want.Lx));
  EXPECT_EQ(static_cast<float>(got.Ly), static_cast<float>(want.Ly));
  EXPECT_NEAR(got.diameter, want.diameter, 1e-7 * want.diameter);
  EXPECT_NEAR(got.K, want.K, 1e-6 * want.K);
  ASSERT_EQ(got.r.size(), want.r.size());
  ASSERT_EQ(got.v.size(), want.r.size());
  ASSERT_EQ(got.w.size(), want.r.size());
  for (std::size_t i = 0; i < want.r.size(); ++i) {
    SCOPED_TRACE("grain " + std::to_string(i));
    // Lab frame: inside the box, equal to float precision (periodically: a grain a hair below
    // Lx may come back at 0).
    EXPECT_GE(got.r[i].x, 0.0);
    EXPECT_LT(got.r[i].x, got.Lx);
    EXPECT_GE(got.r[i].y, 0.0);
    EXPECT_LT(got.r[i].y, got.Ly);
    EXPECT_LE(periodic_diff(got.r[i].x, want.r[i].x, want.Lx), float_tol(want.r[i].x, 0.5 * want.Lx) + 1e-12);
    EXPECT_LE(periodic_diff(got.r[i].y, want.r[i].y, want.Ly), float_tol(want.r[i].y, 0.5 * want.Ly));
    EXPECT_NEAR(got.r[i].z, want.r[i].z, 1e-6 * std::max(1.0, std::abs(want.r[i].z)));
    EXPECT_NEAR(got.v[i].x, want.v[i].x, 1e-6 * std::max(1.0, std::abs(want.v[i].x)));
    EXPECT_NEAR(got.v[i].y, want.v[i].y, 1e-6 * std::max(1.0, std::abs(want.v[i].y)));
    EXPECT_NEAR(got.v[i].z, want.v[i].z, 1e-6 * std::max(1.0, std::abs(want.v[i].z)));
    EXPECT_NEAR(got.w[i].x, want.w[i].x, 1e-6 * std::max(1.0, std::abs(want.w[i].x)));
    EXPECT_NEAR(got.w[i].y, want.w[i].y, 1e-6 * std::max(1.0, std::abs(want.w[i].y)));
    EXPECT_NEAR(got.w[i].z, want.w[i].z, 1e-6 * std::max(1.0, std::abs(want.w[i].z)));
  }
}

void expect_error_mentions(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no exception thrown";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "message: " << msg;
  }
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
void spit(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

TEST_F(GsdReaderTest, RoundTripsFramesInLabCoordinates) {
  const std::string path = file("t.gsd");
  std::vector<Snapshot> frames;
  {
    auto w = GsdWriter::create(path);
    for (int k = 0; k < 4; ++k) {
      frames.push_back(make_snapshot(k));
      w.write_frame(frames.back(), static_cast<std::uint64_t>(frames.back().cycle));
    }
  }
  GsdReader r(path);
  EXPECT_EQ(r.frames(), 4u);
  EXPECT_EQ(r.application(), "oscillon");
  EXPECT_EQ(r.schema(), "hoomd");
  EXPECT_EQ(r.gsd_version(), (2u << 16) | 0u);
  EXPECT_TRUE(r.has_chunk(2, "log/z_offset"));
  EXPECT_FALSE(r.has_chunk(2, "particles/typeid"));
  for (std::uint64_t k = 0; k < r.frames(); ++k) {
    const Snapshot s = r.read(k);
    expect_frame(s, frames[k], ("frame " + std::to_string(k)).c_str());
    EXPECT_EQ(r.step(k), static_cast<std::uint64_t>(frames[k].cycle));
    EXPECT_EQ(s.Lx, 20.0);
    EXPECT_EQ(s.Ly, 10.0);
  }
  // The grain written at x = 0 is back at 0; the ones a hair below Lx are inside the box.
  const Snapshot s0 = r.read(0);
  EXPECT_EQ(s0.r[0].x, 0.0);
  EXPECT_EQ(s0.r[0].y, 0.0);
  EXPECT_NEAR(s0.r[0].z, -0.2, 1e-7);
}

TEST_F(GsdReaderTest, RecoversDiameterAndKAndSpins) {
  const std::string path = file("k.gsd");
  const Snapshot want = make_snapshot(1, 25, 14.0, 14.0, 1.25, 0.35);
  GsdWriter::create(path).write_frame(want, 7);
  GsdReader r(path);
  const Snapshot got = r.read(0);
  expect_frame(got, want, "d = 1.25, K = 0.35");
  EXPECT_NEAR(got.K, 0.35, 1e-7);
  EXPECT_NEAR(got.diameter, 1.25, 0.0);
  EXPECT_EQ(r.step(0), 7u);
}

TEST_F(GsdReaderTest, ExactBoxUndoesTheCentringWithTheExactLengths) {
  const std::string path = file("box.gsd");
  const double Lx = 14.1, Ly = 9.7;  // not representable in float
  const Snapshot want = make_snapshot(0, 30, Lx, Ly);
  GsdWriter::create(path).write_frame(want, 0);
  GsdReader r(path);
  EXPECT_NE(r.read(0).Lx, Lx);  // the float box
  r.set_exact_box(Lx, Ly);
  const Snapshot got = r.read(0);
  EXPECT_EQ(got.Lx, Lx);
  EXPECT_EQ(got.Ly, Ly);
  for (std::size_t i = 3; i < want.r.size(); ++i) {
    EXPECT_LE(std::abs(got.r[i].x - want.r[i].x), float_tol(want.r[i].x, 0.5 * Lx)) << i;
    EXPECT_LE(std::abs(got.r[i].y - want.r[i].y), float_tol(want.r[i].y, 0.5 * Ly)) << i;
  }
  r.set_exact_box(14.2, Ly);
  expect_error_mentions([&] { (void)r.read(0); }, {path, "frame 0", "box"});
}

TEST_F(GsdReaderTest, EmptyFramesAndFramesAfterTheIndexMoved) {
  const std::string path = file("many.gsd");
  const int n_frames = 60;  // 18 chunks per frame: the 512-entry index is moved twice
  {
    auto w = GsdWriter::create(path);
    w.write_frame(make_snapshot(0, 0), 0);
  }
  {
    auto w = GsdWriter::open_append(path);
    for (int k = 1; k < n_frames; ++k) w.write_frame(make_snapshot(k, 5), static_cast<std::uint64_t>(k));
  }
  GsdReader r(path);
  ASSERT_EQ(r.frames(), static_cast<std::uint64_t>(n_frames));
  const Snapshot e = r.read(0);
  EXPECT_TRUE(e.r.empty());
  EXPECT_EQ(e.time, make_snapshot(0).time);
  for (int k = 1; k < n_frames; ++k) {
    expect_frame(r.read(static_cast<std::uint64_t>(k)), make_snapshot(k, 5), ("frame " + std::to_string(k)).c_str());
  }
  expect_error_mentions([&] { (void)r.read(n_frames); }, {path, "frame 60", "has 60"});
}

TEST_F(GsdReaderTest, MovesAndEmptyFilesAreFine) {
  const std::string path = file("empty.gsd");
  GsdWriter::create(path);
  GsdReader a(path);
  EXPECT_EQ(a.frames(), 0u);
  GsdReader b = std::move(a);
  EXPECT_EQ(b.frames(), 0u);
  EXPECT_EQ(b.path(), path);
}

TEST_F(GsdReaderTest, ClearErrorsNamingTheFile) {
  // Missing file.
  const std::string missing = file("nope.gsd");
  expect_error_mentions([&] { GsdReader r(missing); }, {missing, "cannot open"});
  // Not a GSD file.
  const std::string text = file("text.gsd");
  spit(text, std::string(300, 'x'));
  expect_error_mentions([&] { GsdReader r(text); }, {text, "not a GSD file"});
  const std::string tiny = file("tiny.gsd");
  spit(tiny, "abc");
  expect_error_mentions([&] { GsdReader r(tiny); }, {tiny, "header"});

  // A good file, then damaged copies.
  const std::string good = file("good.gsd");
  {
    auto w = GsdWriter::create(good);
    for (int k = 0; k < 3; ++k) w.write_frame(make_snapshot(k), static_cast<std::uint64_t>(k));
  }
  const std::string bytes = slurp(good);

  // Truncated in the middle of the last frame's data: the index points past the end.
  const std::string cut = file("cut.gsd");
  spit(cut, bytes.substr(0, bytes.size() - 200));
  expect_error_mentions([&] { GsdReader r(cut); }, {cut, "outside the file"});

  // A log chunk renamed in the namelist: every frame lacks log/time.
  const std::string renamed = file("renamed.gsd");
  std::string b = bytes;
  const auto at = b.find("log/time");
  ASSERT_NE(at, std::string::npos);
  b[at + 5] = 'X';
  spit(renamed, b);
  GsdReader r(renamed);
  EXPECT_EQ(r.frames(), 3u);
  expect_error_mentions([&] { (void)r.read(1); }, {renamed, "frame 1", "log/time"});

  // Unknown schema.
  const std::string schema = file("schema.gsd");
  b = bytes;
  std::memcpy(&b[112], "other", 6);
  spit(schema, b);
  expect_error_mentions([&] { GsdReader q(schema); }, {schema, "hoomd"});

  // An index entry of unknown type.
  const std::string badtype = file("badtype.gsd");
  b = bytes;
  std::uint64_t index_location = 0;
  std::memcpy(&index_location, &b[8], 8);
  b[index_location + 32 * 2 + 30] = 77;
  spit(badtype, b);
  expect_error_mentions([&] { GsdReader q(badtype); }, {badtype, "index entry 2", "unknown type"});
}
