#pragma once
// GSD trajectory writer (HOOMD-blue's "General Simulation Data" format), written from the
// published GSD file layer specification, version 2.0, and the "hoomd" schema, version 1.4.
// Files open in gsd.hoomd (python3-gsd >= 2.0: gsd.hoomd.open(path, 'rb')), HOOMD and OVITO.
//
// File layout (all integers little endian):
//   header (256 B) | index block | namelist block | data chunks of frame 0 | frame 1 | ...
// * header: magic 0x65DF65DF65DF65DF, index/namelist locations and allocated sizes,
//   schema_version 1.4, gsd_version 2.0, application "oscillon", schema "hoomd".
// * index: 32-byte entries {frame u64, N u64, location i64, M u32, id u16, type u8, flags u8},
//   sorted by (frame, id); the first entry with location 0 ends the list. Preallocated; when
//   full, a block twice as large is written at the end of the file and the header re-pointed.
// * namelist (v2.0 layout): chunk names, each terminated by one 0 byte, packed; the block is a
//   whole number of 64-byte segments and ends in 0 bytes; a name's id is its position.
//
// Crash safety: write_frame() appends all data chunks of the frame, fsyncs, then writes the
// frame's index entries (a new index block when the old one is full), then the header, and
// fsyncs again. A job killed at any point leaves a file whose header and index describe only
// complete, fully written frames (plus, at worst, unreferenced bytes at the end, or a last
// frame whose index entries were only partly written). open_append() repairs both: it drops
// invalid or incomplete trailing frames, zeroes their index slots and truncates the junk.
// "Incomplete" means lacking one of the chunks write_frame() writes, so open_append() only
// accepts files whose header names the application "oscillon", and assumes every frame in
// them was written by GsdWriter.
//
// Per frame chunks (hoomd schema names; GSD types):
//   configuration/step        uint64 1x1   the caller's step counter (e.g. events or frames)
//   configuration/dimensions  uint8  1x1   3
//   configuration/box         float  6x1   (Lx, Ly, Lz, 0, 0, 0)
//   particles/N               uint32 1x1   number of grains
//   particles/position        float  Nx3   see "coordinates" below            [sigma]
//   particles/velocity        float  Nx3   lab-frame velocity                 [sqrt(g sigma)]
//   particles/angmom          float  Nx4   HOOMD angular-momentum quaternion P = 2 q x (0, S)
//                                          with S = I w the angular momentum in the body
//                                          frame; with identity orientation q = (1,0,0,0):
//                                          P = (0, 2 I wx, 2 I wy, 2 I wz)
//   particles/moment_inertia  float  Nx3   (I, I, I), I = K d^2 / 4 (unit grain mass)
//   particles/diameter        float  Nx1   d (Snapshot::diameter)
//   particles/orientation     float  Nx4   (1, 0, 0, 0): grains are spheres, orientation is not
//                                          tracked
//   log/time, log/cycle, log/phase, log/plate_z, log/plate_v, log/amplitude, log/frequency,
//   log/z_offset              double 1x1   Snapshot fields (cycle as a double, exact < 2^53)
// Per-particle chunks are omitted in frames with N = 0 (GSD chunks need N >= 1).
//
// Coordinates: GSD/HOOMD boxes are periodic in every direction and centred on the origin,
// [-L/2, L/2) per axis. oscillon's lab frame has x in [0, Lx), y in [0, Ly) and z the absolute
// lab height (the plate's mid-position is z = 0, grains rest on the plate near z ~ d/2). The
// file stores
//     x_gsd = x - Lx/2,   y_gsd = y - Ly/2,   z_gsd = z - z_offset,   z_offset = 0,
// i.e. z in the file IS the absolute lab height, and the box is centred on the plate's
// mid-plane. z is not periodic in the simulation; the box height Lz is only chosen large enough
// that every grain and the plate lie inside the box:
//     Lz = max(10, 2 (max_i |z_i| + d), 2 (A + d)), rounded up to a multiple of 10 sigma,
// and never decreases within a file (open_append continues from the last frame's Lz), so the
// box does not flicker between frames. The offset is written to log/z_offset in every frame;
// readers recover lab coordinates as x = x_gsd + box[0]/2, y = y_gsd + box[1]/2,
// z = z_gsd + log/z_offset.
//
// Not thread safe; one writer per file.
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/snapshot.hpp"

namespace osc::io {

class GsdWriter {
 public:
  // Creates (or truncates) `path` and writes an empty GSD file: header, index, namelist.
  static GsdWriter create(const std::string& path);
  // Reopens a file written by GsdWriter to append frames. Damage after the last complete frame
  // (a killed job) is repaired first; see the header comment. Throws std::runtime_error if the
  // file is not a GSD 2.x hoomd-schema file or its header/namelist are unreadable.
  // keep_frames: also drop every frame from that one on (a run resumed from a checkpoint that
  // precedes them).
  static GsdWriter open_append(const std::string& path,
                               std::uint64_t keep_frames = ~std::uint64_t{0});

  GsdWriter(GsdWriter&& o) noexcept;
  GsdWriter& operator=(GsdWriter&& o) noexcept;
  GsdWriter(const GsdWriter&) = delete;
  GsdWriter& operator=(const GsdWriter&) = delete;
  ~GsdWriter();  // closes the file (every frame is already durable)

  // Appends one frame (see the chunk table above). s.r must hold N positions; s.v and s.w must
  // hold N vectors or be empty (written as zeros). Throws std::invalid_argument on inconsistent
  // sizes, std::runtime_error on I/O errors.
  void write_frame(const Snapshot& s, std::uint64_t step);

  std::uint64_t frames() const { return frames_; }  // complete frames in the file
  double box_lz() const { return lz_; }             // current box height [sigma]
  const std::string& path() const { return path_; }
  void close();

  // Number of index entries written before the index block must be moved (tests use it).
  static constexpr std::uint64_t kInitialIndexEntries = 512;

 private:
  GsdWriter() = default;
  std::uint16_t name_id(const std::string& name);  // adds the name if missing
  void write_namelist();                           // after adding names
  void write_header();
  void sync();
  void recover(std::uint64_t keep_frames);  // open_append's repair; reads the file state

  int fd_ = -1;
  std::string path_;
  // Header state.
  std::uint64_t index_location_ = 0;
  std::uint64_t index_allocated_ = 0;     // entries
  std::uint64_t namelist_location_ = 0;
  std::uint64_t namelist_allocated_ = 0;  // 64-byte segments
  std::uint32_t schema_version_ = 0;
  std::uint32_t gsd_version_ = 0;
  std::string application_;
  // Names and their ids (position in the namelist).
  std::vector<std::string> names_;
  std::unordered_map<std::string, std::uint16_t> ids_;
  bool namelist_dirty_ = false;
  // Index and data.
  std::uint64_t entries_ = 0;   // used index entries
  std::uint64_t frames_ = 0;    // complete frames
  std::uint64_t end_ = 0;       // logical end of file: next data goes here
  double lz_ = 0.0;             // box height, non-decreasing
};

}  // namespace osc::io
