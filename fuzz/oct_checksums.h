// Recomputes an .oct file's checksums over whatever bytes it holds, so that fuzzed files reach
// the structural validation instead of stopping at the checksum. Layout (versions 4 and 5):
// src/octree/octree_file.cpp (array sizes at bytes 56..87, the five array checksums at 136..175,
// the header's at 176 over 0..175; in version 5, after the arrays, the geometry table: counts at
// 8..23, the checksums of its two arrays at 24..39 and its own at 40 over 0..39).
#pragma once
#include <cstdint>
#include <cstring>
#include <string>

#include "../src/octree/file_checksum.h"

namespace octrace::fuzz {

inline void fix_checksums(std::string& b) {
  constexpr size_t kHeader = 184, kSums = 136, kHeaderSum = 176;
  if (b.size() < kHeader) return;
  uint64_t counts[4];  // cell words, triangle references, leaves, cube-map entries
  std::memcpy(counts, b.data() + 56, 32);
  const uint64_t sizes[5] = {counts[0], counts[1], counts[1], counts[2], counts[3]};
  const uint64_t item[5] = {4, 36, 4, 16, 4};
  size_t pos = kHeader;
  for (int k = 0; k < 5; ++k) {
    if (sizes[k] > (b.size() - pos) / item[k]) return;
    const uint64_t sum = file_checksum::of_array(b.data() + pos, sizes[k] * item[k]);
    std::memcpy(b.data() + kSums + 8 * k, &sum, 8);
    pos += sizes[k] * item[k];
  }
  constexpr size_t kTable = 48;
  if (b[8] == 5 && b.size() - pos >= kTable) {
    uint64_t entries[2];  // geometries, face entries
    std::memcpy(entries, b.data() + pos + 8, 16);
    size_t at = pos + kTable;
    for (int k = 0; k < 2; ++k) {
      if (entries[k] > (b.size() - at) / 4) break;
      const uint64_t sum = file_checksum::of_array(b.data() + at, entries[k] * 4);
      std::memcpy(b.data() + pos + 24 + 8 * k, &sum, 8);
      at += entries[k] * 4;
    }
    const uint64_t sum = file_checksum::of_piece(b.data() + pos, 40);
    std::memcpy(b.data() + pos + 40, &sum, 8);
  }
  const uint64_t sum = file_checksum::of_piece(b.data(), kHeaderSum);
  std::memcpy(b.data() + kHeaderSum, &sum, 8);
}

}  // namespace octrace::fuzz
