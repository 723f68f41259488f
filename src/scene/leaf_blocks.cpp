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
  // Every number ever stored is below the count of its leaf, so below vertices.size(): the
  // lookup of any vertex reads inside the list, stale words past `count` included.
  if (s.vertices.size() < 3ull * n) s.vertices.resize(3ull * n);
  uint32_t count = 0;
  for (uint32_t i = 0; i < n; ++i) {
    // A leaf's triangles lie all over the mesh: their index triples fetched ahead, the cache
    // misses overlap (they were most of the pack's time).
    if (i + kIndexTriplesAhead < n) __builtin_prefetch(mesh.indices.data() + 3ull * tris[i + kIndexTriplesAhead]);
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = mesh.indices[3ull * tris[i] + k], number = s.number[v];
      const uint32_t known = static_cast<uint32_t>(number < count) & static_cast<uint32_t>(s.vertices[number] == v);
      s.vertices[count] = v;  // a stale word when v is known
      // number if known, else count, in arithmetic: GCC made a branch of `known ? :`, which
      // mispredicts on every new vertex.
      s.number[v] = static_cast<uint16_t>(count + ((number - count) & (0u - known)));
      count += 1u - known;
    }
  }
  // Wide where corners cannot be numbered in 10 bits, and where no vertex is shared (a soup):
  // there the corners would cost a word per reference and save nothing.
  wide_ = count > leaf_block::kMaxVertices || count == 3ull * n;
  vertices_ = wide_ ? 3 * n : count;
}

uint64_t LeafBlock::words() const { return leaf_block::words(n_, vertices_, wide_); }

void LeafBlock::write(uint32_t* out) const {
  if (n_ == 0) return;
  const VertexNumbering& s = numbering_;
  out[0] = vertices_ | (wide_ ? leaf_block::kWideLeaf : 0u);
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
    for (int k = 0; k < 3; ++k) word |= s.number[mesh_.indices[3ull * tris_[i] + k]] << (leaf_block::kCornerBits * k);
    *at++ = word;
  }
  for (uint32_t j = 0; j < vertices_; ++j) put_vertex(s.vertices[j]);
}

}  // namespace octrace
