// Checkpoints (io/checkpoint.*): format 2 round trip, the CRC-32 that refuses any damaged byte,
// the refusal of another format version and of foreign data, and validate_checkpoint, which
// refuses a state that is not one of the run's (reference: docs/outputs.md "checkpoint.bin").
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"
#include "io/checksum.hpp"
#include "io/run_file.hpp"
#include "sim/initial.hpp"
#include "sim/setup.hpp"
#include "test_support.hpp"

namespace osc {
namespace {

class CheckpointTest : public test::ScratchDirTest {
 protected:
  // A small run (200 grains, 10 x 10, two stages) and a checkpoint at cycle 3 of stage 2.
  void SetUp() override {
    ScratchDirTest::SetUp();
    toml_ = "[system]\nN = 200\nLx = 10\nLy = 10\n[[stage]]\nname = \"a\"\ncycles = 5\n"
            "[[stage]]\nname = \"b\"\ncycles = 6\n[stage.drive]\nGamma = 2.5\n";
    config_ = io::parse_run_file(toml_);
    const auto [A, f] = sim::amplitude_frequency(config_.stages[1].params.drive, sim::layer_depth(config_.system),
                                                 config_.system.gravity);
    const sim::Geometry geo = sim::geometry_of(config_.system);
    sim::Engine engine(geo, sim::materials_of(config_.stages[1].params), physics::Drive(A, f),
                       sim::random_initial_state(geo, config_.system.N, 7, 1.0, A));
    ck_ = io::capture(engine, sim::RunPosition{1, 3, 8}, toml_);
    ck_.observers["series"] = std::string("\x01\x02\x03", 3);
    path_ = file("checkpoint.bin");
    io::write_checkpoint(path_, ck_);
    bytes_ = io::read_file(path_);
  }
  std::string refusal(const std::string& bytes) {
    const std::string p = file("damaged.bin");
    std::ofstream(p, std::ios::binary) << bytes;
    try {
      (void)io::read_checkpoint(p);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
  std::string invalid(const io::Checkpoint& c) {
    try {
      io::validate_checkpoint(c, config_, "ck");
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
  std::string toml_;
  RunConfig config_;
  io::Checkpoint ck_;
  std::string path_, bytes_;
};

TEST_F(CheckpointTest, RoundTripIsExact) {
  const io::Checkpoint back = io::read_checkpoint(path_);
  EXPECT_EQ(back.config_toml, ck_.config_toml);
  EXPECT_EQ(back.position.stage, 1);
  EXPECT_EQ(back.position.stage_cycle, 3);
  EXPECT_EQ(back.position.cycle, 8);
  EXPECT_EQ(back.time, ck_.time);
  EXPECT_EQ(back.A, ck_.A);
  EXPECT_EQ(back.f, ck_.f);
  ASSERT_EQ(back.state.r.size(), ck_.state.r.size());
  for (std::size_t i = 0; i < ck_.state.r.size(); ++i) {
    EXPECT_EQ(back.state.r[i].z, ck_.state.r[i].z);
    EXPECT_EQ(back.state.v[i].x, ck_.state.v[i].x);
  }
  EXPECT_EQ(back.observers.at("series"), ck_.observers.at("series"));
  io::write_checkpoint(file("again.bin"), back);  // and written again, the same bytes
  EXPECT_EQ(io::read_file(file("again.bin")), bytes_);
  EXPECT_EQ(invalid(back), "");  // a sound state of the run
}

TEST_F(CheckpointTest, FormatVersionAndChecksumAreInTheFile) {
  ASSERT_EQ(bytes_.substr(0, 8), "OSCCKPT2");
  std::uint32_t stored = 0;
  std::memcpy(&stored, bytes_.data() + bytes_.size() - 4, 4);
  EXPECT_EQ(stored, io::crc32(std::string_view(bytes_).substr(0, bytes_.size() - 4)));
  EXPECT_EQ(io::crc32("123456789"), 0xCBF43926u);  // the CRC-32 check value
}

TEST_F(CheckpointTest, OlderFormatIsRefusedWithAClearMessage) {
  std::string old = bytes_;
  old[7] = '1';
  const std::string e = refusal(old);
  EXPECT_NE(e.find("format 1"), std::string::npos) << e;
  EXPECT_NE(e.find("reads format 2"), std::string::npos) << e;
}

TEST_F(CheckpointTest, ForeignDataIsRefused) {
  EXPECT_NE(refusal("").find("not an oscillon checkpoint"), std::string::npos);
  EXPECT_NE(refusal("[system]\nN = 3\n").find("not an oscillon checkpoint"), std::string::npos);
  EXPECT_NE(refusal(std::string(bytes_.size(), '\0')).find("not an oscillon checkpoint"), std::string::npos);
  EXPECT_NE(refusal("OSCCKPT2").find("truncated"), std::string::npos);
}

// Every byte matters: a bit flipped anywhere (magic aside, which reads as foreign data), a
// truncation at any length, zeros over a section: all refused, never read as a state.
TEST_F(CheckpointTest, AnyDamageIsRefused) {
  for (std::size_t at = 8; at < bytes_.size(); at += 1 + at / 64) {
    for (int bit : {0, 7}) {
      std::string b = bytes_;
      b[at] = static_cast<char>(b[at] ^ (1 << bit));
      EXPECT_NE(refusal(b), "") << "bit " << bit << " of byte " << at;
    }
  }
  for (std::size_t n = 0; n < bytes_.size(); n += 1 + n / 16)
    EXPECT_NE(refusal(bytes_.substr(0, n)), "") << "truncated to " << n;
  std::string zeros = bytes_;
  std::memset(zeros.data() + 100, 0, 2000);
  EXPECT_NE(refusal(zeros).find("CRC-32"), std::string::npos);
  EXPECT_NE(refusal(bytes_ + "x").find("CRC-32"), std::string::npos);
}

TEST_F(CheckpointTest, StatesThatAreNotTheRunsAreRefused) {
  const auto refused_with = [&](io::Checkpoint c, const std::string& text) {
    const std::string e = invalid(c);
    EXPECT_NE(e.find(text), std::string::npos) << "expected '" << text << "' in: " << e;
  };
  io::Checkpoint c = ck_;
  c.position.stage = 0;  // a flipped stage index: cycle 8 is not cycle 3 of stage 1
  refused_with(c, "is not cycle 3 of stage 1");
  c = ck_;
  c.position.stage = 7;
  refused_with(c, "stage index 7");
  c = ck_;
  c.position.stage_cycle = 9;
  refused_with(c, "which has 6 cycles");
  c = ck_;
  c.state.r.pop_back();
  c.state.v.pop_back();
  c.state.w.pop_back();
  refused_with(c, "199 grains");
  c = ck_;
  c.A *= 1.5;
  refused_with(c, "is not that of stage 2");
  c = ck_;
  c.state.r[5].z = -50.0;
  refused_with(c, "grain 5 at (");
  refused_with(c, "below the plate");
  c = ck_;
  c.state.r[5] = c.state.r[6];
  refused_with(c, "overlap by 1 diameters");
  c = ck_;
  c.state.r[3].x = 10.5;
  refused_with(c, "outside the box");
  c = ck_;
  c.state.v[4].y = std::nan("");
  refused_with(c, "not finite");
}

}  // namespace
}  // namespace osc
