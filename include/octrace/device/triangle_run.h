// The triangles of one leaf as the traversals read them (octree leaves and BVH leaves alike).
//
// The paper's array 2 lists triangle references in leaf order (§3). octrace keeps, per leaf,
// one block of 32-bit words in an array of all leaves' blocks: a header, the leaf's n mesh
// indices, then its triangles as corners into the leaf's own vertices, which its triangles
// share (a mesh's triangles share most vertices: 13 per leaf of 14 triangles on the Dragon):
//
//   header               V | kWideLeaf: V vertices; kWideLeaf set: no shared corners
//   prims[n]             mesh index of each reference
//   corners[n]           three 10-bit vertex numbers (absent in a wide leaf)
//   vertices[3 V]        x y z of each vertex, floats
//
// A leaf whose triangles need more than 1024 vertices (a fan at the deepest level), or share
// none (a soup), is wide: each reference keeps its own three vertices, V = 3 n. The array ends with one pad word, so
// that a vertex may be read as four floats. Against one copy of every triangle per reference
// (40 bytes a reference, 95 a triangle on the Dragon), the Dragon's triangles take 40 MB (23 of
// vertices, 8 of corners, 8 of mesh indices) instead of 83, and a leaf's lie in about 5 cache
// lines instead of 9 (docs/results.md, issue 13).
#pragma once
#include <cstdint>

#include "config.h"
#include "triangle.h"

namespace octrace {

OCTRACE_ISA_BEGIN
namespace leaf_block {
constexpr uint32_t kWideLeaf = 1u << 31;  ///< header flag: no corners, three vertices per reference
constexpr uint32_t kMaxVertices = 1024;   ///< a narrow leaf's vertices (10-bit corners)
constexpr uint32_t kCornerBits = 10, kCornerMask = kMaxVertices - 1;
/// Words of a block with n references and v vertices (wide: v = 3 n, no corners).
OCTRACE_HD inline uint64_t words(uint32_t n, uint32_t v, bool wide) { return n == 0 ? 0 : 1ull + n + (wide ? 0 : n) + 3ull * v; }
}  // namespace leaf_block
OCTRACE_ISA_END

struct TriangleRun {
  const uint32_t* prims = nullptr;    ///< n mesh indices
  const uint32_t* corners = nullptr;  ///< n corner words, or null for a wide leaf
  const float* vertices = nullptr;    ///< 3 floats per vertex
  uint32_t n = 0;

  /// The number, among the leaf's vertices, of vertex k (0, 1, 2) of reference i.
  OCTRACE_HD_INLINE uint32_t vertex_number(uint32_t i, int k) const {
    return corners ? (read_only(corners + i) >> (leaf_block::kCornerBits * k)) & leaf_block::kCornerMask : 3 * i + k;
  }
  /// Vertex k of reference i: three floats, followed by at least one more word.
  OCTRACE_HD_INLINE const float* vertex(uint32_t i, int k) const { return vertices + 3 * vertex_number(i, k); }
  OCTRACE_HD_INLINE uint32_t prim(uint32_t i) const { return read_only(prims + i); }
  /// Coordinate c (0..8 = v0.xyz v1.xyz v2.xyz) of reference i.
  OCTRACE_HD_INLINE float coordinate(int c, uint32_t i) const { return read_only(vertex(i, c / 3) + c % 3); }
  OCTRACE_HD_INLINE Triangle operator[](uint32_t i) const {
    Triangle t;
    Vec3* v[3] = {&t.v0, &t.v1, &t.v2};
    for (int k = 0; k < 3; ++k) {
      const float* p = vertex(i, k);
      for (int a = 0; a < 3; ++a) (*v[k])[a] = read_only(p + a);
    }
    t.prim = prim(i);
    return t;
  }
};

OCTRACE_ISA_BEGIN

/// The run of the leaf whose n references' block starts at word `first` of `data`.
OCTRACE_HD inline TriangleRun triangle_run(const uint32_t* data, uint32_t first, uint32_t n) {
  TriangleRun run;
  run.n = n;
  if (n == 0) return run;
  const uint32_t* block = data + first;
  const bool wide = read_only(block) & leaf_block::kWideLeaf;
  run.prims = block + 1;
  run.corners = wide ? nullptr : block + 1 + n;
  run.vertices = reinterpret_cast<const float*>(block + 1 + n + (wide ? 0 : n));
  return run;
}

/// Coordinate c of reference i of `run` in the octree's local frame (root = [0,1]^3), in
/// double: what the derived bounds and slabs use. Times `inv_size` = 1 / root size rather than
/// divided by the size: a division per coordinate (63 million for the Dragon) was most of an
/// .oct's load time; the product is within one double rounding of the quotient, far below the
/// 2^-16 pad of everything derived from it.
OCTRACE_HD inline double local_coordinate(const TriangleRun& run, int c, uint32_t i, Vec3 root_lo, double inv_size) {
  return (static_cast<double>(run.coordinate(c, i)) - root_lo[c % 3]) * inv_size;
}

OCTRACE_ISA_END
}  // namespace octrace
