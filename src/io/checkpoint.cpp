#include "io/checkpoint.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>

#include "io/atomic_file.hpp"
#include "io/checksum.hpp"
#include "physics/drive.hpp"
#include "sim/setup.hpp"
#include "sim/state_check.hpp"

namespace osc::io {

namespace {
// Format 2: magic, payload, CRC-32 of magic and payload (little-endian uint32). Format 1 had no
// checksum.
constexpr char kMagic[8] = {'O', 'S', 'C', 'C', 'K', 'P', 'T', '2'};
constexpr std::size_t kMagicStem = 7;  // "OSCCKPT": the version is the last byte

class Writer {
 public:
  template <class T>
  void pod(const T& v) { bytes_.append(reinterpret_cast<const char*>(&v), sizeof(T)); }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    bytes_.append(s);
  }
  void vec3s(const std::vector<Vec3>& v) {
    pod<std::uint64_t>(v.size());
    for (const auto& x : v) { pod(x.x); pod(x.y); pod(x.z); }
  }
  void doubles(const std::vector<double>& v) {
    pod<std::uint64_t>(v.size());
    for (double x : v) pod(x);
  }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

class Reader {
 public:
  // Reads from `bytes` (not copied: they must outlive the reader).
  Reader(std::string_view bytes, std::string path) : b_(bytes), path_(std::move(path)) {}
  template <class T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, b_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    need(n);
    std::string s(b_.substr(at_, n));
    at_ += n;
    return s;
  }
  std::vector<Vec3> vec3s() {
    const auto n = pod<std::uint64_t>();
    if (n > (b_.size() - at_) / 24) need(b_.size() + 1);
    std::vector<Vec3> v(n);
    for (auto& x : v) { x.x = pod<double>(); x.y = pod<double>(); x.z = pod<double>(); }
    return v;
  }
  std::vector<double> doubles() {
    const auto n = pod<std::uint64_t>();
    if (n > (b_.size() - at_) / 8) need(b_.size() + 1);
    std::vector<double> v(n);
    for (auto& x : v) x = pod<double>();
    return v;
  }
  bool done() const { return at_ == b_.size(); }

 private:
  void need(std::size_t n) const {
    if (n > b_.size() - at_) throw std::runtime_error("checkpoint " + path_ + " is truncated");
  }
  std::string_view b_;
  std::string path_;
  std::size_t at_ = 0;
};
}  // namespace

Checkpoint capture(const sim::Engine& engine, const sim::RunPosition& pos, const std::string& config_toml) {
  Checkpoint c;
  c.config_toml = config_toml;
  c.position = pos;
  c.time = engine.time();
  c.A = engine.drive().amplitude();
  c.f = engine.drive().frequency();
  c.t_ref = engine.drive().t_ref();
  c.phase_ref = engine.drive().phase_ref();
  c.counters = engine.counters();
  c.state = engine.snapshot();
  c.last_collision = engine.last_collision();
  return c;
}

namespace {
// The engine from the checkpoint c whose state (at c.time) is s (taken: freed as it is copied).
sim::Engine engine_from(const Checkpoint& c, Snapshot&& s, const sim::Geometry& geometry,
                        const sim::Materials& materials) {
  s.time = c.time;
  sim::Engine e(geometry, materials, physics::Drive(c.A, c.f, c.t_ref, c.phase_ref), std::move(s));
  e.set_counters(c.counters);
  e.set_last_collision(c.last_collision);
  return e;
}
}  // namespace

sim::Engine restore_engine(const Checkpoint& c, const sim::Geometry& geometry, const sim::Materials& materials) {
  return engine_from(c, Snapshot(c.state), geometry, materials);
}

sim::Engine restore_engine(Checkpoint&& c, const sim::Geometry& geometry, const sim::Materials& materials) {
  return engine_from(c, std::move(c.state), geometry, materials);
}

void write_checkpoint(const std::string& path, const Checkpoint& c) {
  Writer w;
  w.bytes().append(kMagic, sizeof(kMagic));
  w.str(c.config_toml);
  w.pod(c.position.stage);
  w.pod(c.position.stage_cycle);
  w.pod(c.position.cycle);
  for (double x : {c.time, c.A, c.f, c.t_ref, c.phase_ref}) w.pod(x);
  const auto& k = c.counters;
  for (std::uint64_t x : {k.pair, k.plate, k.lid, k.sidewall, k.crossings, k.stale}) w.pod(x);
  for (double x : {k.injected, k.dissipated, k.virial}) w.pod(x);
  w.vec3s(c.state.r);
  w.vec3s(c.state.v);
  w.vec3s(c.state.w);
  w.doubles(c.last_collision);
  w.pod<std::uint64_t>(c.observers.size());
  for (const auto& [name, state] : c.observers) {
    w.str(name);
    w.str(state);
  }
  w.pod(crc32(w.bytes()));
  atomic_write_file(path, w.bytes());
}

Checkpoint read_checkpoint(const std::string& path) {
  if (!std::filesystem::exists(path)) throw std::runtime_error("cannot open checkpoint " + path);
  const std::string bytes = read_file(path);
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, kMagicStem) != 0)
    throw std::runtime_error(path + " is not an oscillon checkpoint");
  if (bytes[kMagicStem] != kMagic[kMagicStem])
    throw std::runtime_error(fmt::format(
        "{} is a checkpoint of format {} (an older or newer oscillon); this oscillon reads format {}, with a "
        "checksum: the run cannot be resumed by this version (start it again with oscillon run --force)",
        path, bytes[kMagicStem], kMagic[kMagicStem]));
  std::uint32_t stored = 0;
  if (bytes.size() < sizeof(kMagic) + sizeof stored)
    throw std::runtime_error("checkpoint " + path + " is truncated");
  std::memcpy(&stored, bytes.data() + bytes.size() - sizeof stored, sizeof stored);
  const std::uint32_t computed = crc32(std::string_view(bytes).substr(0, bytes.size() - sizeof stored));
  if (stored != computed)
    throw std::runtime_error(fmt::format(
        "checkpoint {} is damaged or truncated: its CRC-32 is {:08x}, its contents give {:08x} ({} bytes)", path,
        stored, computed, bytes.size()));
  Reader r(std::string_view(bytes).substr(sizeof(kMagic), bytes.size() - sizeof(kMagic) - sizeof stored), path);
  Checkpoint c;
  c.config_toml = r.str();
  c.position.stage = r.pod<std::int32_t>();
  c.position.stage_cycle = r.pod<std::int64_t>();
  c.position.cycle = r.pod<std::int64_t>();
  c.time = r.pod<double>();
  c.A = r.pod<double>();
  c.f = r.pod<double>();
  c.t_ref = r.pod<double>();
  c.phase_ref = r.pod<double>();
  auto& k = c.counters;
  for (std::uint64_t* x : {&k.pair, &k.plate, &k.lid, &k.sidewall, &k.crossings, &k.stale}) *x = r.pod<std::uint64_t>();
  for (double* x : {&k.injected, &k.dissipated, &k.virial}) *x = r.pod<double>();
  c.state.r = r.vec3s();
  c.state.v = r.vec3s();
  c.state.w = r.vec3s();
  c.last_collision = r.doubles();
  const auto n_obs = r.pod<std::uint64_t>();
  for (std::uint64_t i = 0; i < n_obs; ++i) {
    std::string name = r.str();
    c.observers[name] = r.str();
  }
  if (!r.done()) throw std::runtime_error("checkpoint " + path + " has trailing bytes");
  if (c.state.r.size() != c.state.v.size() || c.state.r.size() != c.state.w.size())
    throw std::runtime_error("checkpoint " + path + " is inconsistent");
  c.state.time = c.time;
  return c;
}

void validate_checkpoint(const Checkpoint& c, const RunConfig& config, const std::string& path) {
  const auto fail = [&](const std::string& what) {
    throw std::runtime_error(fmt::format("checkpoint {} is not a state of this run: {}", path, what));
  };
  const auto n_stages = static_cast<std::int64_t>(config.stages.size());
  const sim::RunPosition& p = c.position;
  if (p.stage < 0 || p.stage >= n_stages)
    fail(fmt::format("stage index {} (the run has stages 0 to {})", p.stage, n_stages - 1));
  const Stage& stage = config.stages[static_cast<std::size_t>(p.stage)];
  if (p.stage_cycle < 0 || p.stage_cycle > stage.cycles)
    fail(fmt::format("cycle {} of stage {} '{}', which has {} cycles", p.stage_cycle, p.stage + 1, stage.name,
                     stage.cycles));
  std::int64_t before = 0;
  for (std::int32_t k = 0; k < p.stage; ++k) before += config.stages[static_cast<std::size_t>(k)].cycles;
  if (p.cycle != before + p.stage_cycle)
    fail(fmt::format("cycle {} is not cycle {} of stage {} '{}' (which starts at cycle {})", p.cycle, p.stage_cycle,
                     p.stage + 1, stage.name, before));
  if (static_cast<std::int64_t>(c.state.r.size()) != config.system.N)
    fail(fmt::format("it holds {} grains, the run {} (system.N)", c.state.r.size(), config.system.N));
  if (!c.last_collision.empty() && c.last_collision.size() != c.state.r.size())
    fail(fmt::format("{} collision clocks for {} grains", c.last_collision.size(), c.state.r.size()));
  // The drive is the stage's, or at the start of a stage the previous one's (not applied yet).
  const double H = sim::layer_depth(config.system);
  const auto drive_of = [&](std::int32_t k) {
    return sim::amplitude_frequency(config.stages[static_cast<std::size_t>(k)].params.drive, H, config.system.gravity);
  };
  const std::pair<double, double> saved{c.A, c.f};
  if (saved != drive_of(p.stage) && !(p.stage_cycle == 0 && p.stage > 0 && saved == drive_of(p.stage - 1)))
    fail(fmt::format("its drive (A = {}, f = {}) is not that of stage {} '{}'", c.A, c.f, p.stage + 1, stage.name));
  for (double x : {c.time, c.t_ref, c.phase_ref})
    if (!std::isfinite(x)) fail("its clock or drive phase is not finite");

  sim::StateCheck opt;
  opt.plate_z = physics::Drive(c.A, c.f, c.t_ref, c.phase_ref).z(c.time);
  Snapshot s = c.state;
  s.time = c.time;
  const auto problems = sim::state_problems(s, sim::geometry_of(config.system), opt);
  if (!problems.empty()) {
    std::string all;
    for (const auto& line : problems) all += "\n  " + line;
    fail("its grains are not a physical state of the run's box:" + all);
  }
}

}  // namespace osc::io
