#pragma once
// Reader of the GSD trajectories written by GsdWriter (io/gsd.hpp: file layout, chunk table and
// coordinate convention). Returns frames as osc::Snapshot in oscillon's lab coordinates:
//   x = x_gsd + Lx/2, y = y_gsd + Ly/2 (wrapped into [0, Lx) x [0, Ly): float rounding can put
//   a grain just inside the upper edge exactly on it), z = z_gsd + log/z_offset;
//   v = particles/velocity;  w = angmom[1:4] / (2 I), I = moment_inertia[0] of the grain;
//   diameter = particles/diameter (all grains must have the same), K = 4 I / d^2;
//   time, cycle, phase, plate_z, plate_v, amplitude, frequency from the log/ chunks;
//   Lx, Ly from configuration/box (float), or the exact lengths given to set_exact_box().
// Positions, velocities and spins are float precision (GSD stores float32); the log values are
// exact (float64).
//
// What is accepted: GSD file layer 1.x or 2.x (v1.x namelists of 64-byte names, v2.x packed
// names), schema "hoomd" 1.x, any application (a file from another writer reads as long as it
// has the chunks below). Per the hoomd schema, a configuration/ or particles/ chunk missing in
// frame k is taken from frame 0; a missing particles/velocity or angmom reads as zeros,
// particles/diameter as 1, log/z_offset as 0. The log chunks time, cycle, phase, plate_z,
// plate_v, amplitude and frequency are required in every frame (they are the frame's own).
// Numeric chunks of any GSD integer or float type are converted to double.
//
// Errors: every problem (missing file, bad magic, truncated blocks, index entries pointing
// outside the file, unknown types, missing or mis-shaped chunks, frames out of range) throws
// std::runtime_error whose message starts with "gsd: '<path>'" and says which frame and chunk.
//
// The file is opened read-only and kept open; the index is read once by the constructor, so
// frames appended later by a running writer are not seen (open a new reader). Not thread safe.
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/snapshot.hpp"

namespace osc::io {

class GsdReader {
 public:
  // Opens `path` and reads its header, namelist and index. Throws std::runtime_error.
  explicit GsdReader(const std::string& path);
  GsdReader(GsdReader&& o) noexcept;
  GsdReader& operator=(GsdReader&& o) noexcept;
  GsdReader(const GsdReader&) = delete;
  GsdReader& operator=(const GsdReader&) = delete;
  ~GsdReader();

  std::uint64_t frames() const { return frames_; }
  // Frame k (0 <= k < frames()) in lab coordinates (see above).
  Snapshot read(std::uint64_t k) const;
  // configuration/step of frame k (GsdWriter: the caller's step, oscillon: the cycle).
  std::uint64_t step(std::uint64_t k) const;

  // GSD stores the box in float32. When the exact box lengths are known (config.toml), read()
  // uses them for Snapshot::Lx, Ly and to undo the centring offset; each frame's box must then
  // equal them rounded to float, else read() throws.
  void set_exact_box(double Lx, double Ly) { exact_box_ = std::pair{Lx, Ly}; }

  const std::string& path() const { return path_; }
  const std::string& application() const { return application_; }
  const std::string& schema() const { return schema_; }
  std::uint32_t gsd_version() const { return gsd_version_; }        // (major << 16) | minor
  std::uint32_t schema_version() const { return schema_version_; }  // (major << 16) | minor
  // True when frame k (or, failing that, frame 0) has a chunk of that name.
  bool has_chunk(std::uint64_t k, const std::string& name) const;

 private:
  struct Entry {
    std::uint64_t frame = 0, N = 0;
    std::int64_t location = 0;
    std::uint32_t M = 0;
    std::uint16_t id = 0;
    std::uint8_t type = 0;
  };
  [[noreturn]] void fail(const std::string& why) const;
  const Entry* find(std::uint64_t frame, const std::string& name) const;  // exact frame only
  const Entry* find_or_initial(std::uint64_t frame, const std::string& name) const;
  std::vector<double> values(const Entry& e) const;  // converted to double
  double scalar(std::uint64_t frame, const std::string& name) const;  // required, 1 value

  int fd_ = -1;
  std::string path_;
  std::string application_, schema_;
  std::uint32_t gsd_version_ = 0, schema_version_ = 0;
  std::uint64_t file_size_ = 0;
  std::vector<std::string> names_;
  std::unordered_map<std::string, std::uint16_t> ids_;
  std::vector<Entry> entries_;               // sorted by frame
  std::vector<std::uint64_t> frame_begin_;   // entries of frame k: [frame_begin_[k], [k+1])
  std::uint64_t frames_ = 0;
  std::optional<std::pair<double, double>> exact_box_;
};

}  // namespace osc::io
