#pragma once
// Constants of the GSD file layer specification shared by the writer (gsd.cpp) and the reader
// (gsd_reader.cpp).
#include <cstdint>

namespace osc::io::gsd_format {

constexpr std::uint64_t kMagic = 0x65DF65DF65DF65DFULL;
constexpr std::uint64_t kHeaderSize = 256;
constexpr std::uint64_t kEntrySize = 32;
constexpr std::uint64_t kNameSegment = 64;  // v2 namelist segments; v1 name entries

// GSD element types.
enum GsdType : std::uint8_t {
  kUint8 = 1, kUint16 = 2, kUint32 = 3, kUint64 = 4,
  kInt8 = 5, kInt16 = 6, kInt32 = 7, kInt64 = 8,
  kFloat = 9, kDouble = 10, kCharacter = 11,
};

constexpr std::uint64_t sizeof_type(std::uint8_t t) {
  switch (t) {
    case kUint8: case kInt8: case kCharacter: return 1;
    case kUint16: case kInt16: return 2;
    case kUint32: case kInt32: case kFloat: return 4;
    case kUint64: case kInt64: case kDouble: return 8;
    default: return 0;
  }
}

}  // namespace osc::io::gsd_format
