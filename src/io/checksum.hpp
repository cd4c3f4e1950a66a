#pragma once
// CRC-32 (IEEE 802.3, the polynomial of zlib and PNG): detects every burst
// error up to 32 bits, so any bit flip or short run of damaged bytes in a
// checkpoint or a results copy.
#include <cstdint>
#include <string_view>

namespace osc::io {

std::uint32_t crc32(std::string_view bytes, std::uint32_t crc = 0);

}  // namespace osc::io
