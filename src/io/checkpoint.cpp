#include "io/checkpoint.hpp"

#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "io/atomic_file.hpp"

namespace osc::io {

namespace {
constexpr char kMagic[8] = {'O', 'S', 'C', 'C', 'K', 'P', 'T', '1'};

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
  Reader(std::string bytes, std::string path) : b_(std::move(bytes)), path_(std::move(path)) {}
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
    std::string s = b_.substr(at_, n);
    at_ += n;
    return s;
  }
  std::vector<Vec3> vec3s() {
    const auto n = pod<std::uint64_t>();
    need(n * 24);
    std::vector<Vec3> v(n);
    for (auto& x : v) { x.x = pod<double>(); x.y = pod<double>(); x.z = pod<double>(); }
    return v;
  }
  std::vector<double> doubles() {
    const auto n = pod<std::uint64_t>();
    need(n * 8);
    std::vector<double> v(n);
    for (auto& x : v) x = pod<double>();
    return v;
  }
  bool done() const { return at_ == b_.size(); }

 private:
  void need(std::size_t n) const {
    if (at_ + n > b_.size()) throw std::runtime_error("checkpoint " + path_ + " is truncated");
  }
  std::string b_;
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
// The engine from the checkpoint c whose state (at c.time) is s.
sim::Engine engine_from(const Checkpoint& c, Snapshot& s, const sim::Geometry& geometry,
                        const sim::Materials& materials) {
  s.time = c.time;
  sim::Engine e(geometry, materials, physics::Drive(c.A, c.f, c.t_ref, c.phase_ref), s);
  e.set_counters(c.counters);
  e.set_last_collision(c.last_collision);
  return e;
}
}  // namespace

sim::Engine restore_engine(const Checkpoint& c, const sim::Geometry& geometry, const sim::Materials& materials) {
  Snapshot s = c.state;
  return engine_from(c, s, geometry, materials);
}

sim::Engine restore_engine(Checkpoint&& c, const sim::Geometry& geometry, const sim::Materials& materials) {
  return engine_from(c, c.state, geometry, materials);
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
  atomic_write_file(path, w.bytes());
}

Checkpoint read_checkpoint(const std::string& path) {
  if (!std::filesystem::exists(path)) throw std::runtime_error("cannot open checkpoint " + path);
  const std::string bytes = read_file(path);
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
    throw std::runtime_error(path + " is not an oscillon checkpoint");
  Reader r(bytes.substr(sizeof(kMagic)), path);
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

}  // namespace osc::io
