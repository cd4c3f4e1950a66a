// GSD reader for oscillon trajectories; see gsd_reader.hpp for what is accepted and returned,
// and gsd.hpp for the format and the coordinate convention. Implemented from the GSD file layer
// specification (v1.0 and v2.0 header, index and namelist blocks); no GSD library code is used.
#include "io/gsd_reader.hpp"
#include "io/gsd_format.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <utility>

namespace osc::io {

static_assert(std::endian::native == std::endian::little,
              "GSD files are little endian; this reader copies native values");

namespace {

using namespace gsd_format;

constexpr std::uint64_t kNameSize = gsd_format::kNameSegment;  // v1 name entries


template <class T>
T get(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

template <class T>
void convert(const unsigned char* p, std::size_t n, std::vector<double>& out) {
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<double>(get<T>(p + i * sizeof(T)));
}

std::string version_string(std::uint32_t v) {
  return std::to_string(v >> 16) + "." + std::to_string(v & 0xffff);
}

// x wrapped into [0, L).
double wrap(double x, double L) {
  if (x >= 0.0 && x < L) return x;
  x -= L * std::floor(x / L);
  return (x >= L || x < 0.0) ? 0.0 : x;
}

}  // namespace

// --- lifetime ----------------------------------------------------------------------------------

GsdReader::GsdReader(GsdReader&& o) noexcept { *this = std::move(o); }

GsdReader& GsdReader::operator=(GsdReader&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(o.fd_, -1);
    path_ = std::move(o.path_);
    application_ = std::move(o.application_);
    schema_ = std::move(o.schema_);
    gsd_version_ = o.gsd_version_;
    schema_version_ = o.schema_version_;
    file_size_ = o.file_size_;
    names_ = std::move(o.names_);
    ids_ = std::move(o.ids_);
    entries_ = std::move(o.entries_);
    frame_begin_ = std::move(o.frame_begin_);
    frames_ = o.frames_;
    exact_box_ = o.exact_box_;
  }
  return *this;
}

GsdReader::~GsdReader() {
  if (fd_ >= 0) ::close(fd_);
}

void GsdReader::fail(const std::string& why) const {
  throw std::runtime_error("gsd: '" + path_ + "': " + why);
}

// --- opening: header, namelist, index ----------------------------------------------------------

GsdReader::GsdReader(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) fail(std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0) fail(std::string("cannot stat: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) fail("not a regular file");
  file_size_ = static_cast<std::uint64_t>(st.st_size);

  auto read_at = [&](void* data, std::uint64_t size, std::uint64_t offset, const char* what) {
    if (offset > file_size_ || size > file_size_ - offset) {
      fail(std::string(what) + " lies beyond the end of the file (truncated file?)");
    }
    auto* p = static_cast<unsigned char*>(data);
    std::uint64_t done = 0;
    while (done < size) {
      const ssize_t n = ::pread(fd_, p + done, size - done, static_cast<off_t>(offset + done));
      if (n < 0) {
        if (errno == EINTR) continue;
        fail(std::string("read failed: ") + std::strerror(errno));
      }
      if (n == 0) fail(std::string("unexpected end of file in ") + what);
      done += static_cast<std::uint64_t>(n);
    }
  };

  // Header.
  if (file_size_ < kHeaderSize) fail("not a GSD file (shorter than the 256-byte header)");
  unsigned char h[kHeaderSize];
  read_at(h, kHeaderSize, 0, "the header");
  if (get<std::uint64_t>(h) != kMagic) fail("not a GSD file (bad magic number)");
  const auto index_location = get<std::uint64_t>(h + 8);
  const auto index_allocated = get<std::uint64_t>(h + 16);
  const auto namelist_location = get<std::uint64_t>(h + 24);
  const auto namelist_allocated = get<std::uint64_t>(h + 32);
  schema_version_ = get<std::uint32_t>(h + 40);
  gsd_version_ = get<std::uint32_t>(h + 44);
  char app[65] = {}, schema[65] = {};
  std::memcpy(app, h + 48, 64);
  std::memcpy(schema, h + 112, 64);
  application_ = app;
  schema_ = schema;
  const std::uint32_t major = gsd_version_ >> 16;
  if (major != 1 && major != 2) {
    fail("unsupported GSD file layer version " + version_string(gsd_version_) +
         " (1.x and 2.x are read)");
  }
  if (schema_ != "hoomd" || (schema_version_ >> 16) != 1) {
    fail("not a hoomd schema 1.x file (schema '" + schema_ + "' " +
         version_string(schema_version_) + ")");
  }
  if (index_allocated == 0 || index_allocated > file_size_ / kEntrySize) {
    fail("inconsistent header: index of " + std::to_string(index_allocated) + " entries");
  }
  if (namelist_allocated == 0 || namelist_allocated > file_size_ / kNameSize) {
    fail("inconsistent header: namelist of " + std::to_string(namelist_allocated) + " entries");
  }

  // Namelist. v1: one name per 64-byte entry; v2: names packed, each ended by a 0 byte.
  std::vector<unsigned char> nl(kNameSize * namelist_allocated);
  read_at(nl.data(), nl.size(), namelist_location, "the namelist block");
  auto add_name = [&](std::string name) {
    if (names_.size() >= std::numeric_limits<std::uint16_t>::max()) fail("namelist too long");
    ids_.emplace(name, static_cast<std::uint16_t>(names_.size()));
    names_.push_back(std::move(name));
  };
  if (major == 1) {
    for (std::uint64_t k = 0; k < namelist_allocated && nl[kNameSize * k] != 0; ++k) {
      const char* p = reinterpret_cast<const char*>(nl.data() + kNameSize * k);
      add_name(std::string(p, strnlen(p, kNameSize)));
    }
  } else {
    if (nl.back() != 0) fail("namelist block is not terminated by a 0 byte");
    for (std::size_t pos = 0; pos < nl.size() && nl[pos] != 0;) {
      const char* p = reinterpret_cast<const char*>(nl.data() + pos);
      const std::size_t len = std::strlen(p);
      add_name(std::string(p, len));
      pos += len + 1;
    }
  }

  // Index: entries up to the first with location 0, read in blocks.
  const std::uint64_t block = 4096;
  std::vector<unsigned char> raw;
  bool done = false;
  for (std::uint64_t first = 0; first < index_allocated && !done; first += block) {
    const std::uint64_t n = std::min(block, index_allocated - first);
    raw.resize(kEntrySize * n);
    read_at(raw.data(), raw.size(), index_location + kEntrySize * first, "the index block");
    for (std::uint64_t i = 0; i < n; ++i) {
      const unsigned char* p = raw.data() + kEntrySize * i;
      Entry e;
      e.frame = get<std::uint64_t>(p);
      e.N = get<std::uint64_t>(p + 8);
      e.location = get<std::int64_t>(p + 16);
      e.M = get<std::uint32_t>(p + 24);
      e.id = get<std::uint16_t>(p + 28);
      e.type = p[30];
      if (e.location == 0) {
        done = true;
        break;
      }
      const std::string where = "index entry " + std::to_string(first + i) + " (frame " +
                                std::to_string(e.frame) + ")";
      const std::uint64_t s = sizeof_type(e.type);
      if (s == 0) fail(where + " has unknown type " + std::to_string(e.type));
      if (e.id >= names_.size()) fail(where + " refers to an unknown name id " + std::to_string(e.id));
      if (e.M == 0 || e.N == 0) fail(where + " ('" + names_[e.id] + "') has an empty shape");
      if (e.N > std::numeric_limits<std::uint64_t>::max() / e.M / s) {
        fail(where + " ('" + names_[e.id] + "') has an impossible size");
      }
      const std::uint64_t bytes = e.N * e.M * s;
      if (e.location < static_cast<std::int64_t>(kHeaderSize) ||
          static_cast<std::uint64_t>(e.location) > file_size_ ||
          bytes > file_size_ - static_cast<std::uint64_t>(e.location)) {
        fail(where + " ('" + names_[e.id] + "') points outside the file (truncated file?)");
      }
      if (!entries_.empty() && e.frame < entries_.back().frame && major == 2) {
        fail(where + " is out of order (frames must not decrease)");
      }
      entries_.push_back(e);
    }
  }
  std::stable_sort(entries_.begin(), entries_.end(),
                   [](const Entry& a, const Entry& b) { return a.frame < b.frame; });
  frames_ = entries_.empty() ? 0 : entries_.back().frame + 1;
  frame_begin_.assign(frames_ + 1, entries_.size());
  for (std::size_t i = entries_.size(); i-- > 0;) frame_begin_[entries_[i].frame] = i;
  for (std::uint64_t k = frames_; k-- > 0;) {
    frame_begin_[k] = std::min(frame_begin_[k], frame_begin_[k + 1]);
  }
}

// --- chunks ------------------------------------------------------------------------------------

const GsdReader::Entry* GsdReader::find(std::uint64_t frame, const std::string& name) const {
  const auto it = ids_.find(name);
  if (it == ids_.end() || frame >= frames_) return nullptr;
  for (std::uint64_t i = frame_begin_[frame]; i < frame_begin_[frame + 1]; ++i) {
    if (entries_[i].id == it->second) return &entries_[i];
  }
  return nullptr;
}

const GsdReader::Entry* GsdReader::find_or_initial(std::uint64_t frame,
                                                   const std::string& name) const {
  if (const Entry* e = find(frame, name)) return e;
  return frame != 0 ? find(0, name) : nullptr;
}

bool GsdReader::has_chunk(std::uint64_t k, const std::string& name) const {
  return find_or_initial(k, name) != nullptr;
}

std::vector<double> GsdReader::values(const Entry& e) const {
  const std::size_t n = static_cast<std::size_t>(e.N) * e.M;
  const std::uint64_t bytes = n * sizeof_type(e.type);
  std::vector<unsigned char> raw(bytes);
  std::uint64_t done = 0;
  while (done < bytes) {
    const ssize_t r = ::pread(fd_, raw.data() + done, bytes - done,
                              static_cast<off_t>(static_cast<std::uint64_t>(e.location) + done));
    if (r < 0) {
      if (errno == EINTR) continue;
      fail("read of '" + names_[e.id] + "' in frame " + std::to_string(e.frame) +
           " failed: " + std::strerror(errno));
    }
    if (r == 0) fail("unexpected end of file in '" + names_[e.id] + "' of frame " + std::to_string(e.frame));
    done += static_cast<std::uint64_t>(r);
  }
  std::vector<double> out(n);
  const unsigned char* p = raw.data();
  switch (e.type) {
    case kUint8: convert<std::uint8_t>(p, n, out); break;
    case kUint16: convert<std::uint16_t>(p, n, out); break;
    case kUint32: convert<std::uint32_t>(p, n, out); break;
    case kUint64: convert<std::uint64_t>(p, n, out); break;
    case kInt8: convert<std::int8_t>(p, n, out); break;
    case kInt16: convert<std::int16_t>(p, n, out); break;
    case kInt32: convert<std::int32_t>(p, n, out); break;
    case kInt64: convert<std::int64_t>(p, n, out); break;
    case kFloat: convert<float>(p, n, out); break;
    case kDouble: convert<double>(p, n, out); break;
    default:
      fail("chunk '" + names_[e.id] + "' of frame " + std::to_string(e.frame) +
           " is not numeric (type " + std::to_string(e.type) + ")");
  }
  return out;
}

double GsdReader::scalar(std::uint64_t frame, const std::string& name) const {
  const Entry* e = find(frame, name);
  if (!e) fail("frame " + std::to_string(frame) + " lacks the chunk '" + name + "'");
  if (e->N * e->M != 1) {
    fail("chunk '" + name + "' of frame " + std::to_string(frame) + " holds " +
         std::to_string(e->N * e->M) + " values, expected 1");
  }
  return values(*e)[0];
}

std::uint64_t GsdReader::step(std::uint64_t k) const {
  if (k >= frames_) {
    fail("frame " + std::to_string(k) + " requested, the file has " + std::to_string(frames_));
  }
  const Entry* e = find_or_initial(k, "configuration/step");
  if (!e) return 0;  // hoomd schema default
  const auto v = values(*e);
  if (v.size() != 1) fail("configuration/step of frame " + std::to_string(k) + " is not one value");
  return static_cast<std::uint64_t>(v[0]);
}

// --- frames ------------------------------------------------------------------------------------

Snapshot GsdReader::read(std::uint64_t k) const {
  if (k >= frames_) {
    fail("frame " + std::to_string(k) + " requested, the file has " + std::to_string(frames_));
  }
  const std::string fr = "frame " + std::to_string(k);
  Snapshot s;

  // Log values: the frame's own.
  s.time = scalar(k, "log/time");
  const double cycle = scalar(k, "log/cycle");
  if (!(std::abs(cycle) < 9.007199254740992e15) || cycle != std::floor(cycle)) {
    fail(fr + ": log/cycle = " + std::to_string(cycle) + " is not an integer");
  }
  s.cycle = static_cast<std::int64_t>(cycle);
  s.phase = scalar(k, "log/phase");
  s.plate_z = scalar(k, "log/plate_z");
  s.plate_v = scalar(k, "log/plate_v");
  s.amplitude = scalar(k, "log/amplitude");
  s.frequency = scalar(k, "log/frequency");
  const double z_offset = find(k, "log/z_offset") ? scalar(k, "log/z_offset") : 0.0;

  // Box.
  const Entry* be = find_or_initial(k, "configuration/box");
  if (!be) fail(fr + " lacks the chunk 'configuration/box' (and frame 0 has none)");
  const auto box = values(*be);
  if (box.size() < 3) fail(fr + ": configuration/box holds fewer than 3 values");
  if (!(box[0] > 0.0) || !(box[1] > 0.0) || !std::isfinite(box[0]) || !std::isfinite(box[1])) {
    fail(fr + ": configuration/box has non-positive lengths");
  }
  s.Lx = box[0];
  s.Ly = box[1];
  if (exact_box_) {
    const auto [Lx, Ly] = *exact_box_;
    if (static_cast<float>(Lx) != static_cast<float>(box[0]) ||
        static_cast<float>(Ly) != static_cast<float>(box[1])) {
      fail(fr + ": box " + std::to_string(box[0]) + " x " + std::to_string(box[1]) +
           " differs from the expected " + std::to_string(Lx) + " x " + std::to_string(Ly));
    }
    s.Lx = Lx;
    s.Ly = Ly;
  }

  // Particles.
  std::uint64_t n = 0;
  if (const Entry* ne = find_or_initial(k, "particles/N")) {
    const auto v = values(*ne);
    if (v.size() != 1) fail(fr + ": particles/N is not one value");
    n = static_cast<std::uint64_t>(v[0]);
  }
  auto array = [&](const char* name, std::uint32_t M, bool required) -> std::vector<double> {
    const Entry* e = find_or_initial(k, name);
    if (!e) {
      if (required) fail(fr + " lacks the chunk '" + std::string(name) + "' (and frame 0 has none)");
      return {};
    }
    if (e->N != n || e->M != M) {
      fail(fr + ": chunk '" + std::string(name) + "'" + (e->frame != k ? " (from frame 0)" : "") +
           " has shape " + std::to_string(e->N) + " x " + std::to_string(e->M) + ", expected " +
           std::to_string(n) + " x " + std::to_string(M));
    }
    return values(*e);
  };
  if (n == 0) return s;
  const auto pos = array("particles/position", 3, true);
  const auto vel = array("particles/velocity", 3, false);
  const auto ang = array("particles/angmom", 4, false);
  const auto moi = array("particles/moment_inertia", 3, false);
  const auto diam = array("particles/diameter", 1, false);

  s.diameter = diam.empty() ? 1.0 : diam[0];
  for (std::uint64_t i = 1; i < diam.size(); ++i) {
    if (diam[i] != diam[0]) {
      fail(fr + ": grains of different diameters (" + std::to_string(diam[0]) + ", " +
           std::to_string(diam[i]) + ") cannot be read into one Snapshot");
    }
  }
  if (!(s.diameter > 0.0)) fail(fr + ": particles/diameter is not positive");
  if (!moi.empty()) s.K = 4.0 * moi[0] / (s.diameter * s.diameter);

  s.r.resize(n);
  s.v.assign(n, Vec3{});
  s.w.assign(n, Vec3{});
  for (std::uint64_t i = 0; i < n; ++i) {
    const double x = pos[3 * i], y = pos[3 * i + 1], z = pos[3 * i + 2];
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
      fail(fr + ": grain " + std::to_string(i) + " has a non-finite position");
    }
    s.r[i] = {wrap(x + 0.5 * s.Lx, s.Lx), wrap(y + 0.5 * s.Ly, s.Ly), z + z_offset};
    if (!vel.empty()) s.v[i] = {vel[3 * i], vel[3 * i + 1], vel[3 * i + 2]};
    if (!ang.empty()) {
      const double* P = &ang[4 * i];
      if (P[1] != 0.0 || P[2] != 0.0 || P[3] != 0.0) {
        const double I = moi.empty() ? 0.0 : moi[3 * i];
        if (!(I > 0.0)) {
          fail(fr + ": grain " + std::to_string(i) +
               " has an angular momentum but no positive moment of inertia");
        }
        s.w[i] = {P[1] / (2.0 * I), P[2] / (2.0 * I), P[3] / (2.0 * I)};
      }
    }
  }
  return s;
}

}  // namespace osc::io
