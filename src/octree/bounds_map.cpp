// The scene bounds' cube map. Most rays of a frame meet the triangles' bounds well after the
// root's face (the root is their bounding cube, enlarged), and the walk begins there
// (start_walk in traverse_octree.h). Finding that leaf by the Morton search cost the Bunny's
// primary frame about 4% (docs/results.md). The paper's answer for the root's faces (§4.1)
// works on these faces too, with a grid aligned to the octree's, so that a leaf no finer than
// the grid covers whole texels.
#include "bounds_map.h"

#include <algorithm>
#include <cmath>

namespace octrace {

namespace {

// The grid's level: the coarsest at which leaves no finer than it cover all but 2^-10 of the
// faces' area (measured: levels 7, 8 and 6 on the Bunny, the Dragon and the built-in 351k, all
// at 99.6% or more), and at most 2^9 per root side, as the root's map.
constexpr uint32_t kMaxLevel = 9;
constexpr double kUncovered = 1.0 / 1024;

int axis_b(int face) { return (face / 2 + 1) % 3; }
int axis_c(int face) { return (face / 2 + 2) % 3; }

uint32_t level_of(const LeafBox& b) { return static_cast<uint32_t>(-std::ilogb(b.size)); }

double overlap(float lo, float size, float a, float b) { return std::max(0.0, std::min<double>(lo + size, b) - std::max<double>(lo, a)); }

/// x clamped to [0, 1], and NaN to 0: the bounds of a damaged file's triangles may be anything.
float unit_clamped(float x) { return x >= 0.0f ? (x <= 1.0f ? x : 1.0f) : 0.0f; }

/// Grid coordinates of the first texel and the texel count that [lo, hi] of [0,1] meets.
void texel_range(float lo, float hi, float res, uint32_t& first, uint32_t& count) {
  const uint32_t top = static_cast<uint32_t>(res) - 1u;
  first = std::min(static_cast<uint32_t>(unit_clamped(lo) * res), top);
  count = std::max(std::min(static_cast<uint32_t>(unit_clamped(hi) * res), top), first) - first + 1u;
}

}  // namespace

void derive_bounds_map(OctreeData& o) {
  o.bounds_map.clear();
  o.bounds_level = 0;
  for (BoundsFace& f : o.bounds_faces) f = BoundsFace{};
  if (o.references == 0 || o.leaf_count == 0) return;
  auto plane_of = [&](int face) { return face & 1 ? o.scene_hi[face >> 1] : o.scene_lo[face >> 1]; };
  // The faces' area by the level of the leaves that hold it (each point once: boxes half-open
  // along the face's axis).
  double by_level[32] = {}, area = 0;
  for (int face = 0; face < 6; ++face) {
    const int b = axis_b(face), c = axis_c(face);
    area += (double{o.scene_hi[b]} - o.scene_lo[b]) * (double{o.scene_hi[c]} - o.scene_lo[c]);
  }
  for (size_t i = 0; i < o.leaf_count; ++i) {
    const LeafBox box = record_box(o.cells.data() + o.leaf_cells[i]);
    for (int face = 0; face < 6; ++face) {
      const int a = face / 2, b = axis_b(face), c = axis_c(face);
      const float plane = plane_of(face);
      if (!(box.lo[a] <= plane && plane < box.lo[a] + box.size)) continue;
      by_level[std::min<uint32_t>(level_of(box), 31)] +=
          overlap(box.lo[b], box.size, o.scene_lo[b], o.scene_hi[b]) * overlap(box.lo[c], box.size, o.scene_lo[c], o.scene_hi[c]);
    }
  }
  uint32_t level = 0;
  for (double covered = by_level[0]; level < kMaxLevel && covered < (1.0 - kUncovered) * area; covered += by_level[++level]) {
  }
  o.bounds_level = level;
  const float res = static_cast<float>(1u << level);
  uint64_t texels = 0;
  for (int face = 0; face < 6; ++face) {
    BoundsFace& f = o.bounds_faces[face];
    texel_range(o.scene_lo[axis_b(face)], o.scene_hi[axis_b(face)], res, f.lo[0], f.n[0]);
    texel_range(o.scene_lo[axis_c(face)], o.scene_hi[axis_c(face)], res, f.lo[1], f.n[1]);
    f.first = static_cast<uint32_t>(texels);
    texels += uint64_t{f.n[0]} * f.n[1];
  }
  o.bounds_map.assign(texels, kNoCell);
  // A leaf that meets a face's plane (closed box: either of two leaves that share the plane
  // will do) and is no finer than the grid covers whole texels there. Texels of finer leaves
  // stay kNoCell.
  for (size_t i = 0; i < o.leaf_count; ++i) {
    const LeafBox box = record_box(o.cells.data() + o.leaf_cells[i]);
    if (level_of(box) > level) continue;
    for (int face = 0; face < 6; ++face) {
      const int a = face / 2, b = axis_b(face), c = axis_c(face);
      const float plane = plane_of(face);
      if (!(box.lo[a] <= plane && plane <= box.lo[a] + box.size)) continue;
      const BoundsFace& f = o.bounds_faces[face];
      // Dyadic corners on a dyadic grid: these products are whole numbers.
      auto span = [&](int axis, int k, int64_t& from, int64_t& to) {
        from = std::max<int64_t>(static_cast<int64_t>(box.lo[axis] * res) - f.lo[k], 0);
        to = std::min<int64_t>(static_cast<int64_t>((box.lo[axis] + box.size) * res) - f.lo[k], f.n[k]);
      };
      int64_t x0, x1, y0, y1;
      span(b, 0, x0, x1);
      span(c, 1, y0, y1);
      for (int64_t y = y0; y < y1; ++y)
        for (int64_t x = x0; x < x1; ++x) o.bounds_map[f.first + static_cast<uint64_t>(y) * f.n[0] + static_cast<uint64_t>(x)] = o.leaf_cells[i];
    }
  }
}

}  // namespace octrace
