// The triangles of one leaf as the traversals store them (octree leaves and BVH leaves alike).
//
// The paper's array 2 lists triangle references in leaf order (§3); octrace stores each leaf's
// run transposed: a leaf whose n references start at reference r keeps coordinate c (0..8 =
// v0.xyz v1.xyz v2.xyz) of its i-th triangle at coords[9 r + c n + i], and that triangle's index
// in the mesh at prims[r + i]. Same 40 bytes per reference, but a lane test loads one coordinate
// of eight triangles with one load instead of a gather (measured on the Bunny's leaves: 37.6 ->
// 22.5 ns per leaf; docs/results.md).
#pragma once
#include <cstdint>

#include "config.h"
#include "triangle.h"

namespace octrace {

struct TriangleRun {
  const float* coords = nullptr;    ///< 9 n floats, coordinate-major
  const uint32_t* prims = nullptr;  ///< n mesh indices
  uint32_t n = 0;

  OCTRACE_HD float coordinate(int c, uint32_t i) const { return read_only(coords + c * n + i); }
  OCTRACE_HD Triangle operator[](uint32_t i) const {
    Triangle t;
    Vec3* v[3] = {&t.v0, &t.v1, &t.v2};
    for (int c = 0; c < 9; ++c) (*v[c / 3])[c % 3] = coordinate(c, i);
    t.prim = read_only(prims + i);
    return t;
  }
};

/// Coordinate c of reference i of `run` in the octree's local frame (root = [0,1]^3), in
/// double: what the derived bounds and slabs use. Times `inv_size` = 1 / root size rather than
/// divided by the size: a division per coordinate (63 million for the Dragon) was most of an
/// .oct's load time; the product is within one double rounding of the quotient, far below the
/// 2^-16 pad of everything derived from it.
OCTRACE_HD inline double local_coordinate(const TriangleRun& run, int c, uint32_t i, Vec3 root_lo, double inv_size) {
  return (static_cast<double>(run.coordinate(c, i)) - root_lo[c % 3]) * inv_size;
}

/// The run of n references starting at reference `first`.
OCTRACE_HD inline TriangleRun triangle_run(const float* coords, const uint32_t* prims, uint32_t first, uint32_t n) {
  return {coords + 9ull * first, prims + first, n};
}

/// Builders: stores `t` as reference i of the run of n references at (coords, prims).
inline void store_in_run(float* coords, uint32_t* prims, uint32_t n, uint32_t i, const Triangle& t) {
  const Vec3* v[3] = {&t.v0, &t.v1, &t.v2};
  for (int c = 0; c < 9; ++c) coords[c * n + i] = (*v[c / 3])[c % 3];
  prims[i] = t.prim;
}

}  // namespace octrace
