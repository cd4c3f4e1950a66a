// GSD 2.0 writer; see gsd.hpp for the format summary, the chunk table and the coordinate
// convention. Implemented from the GSD file layer specification (header, index and namelist
// blocks) and the hoomd schema documentation; no GSD library code is used.
#include "io/gsd.hpp"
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
              "GSD files are little endian; this writer copies native values");

namespace {

using namespace gsd_format;

constexpr std::uint32_t make_version(std::uint32_t major, std::uint32_t minor) {
  return (major << 16) | minor;
}
constexpr std::uint32_t kGsdVersion = make_version(2, 0);
constexpr std::uint32_t kSchemaVersion = make_version(1, 4);  // hoomd schema 1.4
constexpr const char* kApplication = "oscillon";
constexpr const char* kSchema = "hoomd";

constexpr std::uint64_t kNameSlack = 512;      // spare namelist bytes for names added later


// The chunks every frame writes, in namelist (= id) order for new files.
constexpr const char* kFrameNames[] = {
    "configuration/step",    "configuration/dimensions", "configuration/box",
    "particles/N",           "particles/position",       "particles/velocity",
    "particles/angmom",      "particles/moment_inertia", "particles/diameter",
    "particles/orientation", "log/time",                 "log/cycle",
    "log/phase",             "log/plate_z",              "log/plate_v",
    "log/amplitude",         "log/frequency",            "log/z_offset",
};

bool is_particle_array(const std::string& name) {
  return name.rfind("particles/", 0) == 0 && name != "particles/N";
}

// --- little helpers for packing structs into bytes ---------------------------------------------

template <class T>
void put(unsigned char* p, T v) { std::memcpy(p, &v, sizeof v); }
template <class T>
T get(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// One index entry (32 bytes on disk).
struct Entry {
  std::uint64_t frame = 0;
  std::uint64_t N = 0;
  std::int64_t location = 0;
  std::uint32_t M = 0;
  std::uint16_t id = 0;
  std::uint8_t type = 0;
  std::uint8_t flags = 0;

  void encode(unsigned char* p) const {
    put(p + 0, frame);
    put(p + 8, N);
    put(p + 16, location);
    put(p + 24, M);
    put(p + 28, id);
    put(p + 30, type);
    put(p + 31, flags);
  }
  static Entry decode(const unsigned char* p) {
    Entry e;
    e.frame = get<std::uint64_t>(p + 0);
    e.N = get<std::uint64_t>(p + 8);
    e.location = get<std::int64_t>(p + 16);
    e.M = get<std::uint32_t>(p + 24);
    e.id = get<std::uint16_t>(p + 28);
    e.type = p[30];
    e.flags = p[31];
    return e;
  }
  // Size of the data chunk in bytes, or UINT64_MAX on overflow / unknown type.
  std::uint64_t bytes() const {
    const std::uint64_t s = sizeof_type(type);
    if (s == 0 || (N != 0 && M > std::numeric_limits<std::uint64_t>::max() / s / N)) {
      return std::numeric_limits<std::uint64_t>::max();
    }
    return N * M * s;
  }
};

// --- POSIX I/O that throws ---------------------------------------------------------------------

[[noreturn]] void io_fail(const std::string& what, const std::string& path, int err) {
  throw std::runtime_error("gsd: " + what + " '" + path + "': " + std::strerror(err));
}

[[noreturn]] void corrupt(const std::string& path, const std::string& why) {
  throw std::runtime_error("gsd: cannot append to '" + path + "': " + why);
}

void pwrite_all(int fd, const void* data, std::uint64_t size, std::uint64_t offset,
                const std::string& path) {
  const auto* p = static_cast<const unsigned char*>(data);
  while (size > 0) {
    const ssize_t n = ::pwrite(fd, p, size, static_cast<off_t>(offset));
    if (n < 0) {
      if (errno == EINTR) continue;
      io_fail("write failed on", path, errno);
    }
    p += n;
    size -= static_cast<std::uint64_t>(n);
    offset += static_cast<std::uint64_t>(n);
  }
}

// Reads up to `size` bytes; returns how many were read (short at end of file).
std::uint64_t pread_some(int fd, void* data, std::uint64_t size, std::uint64_t offset,
                         const std::string& path) {
  auto* p = static_cast<unsigned char*>(data);
  std::uint64_t done = 0;
  while (done < size) {
    const ssize_t n = ::pread(fd, p + done, size - done, static_cast<off_t>(offset + done));
    if (n < 0) {
      if (errno == EINTR) continue;
      io_fail("read failed on", path, errno);
    }
    if (n == 0) break;
    done += static_cast<std::uint64_t>(n);
  }
  return done;
}

void pread_all(int fd, void* data, std::uint64_t size, std::uint64_t offset,
               const std::string& path) {
  if (pread_some(fd, data, size, offset, path) != size) corrupt(path, "unexpected end of file");
}

std::uint64_t file_size(int fd, const std::string& path) {
  struct stat st {};
  if (::fstat(fd, &st) != 0) io_fail("cannot stat", path, errno);
  return static_cast<std::uint64_t>(st.st_size);
}

void truncate_to(int fd, std::uint64_t size, const std::string& path) {
  if (::ftruncate(fd, static_cast<off_t>(size)) != 0) io_fail("cannot resize", path, errno);
}

std::uint64_t round_up(std::uint64_t n, std::uint64_t m) { return (n + m - 1) / m * m; }

// --- one frame's chunks, assembled in memory ---------------------------------------------------

struct PendingChunk {
  std::string name;
  std::uint8_t type;
  std::uint64_t N;
  std::uint32_t M;
  std::uint64_t offset;  // within FrameData::bytes
};

struct FrameData {
  std::vector<unsigned char> bytes;
  std::vector<PendingChunk> chunks;

  template <class T>
  void add(const char* name, std::uint8_t type, std::uint64_t N, std::uint32_t M,
           const T* values) {
    const std::uint64_t offset = bytes.size();
    const std::uint64_t size = N * M * sizeof(T);
    bytes.resize(offset + size);
    std::memcpy(bytes.data() + offset, values, size);
    chunks.push_back({name, type, N, M, offset});
  }
  void add_double(const char* name, double v) { add(name, kDouble, 1, 1, &v); }
};

}  // namespace

// --- lifetime ----------------------------------------------------------------------------------

GsdWriter::GsdWriter(GsdWriter&& o) noexcept { *this = std::move(o); }

GsdWriter& GsdWriter::operator=(GsdWriter&& o) noexcept {
  if (this != &o) {
    close();
    fd_ = std::exchange(o.fd_, -1);
    path_ = std::move(o.path_);
    index_location_ = o.index_location_;
    index_allocated_ = o.index_allocated_;
    namelist_location_ = o.namelist_location_;
    namelist_allocated_ = o.namelist_allocated_;
    schema_version_ = o.schema_version_;
    gsd_version_ = o.gsd_version_;
    application_ = std::move(o.application_);
    names_ = std::move(o.names_);
    ids_ = std::move(o.ids_);
    namelist_dirty_ = o.namelist_dirty_;
    entries_ = o.entries_;
    frames_ = o.frames_;
    end_ = o.end_;
    lz_ = o.lz_;
  }
  return *this;
}

GsdWriter::~GsdWriter() { close(); }

void GsdWriter::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

// --- create ------------------------------------------------------------------------------------

GsdWriter GsdWriter::create(const std::string& path) {
  GsdWriter w;
  w.path_ = path;
  w.fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (w.fd_ < 0) io_fail("cannot create", path, errno);

  w.application_ = kApplication;
  w.schema_version_ = kSchemaVersion;
  w.gsd_version_ = kGsdVersion;
  for (const char* name : kFrameNames) w.name_id(name);

  std::uint64_t name_bytes = 0;
  for (const auto& n : w.names_) name_bytes += n.size() + 1;

  w.index_location_ = kHeaderSize;
  w.index_allocated_ = kInitialIndexEntries;
  w.namelist_location_ = w.index_location_ + kEntrySize * w.index_allocated_;
  w.namelist_allocated_ = round_up(name_bytes + 1 + kNameSlack, kNameSegment) / kNameSegment;
  w.end_ = w.namelist_location_ + kNameSegment * w.namelist_allocated_;

  // Zeroed index block, then the namelist, then the header; one fsync makes the empty file
  // valid.
  std::vector<unsigned char> zeros(kEntrySize * w.index_allocated_, 0);
  pwrite_all(w.fd_, zeros.data(), zeros.size(), w.index_location_, path);
  w.write_namelist();
  w.write_header();
  w.sync();
  return w;
}

// --- header, namelist, names -------------------------------------------------------------------

void GsdWriter::write_header() {
  unsigned char h[kHeaderSize] = {};
  put(h + 0, kMagic);
  put(h + 8, index_location_);
  put(h + 16, index_allocated_);
  put(h + 24, namelist_location_);
  put(h + 32, namelist_allocated_);
  put(h + 40, schema_version_);
  put(h + 44, gsd_version_);
  std::strncpy(reinterpret_cast<char*>(h + 48), application_.c_str(), 63);  // char[64]
  std::strncpy(reinterpret_cast<char*>(h + 112), kSchema, 63);              // char[64]
  // h[176..256) reserved, zero.
  pwrite_all(fd_, h, kHeaderSize, 0, path_);
}

void GsdWriter::sync() {
  if (::fdatasync(fd_) != 0) io_fail("fsync failed on", path_, errno);
}

std::uint16_t GsdWriter::name_id(const std::string& name) {
  if (auto it = ids_.find(name); it != ids_.end()) return it->second;
  if (names_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::runtime_error("gsd: namelist full in '" + path_ + "'");
  }
  const auto id = static_cast<std::uint16_t>(names_.size());
  names_.push_back(name);
  ids_.emplace(name, id);
  namelist_dirty_ = true;
  return id;
}

// Writes the namelist: names packed with 0 terminators (GSD 2.x), zero padded to the block.
// The block must keep at least one trailing 0 byte; when the names no longer fit, a larger
// block is written at the end of the file and the header is re-pointed to it.
void GsdWriter::write_namelist() {
  std::vector<unsigned char> block;
  for (const auto& n : names_) {
    block.insert(block.end(), n.begin(), n.end());
    block.push_back(0);
  }
  const std::uint64_t used = block.size();
  if (used + 1 > kNameSegment * namelist_allocated_) {
    namelist_allocated_ = round_up(used + 1 + kNameSlack, kNameSegment) / kNameSegment;
    block.resize(kNameSegment * namelist_allocated_, 0);
    pwrite_all(fd_, block.data(), block.size(), end_, path_);
    sync();
    namelist_location_ = end_;
    end_ += block.size();
    write_header();
    sync();
  } else {
    block.resize(kNameSegment * namelist_allocated_, 0);
    pwrite_all(fd_, block.data(), block.size(), namelist_location_, path_);
    sync();
  }
  namelist_dirty_ = false;
}

// --- frames ------------------------------------------------------------------------------------

void GsdWriter::write_frame(const Snapshot& s, std::uint64_t step) {
  if (fd_ < 0) throw std::runtime_error("gsd: write_frame on a closed writer");
  const std::size_t n = s.r.size();
  if ((!s.v.empty() && s.v.size() != n) || (!s.w.empty() && s.w.size() != n)) {
    throw std::invalid_argument("gsd: snapshot has " + std::to_string(n) + " positions but " +
                                std::to_string(s.v.size()) + " velocities and " +
                                std::to_string(s.w.size()) + " spins");
  }
  if (!(s.Lx > 0.0) || !(s.Ly > 0.0) || !std::isfinite(s.Lx) || !std::isfinite(s.Ly)) {
    throw std::invalid_argument("gsd: box lengths Lx, Ly must be positive");
  }
  if (n > std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument("gsd: too many particles for particles/N (uint32)");
  }

  // Box: see the coordinate convention in gsd.hpp. Lz never shrinks within a file.
  const double d = s.diameter;
  double zmax = std::abs(s.amplitude);
  for (const Vec3& r : s.r) {
    if (!std::isfinite(r.x) || !std::isfinite(r.y) || !std::isfinite(r.z)) {
      throw std::invalid_argument("gsd: non-finite particle position");
    }
    zmax = std::max(zmax, std::abs(r.z));
  }
  const double lz_needed = std::ceil(std::max(10.0, 2.0 * (zmax + d)) / 10.0) * 10.0;
  lz_ = std::max(lz_, lz_needed);
  const double z_offset = 0.0;  // z in the file is the absolute lab height
  const double x_shift = 0.5 * s.Lx, y_shift = 0.5 * s.Ly;

  FrameData f;
  const std::uint8_t dims = 3;
  const auto N32 = static_cast<std::uint32_t>(n);
  const float box[6] = {static_cast<float>(s.Lx), static_cast<float>(s.Ly),
                        static_cast<float>(lz_), 0.0f, 0.0f, 0.0f};
  f.add("configuration/step", kUint64, 1, 1, &step);
  f.add("configuration/dimensions", kUint8, 1, 1, &dims);
  f.add("configuration/box", kFloat, 6, 1, box);
  f.add("particles/N", kUint32, 1, 1, &N32);

  if (n > 0) {
    const float inertia = static_cast<float>(s.K * d * d / 4.0);  // I = K d^2/4, unit mass
    std::vector<float> pos(3 * n), vel(3 * n, 0.0f), angmom(4 * n, 0.0f), moi(3 * n, inertia),
        diam(n, static_cast<float>(d)), orient(4 * n, 0.0f);
    for (std::size_t i = 0; i < n; ++i) {
      pos[3 * i + 0] = static_cast<float>(s.r[i].x - x_shift);
      pos[3 * i + 1] = static_cast<float>(s.r[i].y - y_shift);
      pos[3 * i + 2] = static_cast<float>(s.r[i].z - z_offset);
      if (!s.v.empty()) {
        vel[3 * i + 0] = static_cast<float>(s.v[i].x);
        vel[3 * i + 1] = static_cast<float>(s.v[i].y);
        vel[3 * i + 2] = static_cast<float>(s.v[i].z);
      }
      if (!s.w.empty()) {
        // HOOMD: P = 2 q x (0, S); q = identity, S = I w  =>  P = (0, 2 I w).
        angmom[4 * i + 1] = static_cast<float>(2.0 * inertia * s.w[i].x);
        angmom[4 * i + 2] = static_cast<float>(2.0 * inertia * s.w[i].y);
        angmom[4 * i + 3] = static_cast<float>(2.0 * inertia * s.w[i].z);
      }
      orient[4 * i] = 1.0f;
    }
    f.add("particles/position", kFloat, n, 3, pos.data());
    f.add("particles/velocity", kFloat, n, 3, vel.data());
    f.add("particles/angmom", kFloat, n, 4, angmom.data());
    f.add("particles/moment_inertia", kFloat, n, 3, moi.data());
    f.add("particles/diameter", kFloat, n, 1, diam.data());
    f.add("particles/orientation", kFloat, n, 4, orient.data());
  }
  f.add_double("log/time", s.time);
  f.add_double("log/cycle", static_cast<double>(s.cycle));
  f.add_double("log/phase", s.phase);
  f.add_double("log/plate_z", s.plate_z);
  f.add_double("log/plate_v", s.plate_v);
  f.add_double("log/amplitude", s.amplitude);
  f.add_double("log/frequency", s.frequency);
  f.add_double("log/z_offset", z_offset);

  // Names first (only files from older writers can lack one), so that no index entry ever
  // refers to a name that is not on disk.
  std::vector<Entry> entries;
  entries.reserve(f.chunks.size());
  for (const auto& c : f.chunks) {
    Entry e;
    e.frame = frames_;
    e.N = c.N;
    e.M = c.M;
    e.type = c.type;
    e.id = name_id(c.name);
    e.location = static_cast<std::int64_t>(c.offset);  // relative until the data is placed
    entries.push_back(e);
  }
  if (namelist_dirty_) write_namelist();

  // 1. Data chunks at the logical end of the file, made durable before anything points at them.
  const std::uint64_t base = end_;
  pwrite_all(fd_, f.bytes.data(), f.bytes.size(), base, path_);
  sync();
  end_ = base + f.bytes.size();
  for (auto& e : entries) e.location += static_cast<std::int64_t>(base);

  // 2. Index entries, sorted by id within the frame (the v2.0 index is sorted by (frame, id)).
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.id < b.id; });
  std::vector<unsigned char> raw(kEntrySize * entries.size());
  for (std::size_t i = 0; i < entries.size(); ++i) entries[i].encode(raw.data() + kEntrySize * i);

  const std::uint64_t need = entries_ + entries.size();
  if (need <= index_allocated_) {
    pwrite_all(fd_, raw.data(), raw.size(), index_location_ + kEntrySize * entries_, path_);
  } else {
    // Index full: copy it into a block twice as large (or more) at the end of the file, append
    // the new entries, zero the rest (ftruncate extends with zeros); then switch the header.
    std::uint64_t alloc = index_allocated_ * 2;
    while (alloc < need) alloc *= 2;
    const std::uint64_t new_location = end_;
    std::vector<unsigned char> buf(1 << 20);
    for (std::uint64_t done = 0; done < kEntrySize * entries_;) {
      const std::uint64_t len = std::min<std::uint64_t>(buf.size(), kEntrySize * entries_ - done);
      pread_all(fd_, buf.data(), len, index_location_ + done, path_);
      pwrite_all(fd_, buf.data(), len, new_location + done, path_);
      done += len;
    }
    pwrite_all(fd_, raw.data(), raw.size(), new_location + kEntrySize * entries_, path_);
    truncate_to(fd_, new_location + kEntrySize * alloc, path_);
    sync();
    index_location_ = new_location;
    index_allocated_ = alloc;
    end_ = new_location + kEntrySize * alloc;
  }

  // 3. Header (changed only when the index moved), then make the frame durable.
  write_header();
  sync();
  entries_ = need;
  ++frames_;
}

// --- open_append and recovery ------------------------------------------------------------------

GsdWriter GsdWriter::open_append(const std::string& path, std::uint64_t keep_frames) {
  GsdWriter w;
  w.path_ = path;
  w.fd_ = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (w.fd_ < 0) io_fail("cannot open", path, errno);
  w.recover(keep_frames);
  return w;
}

void GsdWriter::recover(std::uint64_t keep_frames) {
  const std::uint64_t size = file_size(fd_, path_);

  // Header.
  unsigned char h[kHeaderSize];
  if (pread_some(fd_, h, kHeaderSize, 0, path_) != kHeaderSize) {
    corrupt(path_, "not a GSD file (too short)");
  }
  if (get<std::uint64_t>(h) != kMagic) corrupt(path_, "not a GSD file (bad magic)");
  index_location_ = get<std::uint64_t>(h + 8);
  index_allocated_ = get<std::uint64_t>(h + 16);
  namelist_location_ = get<std::uint64_t>(h + 24);
  namelist_allocated_ = get<std::uint64_t>(h + 32);
  schema_version_ = get<std::uint32_t>(h + 40);
  gsd_version_ = get<std::uint32_t>(h + 44);
  char app[65] = {}, schema[65] = {};
  std::memcpy(app, h + 48, 64);
  std::memcpy(schema, h + 112, 64);
  application_ = app;
  if ((gsd_version_ >> 16) != 2) corrupt(path_, "only GSD 2.x files can be appended to");
  if (std::string(schema) != kSchema || (schema_version_ >> 16) != 1) {
    corrupt(path_, "not a hoomd schema 1.x file");
  }
  // Repairs below drop frames that lack oscillon's chunks; refuse files from other writers.
  if (application_ != kApplication) corrupt(path_, "file was written by '" + application_ + "'");
  if (index_location_ < kHeaderSize || index_allocated_ == 0 || namelist_location_ < kHeaderSize ||
      namelist_allocated_ == 0 || index_allocated_ > (size / kEntrySize) + 1 ||
      namelist_allocated_ > (size / kNameSegment) + 1) {
    corrupt(path_, "inconsistent header");
  }

  // Namelist: names separated by 0 bytes; the first empty name ends the list.
  const std::uint64_t nl_bytes = kNameSegment * namelist_allocated_;
  if (namelist_location_ + nl_bytes > size) corrupt(path_, "namelist block is truncated");
  std::vector<unsigned char> nl(nl_bytes);
  pread_all(fd_, nl.data(), nl_bytes, namelist_location_, path_);
  if (nl.back() != 0) corrupt(path_, "namelist is not terminated");
  for (std::uint64_t pos = 0; pos < nl_bytes && nl[pos] != 0;) {
    const char* name = reinterpret_cast<const char*>(nl.data() + pos);
    const std::uint64_t len = std::strlen(name);
    name_id(name);
    pos += len + 1;
  }
  namelist_dirty_ = false;

  // Index block. It may be cut short if the file was truncated inside it (the index can be the
  // last block after it was moved); missing bytes count as zero and are restored below.
  const std::uint64_t ix_bytes = kEntrySize * index_allocated_;
  std::vector<unsigned char> ix(ix_bytes, 0);
  if (index_location_ < size) {
    pread_some(fd_, ix.data(), std::min(ix_bytes, size - index_location_), index_location_, path_);
  }
  const std::uint64_t readable = index_location_ < size ? (size - index_location_) / kEntrySize : 0;

  // Accept the longest prefix of valid entries: known type, data inside the file, known name,
  // flags 0, frames starting at 0 and consecutive, ids strictly increasing within a frame.
  std::uint64_t kept = 0;
  Entry prev;
  for (; kept < index_allocated_ && kept < readable; ++kept) {
    const Entry e = Entry::decode(ix.data() + kEntrySize * kept);
    if (e.location == 0) break;
    const std::uint64_t bytes = e.bytes();
    const bool ok =
        bytes != std::numeric_limits<std::uint64_t>::max() && e.M > 0 && e.flags == 0 &&
        e.location >= static_cast<std::int64_t>(kHeaderSize) &&
        static_cast<std::uint64_t>(e.location) <= size &&
        bytes <= size - static_cast<std::uint64_t>(e.location) && e.id < names_.size() &&
        (kept == 0 ? e.frame == 0
                   : ((e.frame == prev.frame && e.id > prev.id) || e.frame == prev.frame + 1));
    if (!ok) break;
    prev = e;
  }

  // Drop trailing frames that lack any of the chunks write_frame() writes (a frame whose index
  // entries were only partly written). Per-particle arrays are only expected when N > 0.
  while (kept > 0) {
    const std::uint64_t last = Entry::decode(ix.data() + kEntrySize * (kept - 1)).frame;
    std::uint64_t first = kept;
    while (first > 0 && Entry::decode(ix.data() + kEntrySize * (first - 1)).frame == last) --first;
    std::vector<bool> present(names_.size(), false);
    std::uint32_t n_particles = 0;
    for (std::uint64_t i = first; i < kept; ++i) {
      const Entry e = Entry::decode(ix.data() + kEntrySize * i);
      present[e.id] = true;
      if (names_[e.id] == "particles/N" && e.type == kUint32 && e.N * e.M == 1) {
        pread_all(fd_, &n_particles, 4, static_cast<std::uint64_t>(e.location), path_);
      }
    }
    bool complete = true;
    for (const char* name : kFrameNames) {
      const auto it = ids_.find(name);
      if (it == ids_.end()) continue;  // not in this file's vocabulary: not expected
      if (is_particle_array(name) && n_particles == 0) continue;
      if (!present[it->second]) complete = false;
    }
    if (complete) break;
    kept = first;
  }

  // Frames the caller does not want to keep.
  while (kept > 0 && Entry::decode(ix.data() + kEntrySize * (kept - 1)).frame >= keep_frames) --kept;

  // Zero every index slot after the kept entries if any of them is not zero (readers find the
  // end of the index by binary search for the first zero location).
  const std::uint64_t tail_begin = kEntrySize * kept;
  if (std::any_of(ix.begin() + static_cast<std::ptrdiff_t>(tail_begin), ix.end(),
                  [](unsigned char b) { return b != 0; })) {
    const std::uint64_t len =
        std::min(ix_bytes, size > index_location_ ? size - index_location_ : 0);
    if (len > tail_begin) {
      std::vector<unsigned char> zeros(len - tail_begin, 0);
      pwrite_all(fd_, zeros.data(), zeros.size(), index_location_ + tail_begin, path_);
    }
  }

  // Logical end: the end of the last block anything refers to. Bytes after it are leftovers of
  // an interrupted frame; a file cut short inside the index block is zero-extended.
  std::uint64_t end =
      std::max({kHeaderSize, index_location_ + ix_bytes, namelist_location_ + nl_bytes});
  for (std::uint64_t i = 0; i < kept; ++i) {
    const Entry e = Entry::decode(ix.data() + kEntrySize * i);
    end = std::max(end, static_cast<std::uint64_t>(e.location) + e.bytes());
  }
  if (end != size) truncate_to(fd_, end, path_);
  end_ = end;
  entries_ = kept;
  frames_ = kept > 0 ? Entry::decode(ix.data() + kEntrySize * (kept - 1)).frame + 1 : 0;

  // Continue with the box height of the last frame.
  lz_ = 0.0;
  if (kept > 0) {
    const auto box_id = ids_.find("configuration/box");
    for (std::uint64_t i = kept; i-- > 0;) {
      const Entry e = Entry::decode(ix.data() + kEntrySize * i);
      if (e.frame + 1 != frames_) break;
      if (box_id != ids_.end() && e.id == box_id->second && e.type == kFloat && e.N * e.M >= 3) {
        float box[3];
        pread_all(fd_, box, sizeof box, static_cast<std::uint64_t>(e.location), path_);
        lz_ = box[2];
      }
    }
  }

  write_header();
  sync();
}

}  // namespace osc::io
