// The tile descent: see tile_descent.h for why and what it guarantees.
#include "tile_descent.h"

#if OCTRACE_TILE_DESCENT

#include "host_leaf.h"
#include "lane_types.h"
#include "triangle_lanes.h"

namespace octrace {
OCTRACE_ISA_BEGIN

namespace {

/// The rays of one register in the local frame (root = [0,1]^3), t in the rays' own units.
template <class W>
struct Tile {
  static constexpr int kN = W::kWidth;
  alignas(64) float org[3][kN];
  alignas(64) float dir[3][kN];
  alignas(64) float inv[3][kN];
  alignas(64) float tmin[kN];
  alignas(64) float stop[kN];  ///< tmax, or just above the nearest hit so far (float_at_least)
  alignas(64) uint32_t octant[kN];  ///< bit a set where the direction falls on axis a
  Nearest best[kN];
  RayShear shear[kN];  ///< made when the lane first tests a triangle: most rays of a frame never do
  int sheared = 0;
  RayStats stats[kN];
};

/// A cube waiting to be entered by the lanes of `mask`.
struct Pending {
  uint32_t ref;
  float lo[3];
  float size;
  int mask;
};

/// The smallest direction component kept, relative to the largest (the walk's tilt, vec.h):
/// 1 / d stays finite, and the line moves by 2^-60 of its length, far inside the pad.
constexpr float kTilt = 8.6736174e-19f;  // 2^-60
/// Directions whose largest component (over the root size) lies outside [2^-20, 2^20], and
/// origins farther than kFarOrigin, take the one-ray walk, which handles them in double.
constexpr float kSmallest = 9.5367432e-7f, kLargest = 1048576.0f;

/// Sets lanes [0, n) from rays[0, n), in lanes (start_lanes.cpp gathers them the same way).
/// Returns the lanes that descend; the others must take the one-ray walk.
template <class W>
int set_lanes(const OctreeView& v, const Ray* rays, int n, const int32_t* skip, size_t first, Tile<W>& s) {
  using F = lanes::Float<W>;
  using U = lanes::Uint<W>;
  using M = lanes::Mask<W>;
  const M used = M::of_bits(static_cast<int>((1u << n) - 1u));
  const U at = U(W::lane_index()) << 3;  // field k of ray l is word 8 l + k
  const float* base = &rays[0].org.x;
  auto finite = [](F x) { return abs_f(x) < F(kInf); };  // false for NaN and inf
  const F tmin = gather(used, base + 3, at), tmax = gather(used, base + 7, at);
  M ok = used & finite(tmin) & !(tmin > tmax), nonzero = M::of_bits(0);
  F o[3], d[3], big(0.0f), far(0.0f);
  for (int a = 0; a < 3; ++a) {
    const F org = gather(used, base + a, at), dir = gather(used, base + 4 + a, at);
    ok = ok & finite(org) & finite(dir);
    nonzero = nonzero | (dir > F(0.0f)) | (dir < F(0.0f));
    o[a] = (org - F(v.root_lo[a])) / F(v.root_size);
    d[a] = dir / F(v.root_size);
    big = max_f(big, abs_f(d[a]));
    far = max_f(far, abs_f(o[a]));
  }
  ok = ok & nonzero & !(big < F(kSmallest)) & !(big > F(kLargest)) & !(far > F(kFarOrigin));
  const F tilt = F(kTilt) * big;
  U octant(0u);
  for (int a = 0; a < 3; ++a) {
    const F t = select(abs_f(d[a]) < tilt, select(d[a] < F(0.0f), F(0.0f) - tilt, tilt), d[a]);
    o[a].store(s.org[a]);
    t.store(s.dir[a]);
    (F(1.0f) / t).store(s.inv[a]);
    octant = octant | masked(t < F(0.0f), U(1u << a));
  }
  tmin.store(s.tmin);
  tmax.store(s.stop);
  octant.store(s.octant);
  const int lanes = ok.bits();
  for (int m = lanes; m; m &= m - 1) {
    const int l = __builtin_ctz(static_cast<unsigned>(m));
    s.best[l] = Nearest{};
    s.best[l].skip = skip_of(skip, first + l);
    s.stats[l] = RayStats{};
  }
  s.sheared = 0;
  return lanes;
}

/// The lanes of `lanes`, all of one octant (`flip`), down the hierarchy, front to back.
template <Query Q, class W>
void descend(const OctreeView& v, const Ray* rays, Tile<W>& s, int lanes, uint32_t flip) {
  using F = lanes::Float<W>;
  F o[3], d[3], inv[3];
  for (int a = 0; a < 3; ++a) o[a] = F::load(s.org[a]), d[a] = F::load(s.dir[a]), inv[a] = F::load(s.inv[a]);
  const F tmin = F::load(s.tmin);
  // The cubes' pad, that of the triangle references (misses_slab): every point of a triangle
  // lies in the closed box of a leaf that references it, and each lane's line, computed in
  // float, lies within about 40 * 2^-24 of the ray's (coordinates below kFarOrigin + 1).
  const F pad(1.0f / (1 << 18));
  constexpr int kDepth = 8 * 24;  // seven siblings waiting per level, 21 levels at most
  Pending stack[kDepth];
  int top = 0;
  stack[top++] = Pending{v.root_ref, {0.0f, 0.0f, 0.0f}, 1.0f, lanes};
  int alive = lanes;  // any-hit lanes leave once they have a hit
  while (top) {
    const Pending e = stack[--top];
    int mask = e.mask & alive;
    if (!mask) continue;
    if (e.ref & kLeafRef) {
      // Its cube was tested before it was pushed, but nearer hits may have been found since.
      F t_in = tmin, t_out = F::load(s.stop);
      for (int a = 0; a < 3; ++a) {
        const F low = (F(e.lo[a]) - pad - o[a]) * inv[a], high = (F(e.lo[a] + e.size) + pad - o[a]) * inv[a];
        t_in = max_f(t_in, min_f(low, high));
        t_out = min_f(t_out, max_f(low, high));
      }
      mask &= (!(t_in > t_out)).bits();
      if (!mask) continue;
      const uint32_t* rec = v.cells + (e.ref & ~kLeafRef);
      const uint32_t leaf = rec[cell::kLeafIndex];
      const LeafBox& box = v.boxes[leaf];
      const LeafSlab& slab = v.slabs[leaf];
      const F lo[3] = {F(box.lo[0]), F(box.lo[1]), F(box.lo[2])}, n[3] = {F(slab.n[0]), F(slab.n[1]), F(slab.n[2])};
      for (int m = mask; m; m &= m - 1) s.stats[__builtin_ctz(static_cast<unsigned>(m))].cell();
      mask &= (!misses_slab(o, d, inv, lo, F(box.size), n, F(slab.lo), F(slab.hi))).bits();
      if (!mask) continue;
      const TriangleRun run = v.leaf_triangles(rec);
      for (int m = mask; m; m &= m - 1) {
        const int l = __builtin_ctz(static_cast<unsigned>(m));
        if (!(s.sheared >> l & 1)) s.shear[l] = make_shear(rays[l]), s.sheared |= 1 << l;
        if (!intersect_leaf<Q>(s.shear[l], run, rays[l], s.best[l], s.stats[l])) continue;
        if (Q == Query::Any) alive &= ~(1 << l);
        else s.stop[l] = min_f(rays[l].tmax, float_at_least(s.best[l].t));
      }
      continue;
    }
    // An inner cube: each lane's stretch through each of its octants, from the four planes per
    // axis that bound the padded octants (low - pad, middle -+ pad, high + pad); the octants
    // in an order every lane's line crosses them in (each axis's near half first), pushed so
    // that the nearest is entered first.
    const float half = 0.5f * e.size;
    F near[3][2], far[3][2];
    for (int a = 0; a < 3; ++a) {
      const float mid = e.lo[a] + half;
      const F t0 = (F(e.lo[a]) - pad - o[a]) * inv[a], t1 = (F(mid) - pad - o[a]) * inv[a];
      const F t2 = (F(mid) + pad - o[a]) * inv[a], t3 = (F(e.lo[a] + e.size) + pad - o[a]) * inv[a];
      near[a][0] = min_f(t0, t2), far[a][0] = max_f(t0, t2);
      near[a][1] = min_f(t1, t3), far[a][1] = max_f(t1, t3);
    }
    const F stop = F::load(s.stop);
    const HierarchyNode& node = v.nodes[e.ref];
    int enters[8];  // first every octant's lanes (independent chains), then the pushes
    for (int k = 0; k < 8; ++k) {
      const uint32_t c = static_cast<uint32_t>(k) ^ flip;
      const int x = c & 1u, y = (c >> 1) & 1u, z = (c >> 2) & 1u;
      const F t_in = max_f(max_f(tmin, near[0][x]), max_f(near[1][y], near[2][z]));
      const F t_out = min_f(min_f(stop, far[0][x]), min_f(far[1][y], far[2][z]));
      enters[k] = node.child[c] == kNoCell ? 0 : mask & (!(t_in > t_out)).bits();
    }
    for (int k = 7; k >= 0; --k) {
      const uint32_t c = static_cast<uint32_t>(k) ^ flip;
      // Written whatever the verdict, kept only where some lane enters: no branch to mispredict.
      stack[top] = Pending{node.child[c], {e.lo[0] + ((c & 1u) ? half : 0.0f), e.lo[1] + ((c & 2u) ? half : 0.0f), e.lo[2] + ((c & 4u) ? half : 0.0f)},
                           half, enters[k]};
      top += enters[k] != 0;
    }
  }
}

template <Query Q, class W>
void tiles(const OctreeView& v, const Ray* rays, Hit* hits, RayStats* stats, size_t begin, size_t end, const int32_t* skip) {
  constexpr int kN = W::kWidth;
  Tile<W> s;
  for (size_t first = begin; first < end; first += kN) {
    const int n = static_cast<int>(end - first < kN ? end - first : kN);
    const Ray* r = rays + first;
    // The rays stream through once, 32 bytes each: fetched two registers ahead of their use.
    for (int k = 0; k < kN; k += 2) __builtin_prefetch(r + 2 * kN + k);
    int descending = v.root_ref == kNoCell ? 0 : set_lanes(v, r, n, skip, first, s);
    for (int l = 0; l < n; ++l) {
      if (descending >> l & 1) continue;
      RayStats one;
      hits[first + l] = v.root_ref == kNoCell ? Hit{} : trace_octree<Q, RayStats, HostLeaf>(v, r[l], one, skip_of(skip, first + l));
      if (stats) stats[first + l] = v.root_ref == kNoCell ? RayStats{} : one;
    }
    const int all = descending;
    while (descending) {  // one descent per octant among the lanes
      const uint32_t flip = s.octant[__builtin_ctz(static_cast<unsigned>(descending))];
      int same = 0;
      for (int m = descending; m; m &= m - 1) {
        const int l = __builtin_ctz(static_cast<unsigned>(m));
        if (s.octant[l] == flip) same |= 1 << l;
      }
      descend<Q>(v, r, s, same, flip);
      descending &= ~same;
    }
    for (int m = all; m; m &= m - 1) {
      const int l = __builtin_ctz(static_cast<unsigned>(m));
      hits[first + l] = s.best[l].hit;
      if (stats) stats[first + l] = s.stats[l];
    }
  }
}

}  // namespace

template <Query Q, int Width>
void trace_octree_tiles(const OctreeView& v, const Ray* rays, Hit* hits, RayStats* stats, size_t begin, size_t end, const int32_t* skip) {
#if OCTRACE_LANES16
  static_assert(Width == 16, "the width of this instruction set");
  tiles<Q, lanes::Ops16>(v, rays, hits, stats, begin, end, skip);
#else
  static_assert(Width == 8, "the width of this instruction set");
  tiles<Q, lanes::Ops8>(v, rays, hits, stats, begin, end, skip);
#endif
}

#if OCTRACE_LANES16
template void trace_octree_tiles<Query::Closest, 16>(const OctreeView&, const Ray*, Hit*, RayStats*, size_t, size_t, const int32_t*);
template void trace_octree_tiles<Query::Any, 16>(const OctreeView&, const Ray*, Hit*, RayStats*, size_t, size_t, const int32_t*);
#else
template void trace_octree_tiles<Query::Closest, 8>(const OctreeView&, const Ray*, Hit*, RayStats*, size_t, size_t, const int32_t*);
template void trace_octree_tiles<Query::Any, 8>(const OctreeView&, const Ray*, Hit*, RayStats*, size_t, size_t, const int32_t*);
#endif

OCTRACE_ISA_END
}  // namespace octrace

#endif
