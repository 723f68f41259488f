// Writes the leaf blocks of triangle_run.h (header, mesh indices, corners, shared vertices)
// for leaves given as lists of mesh triangles: the octree's pack and the BVH's build share it.
#pragma once
#include <cstdint>
#include <vector>

#include "octrace/mesh.h"

namespace octrace {

/// Scratch for numbering one leaf's vertices: a small open-addressing table from mesh vertex
/// to number, sized to the leaf and cleared for each, so that a leaf is numbered in one pass
/// over its corners without a sort; reused from leaf to leaf, it allocates only when a leaf
/// is larger than any before.
struct VertexNumbering {
  std::vector<uint32_t> keys, numbers;  ///< keys: mesh vertex + 1, 0 where empty
  std::vector<uint32_t> vertices;       ///< the current leaf's mesh vertices, by number
  uint32_t mask = 0;
  /// The slot of mesh vertex v: its own, or the empty one where it would go.
  uint32_t slot(uint32_t v) const {
    uint32_t h = (v * 2654435761u) & mask;
    while (keys[h] != 0 && keys[h] != v + 1) h = (h + 1) & mask;
    return h;
  }
};

/// One leaf's block, planned: its vertices are the distinct mesh vertices of its triangles,
/// numbered in the order its corners first name them.
class LeafBlock {
 public:
  /// `tris`: n mesh triangle indices (every vertex finite: the builds leave the others out).
  /// `scratch` is in use while the block lives.
  LeafBlock(const Mesh& mesh, const uint32_t* tris, uint32_t n, VertexNumbering& scratch);
  uint64_t words() const;
  /// Writes the block's words() words at `out`.
  void write(uint32_t* out) const;

 private:
  const Mesh& mesh_;
  const uint32_t* tris_;
  uint32_t n_;
  VertexNumbering& numbering_;
  bool wide_ = false;
};

}  // namespace octrace
