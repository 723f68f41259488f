#include "leaf_blocks.h"

#include <algorithm>
#include <cstring>

#include "octrace/device/triangle_run.h"

namespace octrace {

namespace {
constexpr uint32_t kIndexTriplesAhead = 4;
}  // namespace

LeafBlock::LeafBlock(const Mesh& mesh, const uint32_t* tris, uint32_t n, VertexNumbering& scratch)
    : mesh_(mesh), tris_(tris), n_(n), numbering_(scratch) {
  VertexNumbering& s = numbering_;
  size_t size = 16;
  while (size < 6ull * n) size *= 2;  // at most half full
  s.keys.assign(size, 0);
  s.numbers.resize(size);
  s.mask = static_cast<uint32_t>(size - 1);
  s.vertices.clear();
  for (uint32_t i = 0; i < n; ++i) {
    // A leaf's triangles lie all over the mesh: their index triples fetched ahead, the cache
    // misses overlap (they were most of the pack's time).
    if (i + kIndexTriplesAhead < n) __builtin_prefetch(mesh.indices.data() + 3ull * tris[i + kIndexTriplesAhead]);
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = mesh.indices[3ull * tris[i] + k], h = s.slot(v);
      if (s.keys[h] != 0) continue;
      s.keys[h] = v + 1;
      s.numbers[h] = static_cast<uint32_t>(s.vertices.size());
      s.vertices.push_back(v);
    }
  }
  // Wide where corners cannot be numbered in 10 bits, and where no vertex is shared (a soup):
  // there the corners would cost a word per reference and save nothing.
  wide_ = s.vertices.size() > leaf_block::kMaxVertices || s.vertices.size() == 3ull * n;
}

uint64_t LeafBlock::words() const {
  return leaf_block::words(n_, wide_ ? 3 * n_ : static_cast<uint32_t>(numbering_.vertices.size()), wide_);
}

void LeafBlock::write(uint32_t* out) const {
  if (n_ == 0) return;
  const VertexNumbering& s = numbering_;
  const auto v = static_cast<uint32_t>(wide_ ? 3 * n_ : s.vertices.size());
  out[0] = v | (wide_ ? leaf_block::kWideLeaf : 0u);
  std::copy(tris_, tris_ + n_, out + 1);
  uint32_t* at = out + 1 + n_;
  auto put_vertex = [&](uint32_t mesh_vertex) {  // floats as bits: the block is an array of words
    std::memcpy(at, mesh_.positions.data() + 3ull * mesh_vertex, 3 * sizeof(float));
    at += 3;
  };
  if (wide_) {
    for (uint32_t i = 0; i < n_; ++i)
      for (int k = 0; k < 3; ++k) put_vertex(mesh_.indices[3ull * tris_[i] + k]);
    return;
  }
  for (uint32_t i = 0; i < n_; ++i) {
    uint32_t word = 0;
    for (int k = 0; k < 3; ++k) word |= s.numbers[s.slot(mesh_.indices[3ull * tris_[i] + k])] << (leaf_block::kCornerBits * k);
    *at++ = word;
  }
  for (uint32_t mesh_vertex : s.vertices) put_vertex(mesh_vertex);
}

}  // namespace octrace
