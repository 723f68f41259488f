// Recomputes an .oct file's checksums over whatever bytes it holds, so that fuzzed files reach
// the structural validation instead of stopping at the checksum. Layout (version 7):
// src/octree/octree_file.cpp (array sizes at 56..87: cell words, triangle words, leaves (no
// array since version 7), cube-map entries; the five checksum slots at 136..175 (the third and
// fourth unused), the header's at 176 over 0..175; after the three arrays, the
// geometry table: counts at 8..23, the checksums of its two arrays at 24..39 and its own at 40
// over 0..39).
#pragma once
#include <cstdint>
#include <cstring>
#include <string>

#include "../src/octree/file_checksum.h"

namespace octrace::fuzz {

inline void fix_checksums(std::string& b) {
  constexpr size_t kHeader = 184, kSums = 136, kHeaderSum = 176;
  if (b.size() < kHeader) return;
  uint64_t sizes[4];  // cell words, triangle words, leaves, cube-map entries
  std::memcpy(sizes, b.data() + 56, 32);
  const uint64_t counts[3] = {sizes[0], sizes[1], sizes[3]};  // the arrays': cells, triangles, cube map
  const uint64_t item[3] = {4, 4, 4};
  const int slot[3] = {0, 1, 4};  // the checksums' places
  size_t pos = kHeader;
  for (int k = 0; k < 3; ++k) {
    if (counts[k] > (b.size() - pos) / item[k]) return;
    const uint64_t sum = file_checksum::of_array(b.data() + pos, counts[k] * item[k]);
    std::memcpy(b.data() + kSums + 8 * slot[k], &sum, 8);
    pos += counts[k] * item[k];
  }
  constexpr size_t kTable = 48;
  if (b.size() - pos >= kTable) {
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
