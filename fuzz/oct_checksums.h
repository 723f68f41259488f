// Recomputes an .oct file's CRCs over whatever bytes it holds, so that fuzzed files reach the
// structural validation instead of stopping at the checksum. Layout (versions 2 and 3):
// src/octree/octree_file.cpp (array sizes at bytes 56..87, the five array CRCs at 136..155, the
// header CRC at 156 over 0..155).
#pragma once
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <string>

namespace octrace::fuzz {

inline void fix_checksums(std::string& b) {
  if (b.size() < 160) return;
  uint64_t counts[4];  // cell words, triangle references, leaves, cube-map entries
  std::memcpy(counts, b.data() + 56, 32);
  const uint64_t sizes[5] = {counts[0], counts[1], counts[1], counts[2], counts[3]};
  const uint64_t item[5] = {4, 36, 4, 16, 4};
  size_t pos = 160;
  for (int k = 0; k < 5; ++k) {
    if (sizes[k] > (b.size() - pos) / item[k]) return;
    const auto crc = static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(b.data() + pos), static_cast<uInt>(sizes[k] * item[k])));
    std::memcpy(b.data() + 136 + 4 * k, &crc, 4);
    pos += sizes[k] * item[k];
  }
  const auto crc = static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(b.data()), 156));
  std::memcpy(b.data() + 156, &crc, 4);
}

}  // namespace octrace::fuzz
