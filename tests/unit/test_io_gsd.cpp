// Tests of osc::io::GsdWriter.
//
// References:
// * the real reader: python3-gsd 2.7 (gsd.hoomd.open on the C file layer gsd.fl, and the
//   pure-Python gsd.pygsd reader) run as /usr/bin/python3 through popen; those checks are
//   skipped only if /usr/bin/python3 cannot import gsd;
// * the GSD file layer specification v2.0 (header / index / namelist layout), through the small
//   independent RawGsd reader below, which runs always.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/snapshot.hpp"
#include "io/gsd.hpp"

#include "unit/test_support.hpp"

namespace fs = std::filesystem;
using osc::Snapshot;
using osc::Vec3;
using osc::io::GsdWriter;

namespace {

// --- test data ---------------------------------------------------------------------------------

constexpr double kLx = 20.0, kLy = 10.0;

// A deterministic snapshot for frame k with n grains inside [0,Lx) x [0,Ly).
Snapshot make_snapshot(int k, int n = 5) {
  Snapshot s;
  s.time = 0.25 * k + 0.125;
  s.cycle = 10 + k;
  s.phase = 0.5 + 0.1 * k;
  s.amplitude = 0.8;
  s.frequency = 1.5;
  s.plate_z = s.amplitude * std::sin(s.phase);
  s.plate_v = 2 * M_PI * s.frequency * s.amplitude * std::cos(s.phase);
  s.Lx = kLx;
  s.Ly = kLy;
  s.diameter = 1.0;
  s.K = 0.4;
  for (int i = 0; i < n; ++i) {
    s.r.push_back({1.0 + 3.5 * i + 0.01 * k, 0.5 + 1.7 * i, 0.5 + 0.25 * i + 0.1 * k});
    s.v.push_back({0.1 * i, -0.2 * i, 0.3 + k});
    s.w.push_back({0.5 * i, 1.0, -0.25 * i * k});
  }
  return s;
}

// --- scratch directory ---------------------------------------------------------------------------

class GsdTest : public osc::test::ScratchDirTest {};

// --- python3-gsd -------------------------------------------------------------------------------

bool python_has_gsd() {
  static const bool ok = osc::test::python_can_import("gsd.hoomd, gsd.pygsd, numpy");
  return ok;
}

// Runs `body` (Python; `path` is the GSD file, `np`, `gsd` are imported, `read(path)` opens it
// with gsd.hoomd in mode 'rb' and `read_py(path)` with the pure-Python pygsd reader).
osc::test::PyResult run_python(const fs::path& dir, const std::string& gsd_path, const std::string& body) {
  return osc::test::run_python(dir,
                               "import sys\n"
                               "import numpy as np\n"
                               "import gsd, gsd.hoomd, gsd.pygsd\n"
                               "path = sys.argv[1]\n"
                               "def read(p):\n"
                               "    return gsd.hoomd.open(p, 'rb')\n"
                               "def read_py(p):\n"
                               "    return gsd.hoomd.HOOMDTrajectory(gsd.pygsd.GSDFile(open(p, 'rb')))\n",
                               gsd_path, body);
}

std::string py_list(const std::vector<double>& v) {
  std::ostringstream o;
  o.precision(17);
  o << "[";
  for (std::size_t i = 0; i < v.size(); ++i) o << (i ? "," : "") << v[i];
  o << "]";
  return o.str();
}

// Python statements checking frame `idx` of trajectory `t` against snapshot s and step.
std::string py_check_frame(const std::string& t, int idx, const Snapshot& s, std::uint64_t step) {
  std::vector<double> lab, vel, angmom, spin;
  const double I = s.K * s.diameter * s.diameter / 4.0;
  for (std::size_t i = 0; i < s.r.size(); ++i) {
    lab.insert(lab.end(), {s.r[i].x, s.r[i].y, s.r[i].z});
    vel.insert(vel.end(), {s.v[i].x, s.v[i].y, s.v[i].z});
    angmom.insert(angmom.end(), {0.0, 2 * I * s.w[i].x, 2 * I * s.w[i].y, 2 * I * s.w[i].z});
  }
  std::ostringstream o;
  o.precision(17);
  const std::string f = "f" + std::to_string(idx);
  o << f << " = " << t << "[" << idx << "]\n"
    << "assert " << f << ".configuration.step == " << step << ", " << f << ".configuration.step\n"
    << "assert " << f << ".configuration.dimensions == 3\n"
    << "box = np.asarray(" << f << ".configuration.box)\n"
    << "assert box.dtype == np.float32, box.dtype\n"
    << "np.testing.assert_allclose(box[:2], [" << s.Lx << ", " << s.Ly << "])\n"
    << "assert np.all(box[3:] == 0), box\n"
    << "assert box[2] >= 10 and box[2] % 10 == 0, box\n"
    << "assert " << f << ".particles.N == " << s.r.size() << "\n"
    // Documented convention: x_gsd = x - Lx/2, y_gsd = y - Ly/2, z_gsd = z - log/z_offset.
    << "zoff = float(" << f << ".log['z_offset'][0])\n"
    << "assert zoff == 0.0, zoff\n"
    << "lab = np.array(" << py_list(lab) << ").reshape(-1, 3)\n"
    << "pos = np.asarray(" << f << ".particles.position, dtype=np.float64)\n"
    << "np.testing.assert_allclose(pos, lab - [box[0] / 2, box[1] / 2, zoff], atol=2e-6)\n"
    << "assert np.all(np.abs(pos) < box[:3] / 2), (pos, box)\n"
    << "np.testing.assert_allclose(" << f << ".particles.velocity, np.array(" << py_list(vel)
    << ").reshape(-1, 3), atol=2e-6)\n"
    << "np.testing.assert_allclose(" << f << ".particles.angmom, np.array(" << py_list(angmom)
    << ").reshape(-1, 4), atol=2e-6)\n"
    << "np.testing.assert_allclose(" << f << ".particles.moment_inertia, " << I << ", rtol=1e-6)\n"
    << "np.testing.assert_allclose(" << f << ".particles.diameter, " << s.diameter << ")\n"
    << "np.testing.assert_array_equal(" << f << ".particles.orientation, [[1, 0, 0, 0]] * "
    << s.r.size() << ")\n";
  const std::pair<const char*, double> logs[] = {
      {"time", s.time},       {"cycle", double(s.cycle)},   {"phase", s.phase},
      {"plate_z", s.plate_z}, {"plate_v", s.plate_v},       {"amplitude", s.amplitude},
      {"frequency", s.frequency}};
  for (const auto& [name, value] : logs) {
    o << "assert " << f << ".log['" << name << "'].dtype == np.float64\n"
      << "assert " << f << ".log['" << name << "'][0] == " << value << ", " << f << ".log['"
      << name << "']\n";
  }
  return o.str();
}

// --- an independent minimal reader of the GSD 2.0 file layer (from the specification) ----------

struct RawGsd {
  struct Entry {
    std::uint64_t frame, N;
    std::int64_t location;
    std::uint32_t M;
    std::uint16_t id;
    std::uint8_t type, flags;
  };
  std::vector<unsigned char> bytes;
  std::uint64_t magic = 0, index_location = 0, index_allocated = 0, namelist_location = 0,
                namelist_allocated = 0;
  std::uint32_t schema_version = 0, gsd_version = 0;
  std::string application, schema;
  std::vector<std::string> names;
  std::vector<Entry> index;  // up to the first entry with location 0

  template <class T>
  T at(std::uint64_t off) const {
    T v;
    std::memcpy(&v, bytes.data() + off, sizeof v);
    return v;
  }

  static RawGsd load(const std::string& path) {
    RawGsd g;
    std::ifstream in(path, std::ios::binary);
    g.bytes.assign(std::istreambuf_iterator<char>(in), {});
    if (g.bytes.size() < 256) throw std::runtime_error("short file");
    g.magic = g.at<std::uint64_t>(0);
    g.index_location = g.at<std::uint64_t>(8);
    g.index_allocated = g.at<std::uint64_t>(16);
    g.namelist_location = g.at<std::uint64_t>(24);
    g.namelist_allocated = g.at<std::uint64_t>(32);
    g.schema_version = g.at<std::uint32_t>(40);
    g.gsd_version = g.at<std::uint32_t>(44);
    g.application = reinterpret_cast<const char*>(g.bytes.data() + 48);
    g.schema = reinterpret_cast<const char*>(g.bytes.data() + 112);
    // v2.0 namelist: 0-terminated names, first empty name ends the list.
    const std::uint64_t nl_end = g.namelist_location + 64 * g.namelist_allocated;
    if (nl_end > g.bytes.size()) throw std::runtime_error("namelist outside file");
    for (std::uint64_t p = g.namelist_location; p < nl_end && g.bytes[p] != 0;) {
      std::string name(reinterpret_cast<const char*>(g.bytes.data() + p));
      p += name.size() + 1;
      g.names.push_back(name);
    }
    if (g.index_location + 32 * g.index_allocated > g.bytes.size()) {
      throw std::runtime_error("index outside file");
    }
    for (std::uint64_t i = 0; i < g.index_allocated; ++i) {
      const std::uint64_t o = g.index_location + 32 * i;
      Entry e{g.at<std::uint64_t>(o), g.at<std::uint64_t>(o + 8), g.at<std::int64_t>(o + 16),
              g.at<std::uint32_t>(o + 24), g.at<std::uint16_t>(o + 28), g.bytes[o + 30],
              g.bytes[o + 31]};
      if (e.location == 0) break;
      g.index.push_back(e);
    }
    return g;
  }
  std::uint64_t frames() const { return index.empty() ? 0 : index.back().frame + 1; }
  std::uint64_t entry_offset(std::size_t i) const { return index_location + 32 * i; }
  const Entry* find(std::uint64_t frame, const std::string& name) const {
    for (const auto& e : index) {
      if (e.frame == frame && names.at(e.id) == name) return &e;
    }
    return nullptr;
  }
  template <class T>
  std::vector<T> data(const Entry& e) const {
    std::vector<T> v(e.N * e.M);
    std::memcpy(v.data(), bytes.data() + e.location, v.size() * sizeof(T));
    return v;
  }
};

std::uint64_t size_of(const std::string& path) { return fs::file_size(path); }

// Spec-level structure checks every file we write must pass.
void expect_valid_structure(const RawGsd& g, std::uint64_t frames) {
  EXPECT_EQ(g.magic, 0x65DF65DF65DF65DFULL);
  EXPECT_EQ(g.gsd_version, (2u << 16) | 0u);
  EXPECT_EQ(g.schema_version, (1u << 16) | 4u);
  EXPECT_EQ(g.application, "oscillon");
  EXPECT_EQ(g.schema, "hoomd");
  EXPECT_EQ(g.bytes[g.namelist_location + 64 * g.namelist_allocated - 1], 0);
  EXPECT_EQ(g.frames(), frames);
  for (std::size_t i = 0; i < g.index.size(); ++i) {
    const auto& e = g.index[i];
    EXPECT_EQ(e.flags, 0);
    EXPECT_LT(e.id, g.names.size());
    EXPECT_GT(e.M, 0u);
    if (i > 0) {  // sorted by (frame, id), frames consecutive
      const auto& p = g.index[i - 1];
      EXPECT_TRUE((e.frame == p.frame && e.id > p.id) || e.frame == p.frame + 1) << i;
    }
  }
  // Everything after the used entries is zero.
  const std::uint64_t tail_end = g.entry_offset(g.index_allocated);
  for (std::uint64_t o = g.entry_offset(g.index.size()); o < tail_end; ++o) {
    ASSERT_EQ(g.bytes[o], 0) << "index tail not zero at " << o;
  }
}

}  // namespace

// Spec (RawGsd) + python-gsd: 3 frames with known content; frame 2 checked field by field.
TEST_F(GsdTest, ThreeFramesMatchSpecAndGsdHoomd) {
  const std::string path = file("three.gsd");
  {
    GsdWriter w = GsdWriter::create(path);
    for (int k = 0; k < 3; ++k) w.write_frame(make_snapshot(k), 100u * k);
    EXPECT_EQ(w.frames(), 3u);
  }

  const RawGsd g = RawGsd::load(path);
  expect_valid_structure(g, 3);
  const Snapshot s2 = make_snapshot(2);
  const auto* pos = g.find(2, "particles/position");
  ASSERT_NE(pos, nullptr);
  EXPECT_EQ(pos->type, 9);  // float
  EXPECT_EQ(pos->N, 5u);
  EXPECT_EQ(pos->M, 3u);
  const auto p = g.data<float>(*pos);
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(p[3 * i + 0], s2.r[i].x - kLx / 2, 1e-5);
    EXPECT_NEAR(p[3 * i + 1], s2.r[i].y - kLy / 2, 1e-5);
    EXPECT_NEAR(p[3 * i + 2], s2.r[i].z, 1e-5);  // z_offset = 0: absolute lab height
  }
  const auto box = g.data<float>(*g.find(2, "configuration/box"));
  ASSERT_EQ(box.size(), 6u);
  EXPECT_EQ(box[0], float(kLx));
  EXPECT_EQ(box[1], float(kLy));
  EXPECT_EQ(box[2], 10.0f);  // max(10, 2 (max|z| + d), 2 (A + d)) rounded up to 10
  EXPECT_EQ(g.data<double>(*g.find(2, "log/time"))[0], s2.time);
  EXPECT_EQ(g.find(2, "configuration/step")->type, 4);  // uint64
  EXPECT_EQ(g.data<std::uint64_t>(*g.find(2, "configuration/step"))[0], 200u);
  EXPECT_EQ(g.data<std::uint32_t>(*g.find(2, "particles/N"))[0], 5u);

  OSC_REQUIRE_DEPENDENCY(python_has_gsd(), "/usr/bin/python3 cannot import gsd (apt-get install python3-gsd)");
  std::string body =
      "for t in (read(path), read_py(path)):\n"
      "    assert len(t) == 3, len(t)\n"
      "    assert [int(t[i].configuration.step) for i in range(3)] == [0, 100, 200]\n"
      "t = read(path)\n"
      "assert t.file.application == 'oscillon', t.file.application\n"
      "assert t.file.schema == 'hoomd' and tuple(t.file.schema_version) == (1, 4)\n"
      "assert tuple(t.file.gsd_version) == (2, 0), t.file.gsd_version\n";
  body += py_check_frame("t", 2, s2, 200);
  body += py_check_frame("t", 0, make_snapshot(0), 0);
  body += "tp = read_py(path)\n" + py_check_frame("tp", 2, s2, 200);
  EXPECT_PYTHON_OK(run_python(dir_, path, body));
}

// python-gsd: 2 frames, reopen with open_append, 2 more frames -> 4 readable frames.
TEST_F(GsdTest, OpenAppendContinuesFile) {
  const std::string path = file("append.gsd");
  {
    GsdWriter w = GsdWriter::create(path);
    w.write_frame(make_snapshot(0), 0);
    w.write_frame(make_snapshot(1), 100);
  }
  {
    GsdWriter w = GsdWriter::open_append(path);
    EXPECT_EQ(w.frames(), 2u);
    EXPECT_EQ(w.box_lz(), 10.0);
    w.write_frame(make_snapshot(2), 200);
    w.write_frame(make_snapshot(3), 300);
    EXPECT_EQ(w.frames(), 4u);
  }
  const RawGsd g = RawGsd::load(path);
  expect_valid_structure(g, 4);

  OSC_REQUIRE_DEPENDENCY(python_has_gsd(), "/usr/bin/python3 cannot import gsd (apt-get install python3-gsd)");
  std::string body =
      "t = read(path)\n"
      "assert len(t) == 4, len(t)\n"
      "assert [int(t[i].configuration.step) for i in range(4)] == [0, 100, 200, 300]\n";
  body += py_check_frame("t", 1, make_snapshot(1), 100);
  body += py_check_frame("t", 3, make_snapshot(3), 300);
  EXPECT_PYTHON_OK(run_python(dir_, path, body));
}

// Killed while writing frame 3's data: junk after the last complete frame. python-gsd still
// reads 3 frames; open_append truncates the junk and continues.
TEST_F(GsdTest, RecoversFromJunkAfterLastFrame) {
  const std::string path = file("junk.gsd");
  {
    GsdWriter w = GsdWriter::create(path);
    for (int k = 0; k < 3; ++k) w.write_frame(make_snapshot(k), 100u * k);
  }
  const std::uint64_t clean_size = size_of(path);
  {
    std::ofstream out(path, std::ios::binary | std::ios::app);
    const std::string junk(1000, '\xAB');  // a partially written data block
    out << junk;
  }
  ASSERT_EQ(size_of(path), clean_size + 1000);

  if (python_has_gsd()) {
    EXPECT_PYTHON_OK(run_python(dir_, path,
                                "assert len(read(path)) == 3\n"
                                "assert len(read_py(path)) == 3\n" +
                                    py_check_frame("read(path)", 2, make_snapshot(2), 200)));
  }
  {
    GsdWriter w = GsdWriter::open_append(path);
    EXPECT_EQ(w.frames(), 3u);
    EXPECT_EQ(size_of(path), clean_size);  // junk removed
    w.write_frame(make_snapshot(3), 300);
  }
  expect_valid_structure(RawGsd::load(path), 4);
  OSC_REQUIRE_DEPENDENCY(python_has_gsd(), "/usr/bin/python3 cannot import gsd (apt-get install python3-gsd)");
  EXPECT_PYTHON_OK(run_python(dir_, path,
                              "t = read(path)\nassert len(t) == 4, len(t)\n" +
                                  py_check_frame("t", 3, make_snapshot(3), 300) +
                                  py_check_frame("t", 2, make_snapshot(2), 200)));
}

// Killed while writing frame 3's index entries: only the first entries of the frame reached
// the index. open_append drops the incomplete frame and continues after frame 2.
TEST_F(GsdTest, RecoversFromPartlyWrittenIndex) {
  const std::string path = file("partial_index.gsd");
  {
    GsdWriter w = GsdWriter::create(path);
    for (int k = 0; k < 4; ++k) w.write_frame(make_snapshot(k), 100u * k);
  }
  {
    const RawGsd g = RawGsd::load(path);
    std::size_t first = 0;
    while (g.index[first].frame != 3) ++first;
    std::fstream io(path, std::ios::binary | std::ios::in | std::ios::out);
    const std::string zeros(32 * (g.index.size() - first - 5), '\0');
    io.seekp(static_cast<std::streamoff>(g.entry_offset(first + 5)));
    io.write(zeros.data(), static_cast<std::streamsize>(zeros.size()));
  }
  EXPECT_EQ(RawGsd::load(path).frames(), 4u);  // a frame 3 with only 5 chunks
  {
    GsdWriter w = GsdWriter::open_append(path);
    EXPECT_EQ(w.frames(), 3u);
    w.write_frame(make_snapshot(7), 700);
  }
  const RawGsd g = RawGsd::load(path);
  expect_valid_structure(g, 4);
  EXPECT_EQ(g.data<std::uint64_t>(*g.find(3, "configuration/step"))[0], 700u);
  OSC_REQUIRE_DEPENDENCY(python_has_gsd(), "/usr/bin/python3 cannot import gsd (apt-get install python3-gsd)");
  EXPECT_PYTHON_OK(run_python(dir_, path,
                              "t = read(path)\nassert len(t) == 4, len(t)\n" +
                                  py_check_frame("t", 3, make_snapshot(7), 700) +
                                  py_check_frame("t", 2, make_snapshot(2), 200)));
}

// File cut in the middle of frame 2's position data (e.g. an interrupted copy): the index
// refers past the end of the file. open_append recovers frames 0-1 and continues.
TEST_F(GsdTest, RecoversFromFileTruncatedInsideFrame) {
  const std::string path = file("truncated.gsd");
  {
    GsdWriter w = GsdWriter::create(path);
    for (int k = 0; k < 3; ++k) w.write_frame(make_snapshot(k), 100u * k);
  }
  {
    const RawGsd g = RawGsd::load(path);
    const auto* pos = g.find(2, "particles/position");
    ASSERT_NE(pos, nullptr);
    fs::resize_file(path, static_cast<std::uintmax_t>(pos->location + 10));
  }
  {
    GsdWriter w = GsdWriter::open_append(path);
    EXPECT_EQ(w.frames(), 2u);
    w.write_frame(make_snapshot(5), 500);
  }
  const RawGsd g = RawGsd::load(path);
  expect_valid_structure(g, 3);
  OSC_REQUIRE_DEPENDENCY(python_has_gsd(), "/usr/bin/python3 cannot import gsd (apt-get install python3-gsd)");
  EXPECT_PYTHON_OK(run_python(dir_, path,
                              "t = read(path)\nassert len(t) == 3, len(t)\n" +
                                  py_check_frame("t", 1, make_snapshot(1), 100) +
                                  py_check_frame("t", 2, make_snapshot(5), 500)));
}

// Spec: "when the index fills up, a new index block is allocated at the end of the file".
// 70 frames x 18 chunks overflow the initial 512-entry index twice; the file stays readable
// before and after reopening.
TEST_F(GsdTest, IndexGrowsAtEndOfFile) {
  const std::string path = file("many.gsd");
  constexpr int kFrames = 70;
  {
    GsdWriter w = GsdWriter::create(path);
    for (int k = 0; k < kFrames; ++k) w.write_frame(make_snapshot(k, 2), k);
  }
  RawGsd g = RawGsd::load(path);
  expect_valid_structure(g, kFrames);
  EXPECT_GT(g.index_allocated, GsdWriter::kInitialIndexEntries);
  EXPECT_GT(g.index_location, 256u);  // moved away from its preallocated place
  {
    GsdWriter w = GsdWriter::open_append(path);
    EXPECT_EQ(w.frames(), std::uint64_t(kFrames));
    w.write_frame(make_snapshot(kFrames, 2), kFrames);
  }
  g = RawGsd::load(path);
  expect_valid_structure(g, kFrames + 1);
  OSC_REQUIRE_DEPENDENCY(python_has_gsd(), "/usr/bin/python3 cannot import gsd (apt-get install python3-gsd)");
  EXPECT_PYTHON_OK(run_python(
      dir_, path,
      "t = read(path)\nassert len(t) == 71, len(t)\n"
      "assert [int(f.configuration.step) for f in t] == list(range(71))\n"
      "assert len(read_py(path)) == 71\n" +
          py_check_frame("t", 70, make_snapshot(70, 2), 70) +
          py_check_frame("t", 33, make_snapshot(33, 2), 33)));
}

// Box height rule (gsd.hpp): grows with the highest grain, never shrinks; z stays absolute.
TEST_F(GsdTest, BoxHeightGrowsAndPositionsStayAbsolute) {
  const std::string path = file("tall.gsd");
  Snapshot high = make_snapshot(0);
  high.r[2].z = 17.3;  // needs Lz >= 2 (17.3 + 1) = 36.6 -> 40
  {
    GsdWriter w = GsdWriter::create(path);
    w.write_frame(make_snapshot(0), 0);
    EXPECT_EQ(w.box_lz(), 10.0);
    w.write_frame(high, 1);
    EXPECT_EQ(w.box_lz(), 40.0);
    w.write_frame(make_snapshot(1), 2);
    EXPECT_EQ(w.box_lz(), 40.0);  // does not shrink
  }
  const RawGsd g = RawGsd::load(path);
  EXPECT_EQ(g.data<float>(*g.find(1, "configuration/box"))[2], 40.0f);
  EXPECT_EQ(g.data<float>(*g.find(2, "configuration/box"))[2], 40.0f);
  EXPECT_NEAR(g.data<float>(*g.find(1, "particles/position"))[3 * 2 + 2], 17.3, 1e-5);
  GsdWriter w = GsdWriter::open_append(path);
  EXPECT_EQ(w.box_lz(), 40.0);  // continued from the last frame
}

// hoomd schema: a frame with N = 0 has no per-particle chunks (GSD chunks need N >= 1).
TEST_F(GsdTest, EmptyFrameThenParticles) {
  const std::string path = file("empty.gsd");
  {
    GsdWriter w = GsdWriter::create(path);
    Snapshot empty = make_snapshot(0, 0);
    w.write_frame(empty, 0);
  }
  {
    GsdWriter w = GsdWriter::open_append(path);  // the N = 0 frame counts as complete
    EXPECT_EQ(w.frames(), 1u);
    w.write_frame(make_snapshot(1), 1);
  }
  const RawGsd g = RawGsd::load(path);
  expect_valid_structure(g, 2);
  EXPECT_EQ(g.find(0, "particles/position"), nullptr);
  OSC_REQUIRE_DEPENDENCY(python_has_gsd(), "/usr/bin/python3 cannot import gsd (apt-get install python3-gsd)");
  EXPECT_PYTHON_OK(run_python(dir_, path,
                              "t = read(path)\nassert len(t) == 2\n"
                              "assert t[0].particles.N == 0\n" +
                                  py_check_frame("t", 1, make_snapshot(1), 1)));
}

// A real killed job: a child process appends frames until it is SIGKILLed at a random moment
// (inside data, index or header writes). After every kill the file must pass the spec checks
// and python-gsd must read a consistent last frame; open_append in the next child resumes at
// exactly that frame count.
TEST_F(GsdTest, SurvivesSigkillDuringWrites) {
  const std::string path = file("killed.gsd");
  const bool py = python_has_gsd();
  std::srand(12345);
  std::uint64_t frames_seen = 0;
  for (int round = 0; round < 6; ++round) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {  // child: write forever
      try {
        GsdWriter w = round == 0 ? GsdWriter::create(path) : GsdWriter::open_append(path);
        if (w.frames() != frames_seen) ::_exit(3);
        Snapshot s = make_snapshot(0, 0);
        for (int i = 0; i < 3000; ++i) {
          s.r.push_back({std::fmod(0.37 * i, kLx), std::fmod(0.11 * i, kLy), 0.5 + 0.001 * i});
          s.v.push_back({1, 2, 3});
          s.w.push_back({0, 0, 1});
        }
        for (std::uint64_t k = w.frames();; ++k) {
          s.time = double(k);
          w.write_frame(s, k);
        }
      } catch (...) {
        ::_exit(2);
      }
    }
    ::usleep(static_cast<useconds_t>(20000 + std::rand() % 120000));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "child exited early with " << WEXITSTATUS(status);

    // Reference 1: the spec-level reader. A frame whose index was only partly written may be
    // visible here; open_append drops it.
    const RawGsd g = RawGsd::load(path);
    ASSERT_GE(g.frames(), frames_seen);
    {
      GsdWriter w = GsdWriter::open_append(path);
      EXPECT_TRUE(w.frames() == g.frames() || w.frames() + 1 == g.frames())
          << w.frames() << " vs " << g.frames();
      frames_seen = w.frames();
    }
    expect_valid_structure(RawGsd::load(path), frames_seen);
    // Reference 2: python-gsd on the recovered file.
    if (py && frames_seen > 0) {
      EXPECT_PYTHON_OK(run_python(
          dir_, path,
          "t = read(path)\nn = len(t)\nassert n == " + std::to_string(frames_seen) +
              ", n\nf = t[n - 1]\nassert f.particles.N == 3000\n"
              "assert int(f.configuration.step) == n - 1 and f.log['time'][0] == n - 1\n"));
    }
  }
  EXPECT_GT(frames_seen, 0u);
}

TEST_F(GsdTest, RejectsBadInput) {
  const std::string path = file("bad.gsd");
  GsdWriter w = GsdWriter::create(path);
  Snapshot s = make_snapshot(0);
  s.v.pop_back();
  EXPECT_THROW(w.write_frame(s, 0), std::invalid_argument);
  Snapshot no_box = make_snapshot(0);
  no_box.Lx = 0.0;
  EXPECT_THROW(w.write_frame(no_box, 0), std::invalid_argument);
  EXPECT_EQ(w.frames(), 0u);

  const std::string text = file("not_gsd.gsd");
  std::ofstream(text) << std::string(300, 'x');
  EXPECT_THROW(GsdWriter::open_append(text), std::runtime_error);
  EXPECT_THROW(GsdWriter::open_append(file("missing.gsd")), std::runtime_error);
}

// A GSD file written by another application (python-gsd itself) is refused by open_append
// rather than "repaired".
TEST_F(GsdTest, RefusesFilesFromOtherWriters) {
  OSC_REQUIRE_DEPENDENCY(python_has_gsd(), "/usr/bin/python3 cannot import gsd (apt-get install python3-gsd)");
  const std::string path = file("foreign.gsd");
  EXPECT_PYTHON_OK(run_python(dir_, path,
                              "f = gsd.hoomd.open(path, 'wb')\n"
                              "s = gsd.hoomd.Snapshot()\n"
                              "s.particles.N = 1\n"
                              "f.append(s)\nf.close()\n"));
  EXPECT_THROW(GsdWriter::open_append(path), std::runtime_error);
}
