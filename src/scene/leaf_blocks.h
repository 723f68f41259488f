// Writes the leaf blocks of triangle_run.h (header, mesh indices, corners, shared vertices)
// for leaves given as lists of mesh triangles: the octree's pack and the BVH's build share it.
#pragma once
#include <cstdint>
#include <vector>

#include "octrace/mesh.h"

namespace octrace {

/// Scratch for numbering one leaf's vertices, reused from leaf to leaf: a number per mesh
/// vertex, believed only where the leaf's list of vertices names that vertex back at that
/// number (a sparse set, Briggs and Torczon 1993). So nothing is cleared between leaves and
/// no hash table is probed: a corner is looked up with two loads and no branch (the hash
/// table's probe loop, mispredicted on every new vertex, was half the numbering's time).
///
/// Two bytes a mesh vertex: a narrow leaf's numbers are below 1024 (kMaxVertices); where a
/// leaf has more than 65536 vertices a number wraps, its vertex then reads as new and is listed
/// again, which only makes a count that is already past 1024 larger (the leaf is wide either
/// way, and a wide block lists no numbers).
struct VertexNumbering {
  explicit VertexNumbering(size_t mesh_vertices) : number(mesh_vertices, 0) {}
  /// The bytes one numbering takes for a mesh of this many vertices.
  static size_t bytes(size_t mesh_vertices) { return mesh_vertices * sizeof(uint16_t); }
  std::vector<uint16_t> number;    ///< per mesh vertex: its number in the leaf that named it last
  std::vector<uint32_t> vertices;  ///< the current leaf's mesh vertices by number, then stale words
};

/// One leaf's block, planned: its vertices are the distinct mesh vertices of its triangles,
/// numbered in the order its corners first name them.
class LeafBlock {
 public:
  /// `tris`: n mesh triangle indices (every vertex finite: the builds leave the others out).
  /// `scratch`, made for `mesh`'s vertices, is in use while the block lives.
  LeafBlock(const Mesh& mesh, const uint32_t* tris, uint32_t n, VertexNumbering& scratch);
  uint64_t words() const;
  /// Writes the block's words() words at `out`.
  void write(uint32_t* out) const;

 private:
  const Mesh& mesh_;
  const uint32_t* tris_;
  uint32_t n_;
  VertexNumbering& numbering_;
  uint32_t vertices_ = 0;  ///< the block's vertices: the distinct ones, or three a reference when wide
  bool wide_ = false;
};

}  // namespace octrace
