// The `.oct` file's checksums (format version 4): XXH3-64 (Debian's libxxhash-dev, inlined so
// that it is compiled for this CPU's vector width) of each 16 MiB piece of an array, and the
// array's checksum the XXH3-64 of those pieces' checksums in order. The pieces let a loader
// read and check an array on every core at once, each piece while it is still in the cache;
// XXH3 runs at memory speed where zlib's CRC-32 took a third of the Dragon's load (50 ms per
// 100 MB on one core here, against 9). A file is a cache of a build, so corruption is what the
// checksums are for, not an adversary: the structural validation (validate.h) stands behind them.
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

// g++ 12 warns of uninitialized values inside its own AVX-512 intrinsics as xxHash inlines them
// (a known false positive of -Wmaybe-uninitialized); AVX2 runs at the same memory speed.
#define XXH_INLINE_ALL
#if defined(__AVX512F__)
#define XXH_VECTOR XXH_AVX2
#endif
#include <xxhash.h>

namespace octrace::file_checksum {

constexpr uint64_t kPiece = uint64_t{16} << 20;

inline uint64_t of_piece(const void* data, size_t bytes) { return XXH3_64bits(data, bytes); }

/// The array's checksum from its pieces' checksums, in order.
inline uint64_t of_pieces(const std::vector<uint64_t>& pieces) { return XXH3_64bits(pieces.data(), pieces.size() * sizeof(uint64_t)); }

inline size_t piece_count(uint64_t bytes) { return static_cast<size_t>((bytes + kPiece - 1) / kPiece); }

/// The same checksum on one core, for a writer or a test.
inline uint64_t of_array(const void* data, uint64_t bytes) {
  std::vector<uint64_t> pieces(piece_count(bytes));
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t k = 0; k < pieces.size(); ++k) pieces[k] = of_piece(p + k * kPiece, static_cast<size_t>(std::min(kPiece, bytes - k * kPiece)));
  return of_pieces(pieces);
}

}  // namespace octrace::file_checksum
