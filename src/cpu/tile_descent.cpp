// The tile descent: see tile_descent.h for why and what it guarantees.
#include "tile_descent.h"

#if OCTRACE_TILE_DESCENT

#include <algorithm>
#include <type_traits>

#include "coherence.h"
#include "host_leaf.h"
#include "lane_types.h"
#include "triangle_lanes.h"

namespace octrace {
OCTRACE_ISA_BEGIN

namespace {

/// The rays of one register in the local frame (root = [0,1]^3), t in the rays' own units;
/// S counts the work (RayStats) or nothing (NoStats, when the caller asks for no statistics).
template <class W, class S>
struct Register {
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
  S stats[kN];
};

/// Directions whose largest component (over the root size) lies outside [2^-20, 2^20], and
/// origins farther than kFarOrigin, take the one-ray walk, which handles them in double.
constexpr float kSmallest = 9.5367432e-7f, kLargest = 1048576.0f;

/// Sets lanes [0, n) from rays[0, n), in lanes (start_lanes.cpp loads them the same way).
/// Returns the lanes that descend; the others must take the one-ray walk.
template <class W, class S>
int set_lanes(const OctreeView& v, const Ray* rays, int n, const int32_t* skip, size_t first, Register<W, S>& s) {
  using F = lanes::Float<W>;
  using U = lanes::Uint<W>;
  using M = lanes::Mask<W>;
  const M used = M::of_bits(static_cast<int>((1u << n) - 1u));
  typename W::F field[8];  // word k of ray l in lane l of field[k]
  W::load_rays(&rays[0].org.x, n, field);
  auto finite = [](F x) { return abs_f(x) < F(kInf); };  // false for NaN and inf
  const F tmin(field[3]), tmax(field[7]);
  M ok = used & finite(tmin) & !(tmin > tmax), nonzero = M::of_bits(0);
  F o[3], d[3], big(0.0f), far(0.0f);
  for (int a = 0; a < 3; ++a) {
    const F org(field[a]), dir(field[4 + a]);
    ok = ok & finite(org) & finite(dir);
    nonzero = nonzero | (dir > F(0.0f)) | (dir < F(0.0f));
    o[a] = (org - F(v.root_lo[a])) / F(v.root_size);
    d[a] = dir / F(v.root_size);
    big = max_f(big, abs_f(d[a]));
    far = max_f(far, abs_f(o[a]));
  }
  ok = ok & nonzero & !(big < F(kSmallest)) & !(big > F(kLargest)) & !(far > F(kFarOrigin));
  // The walk's tilt (vec.h), relative to the largest component: 1 / d stays finite, and the
  // line moves by 2^-60 of its length, far inside the pad.
  const F tilt = F(kDirectionTilt) * big;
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
    s.stats[l] = S{};
  }
  s.sheared = 0;
  return lanes;
}

/// A leaf's triangles for the lanes of `mask` of one register (`box`: the leaf's, as the descent
/// reached it): each lane's stretch through the padded box cut to its window, then the leaf's
/// slab, then the walk's triangle test, on the leaf's blocks made by the first lane of the tile
/// that tests it (`blocks`, count 0 until then). Returns the lanes still looking (any-hit lanes
/// leave with a hit).
template <Query Q, class W, class S>
int enter_leaf(const OctreeView& v, const Ray* rays, Register<W, S>& s, int mask, uint32_t ref, const LeafBox& box, LeafBlocks& blocks) {
  using F = lanes::Float<W>;
  const uint32_t* rec = v.cells + (ref & ~kLeafRef);
  F o[3], d[3], inv[3];
  for (int a = 0; a < 3; ++a) o[a] = F::load(s.org[a]), d[a] = F::load(s.dir[a]), inv[a] = F::load(s.inv[a]);
  const F lo[3] = {F(box.lo[0]), F(box.lo[1]), F(box.lo[2])};
  // The stretch through the padded box once: cut to each lane's window for the box test, whole
  // for the slab's (misses_slab's own, bit for bit: max and min round nothing).
  F t_lo(-kInf), t_hi(kInf);
  padded_stretch(o, inv, lo, F(box.size), t_lo, t_hi);
  const F t_in = max_f(F::load(s.tmin), t_lo), t_out = min_f(F::load(s.stop), t_hi);
  int test = mask & (!(t_in > t_out)).bits();
  if (!test) return mask;
  const LeafSlab slab = record_slab(rec);
  const F n[3] = {F(slab.n[0]), F(slab.n[1]), F(slab.n[2])};
  for (int m = test; m; m &= m - 1) s.stats[__builtin_ctz(static_cast<unsigned>(m))].cell();
  test &= (!stretch_misses_slab(o, d, t_lo, t_hi, n, F(slab.lo), F(slab.hi))).bits();
  if (!test) return mask;
  const TriangleRun run = v.leaf_triangles(rec);
  const bool in_blocks = LeafBlocks::fits(run);
  if (in_blocks && !blocks.count) blocks.make(run);
  for (int m = test; m; m &= m - 1) {
    const int l = __builtin_ctz(static_cast<unsigned>(m));
    if (!(s.sheared >> l & 1)) s.shear[l] = make_shear(rays[l]), s.sheared |= 1 << l;
    const bool found = in_blocks ? intersect_blocks<Q>(s.shear[l], blocks, rays[l], s.best[l], s.stats[l])
                                 : intersect_leaf<Q>(s.shear[l], run, rays[l], s.best[l], s.stats[l]);
    if (!found) continue;
    if (Q == Query::Any) mask &= ~(1 << l);
    else s.stop[l] = min_f(rays[l].tmax, float_at_least(s.best[l].t));
  }
  return mask;
}

/// The frusta of a tile's registers side by side, register r in lane r: for each, the bounds
/// over its lanes of what each lane computes, its origin, 1 / direction (one sign per axis: the
/// lanes share an octant), tmin and stop. Rounding is monotonic, so every lane's float t at a
/// plane lies between its register's bounds' (plane_span); a cube that a register's bounds
/// miss, none of its lanes enters. Tested side by side, the eight frusta cost little more than
/// one, and a register that crosses few of the tile's leaves tests only those: shadow rays of a
/// tile, from 64 points of the surface toward a light, cross 49 leaves, a register of them few.
struct Frusta {
  using V = vfloat<8>;
  static constexpr int kMaxRegisters = 8;
  alignas(32) float o_lo[3][8], o_hi[3][8], i_lo[3][8], i_hi[3][8], tmin[8], stop[8];

  /// Register r's bounds over the lanes of `mask` (not empty).
  template <class W, class S>
  void take(int r, const Register<W, S>& s, int mask) {
    for (int a = 0; a < 3; ++a) o_lo[a][r] = i_lo[a][r] = kInf, o_hi[a][r] = i_hi[a][r] = -kInf;
    tmin[r] = kInf;
    for (int m = mask; m; m &= m - 1) {
      const int l = __builtin_ctz(static_cast<unsigned>(m));
      for (int a = 0; a < 3; ++a) {
        o_lo[a][r] = min_f(o_lo[a][r], s.org[a][l]), o_hi[a][r] = max_f(o_hi[a][r], s.org[a][l]);
        i_lo[a][r] = min_f(i_lo[a][r], s.inv[a][l]), i_hi[a][r] = max_f(i_hi[a][r], s.inv[a][l]);
      }
      tmin[r] = min_f(tmin[r], s.tmin[l]);
    }
    take_stop(r, s, mask);
  }
  /// Register r's latest stop over the lanes of `mask`: after its lanes found nearer hits.
  template <class W, class S>
  void take_stop(int r, const Register<W, S>& s, int mask) {
    stop[r] = -kInf;
    for (int m = mask; m; m &= m - 1) stop[r] = max_f(stop[r], s.stop[__builtin_ctz(static_cast<unsigned>(m))]);
  }
  /// [lo, hi] holding (plane - o) * inv of every lane of each register, the plane given minus or
  /// plus the pad.
  void plane_span(int a, float plane, V& lo, V& hi) const {
    const V n_lo = V(plane) - V::load(o_hi[a]), n_hi = V(plane) - V::load(o_lo[a]);
    const V in_lo = V::load(i_lo[a]), in_hi = V::load(i_hi[a]);
    const V p0 = n_lo * in_lo, p1 = n_lo * in_hi, p2 = n_hi * in_lo, p3 = n_hi * in_hi;
    lo = min_f(min_f(p0, p1), min_f(p2, p3));
    hi = max_f(max_f(p0, p1), max_f(p2, p3));
  }
};

/// A cube waiting to be entered by the registers of `regs` (bit r: register r).
struct Cube {
  uint32_t ref;
  float lo[3];
  float size;
  int regs;
};

/// The lanes of `masks` (one per register of the tile), all of one octant (`flip`), down the
/// hierarchy, front to back: the inner cubes against each register's frustum, side by side,
/// the leaves against each lane of the registers that reach them (enter_leaf).
template <Query Q, class W, class S>
void descend(const OctreeView& v, const Ray* rays, Register<W, S>* regs, int count, int* masks, uint32_t flip) {
  using V = Frusta::V;
  constexpr int kN = W::kWidth;
  static_assert(kTileRays / kN <= Frusta::kMaxRegisters, "a register per lane of the frusta");
  // The cubes' pad, that of the triangle references: every point of a triangle lies in the
  // closed box of a leaf that references it, and each lane's line, computed in float, lies
  // within about 40 * 2^-24 of the ray's (coordinates below kFarOrigin + 1).
  const float pad = kReferencePad;
  Frusta f{};
  int live = 0;  // the registers with lanes still looking
  for (int r = 0; r < count; ++r)
    if (masks[r]) f.take(r, regs[r], masks[r]), live |= 1 << r;
  constexpr int kDepth = 8 * 24;  // seven siblings waiting per level, 21 levels at most
  Cube stack[kDepth];
  LeafBlocks blocks;  // the leaf's triangles, transposed once for the whole tile
  int top = 0;
  stack[top++] = Cube{v.root_ref, {0.0f, 0.0f, 0.0f}, 1.0f, live};
  while (top) {
    const Cube e = stack[--top];
    const int in = e.regs & live;
    if (!in) continue;
    if (e.ref & kLeafRef) {
      const LeafBox box{{e.lo[0], e.lo[1], e.lo[2]}, e.size};  // the leaf's box, exactly (its cube)
      blocks.count = 0;
      for (int m = in; m; m &= m - 1) {
        const int r = __builtin_ctz(static_cast<unsigned>(m));
        masks[r] = enter_leaf<Q>(v, rays + r * kN, regs[r], masks[r], e.ref, box, blocks);
        if (!masks[r]) live &= ~(1 << r);
        else if (Q == Query::Closest) f.take_stop(r, regs[r], masks[r]);
      }
      if (!live) return;
      continue;
    }
    // An inner cube: each register's span of t at the four planes per axis that bound its
    // padded octants (low - pad, middle -+ pad, high + pad); a register enters an octant unless
    // its span's latest entry comes after its earliest exit. Octants are pushed so that the
    // nearest is entered first: the near half of each axis first.
    const float half = 0.5f * e.size;
    V near[3][2], far[3][2];
    for (int a = 0; a < 3; ++a) {
      const float mid = e.lo[a] + half;
      V l0, h0, l1, h1, l2, h2, l3, h3;
      f.plane_span(a, e.lo[a] - pad, l0, h0);
      f.plane_span(a, mid - pad, l1, h1);
      f.plane_span(a, mid + pad, l2, h2);
      f.plane_span(a, e.lo[a] + e.size + pad, l3, h3);
      near[a][0] = min_f(l0, l2), far[a][0] = max_f(h0, h2);
      near[a][1] = min_f(l1, l3), far[a][1] = max_f(h1, h3);
    }
    const V tmin = V::load(f.tmin), stop = V::load(f.stop);
    const HierarchyNode& node = v.nodes[e.ref];
    int enters[8];  // first every octant's verdict, then the pushes
    for (int k = 0; k < 8; ++k) {
      const uint32_t c = static_cast<uint32_t>(k) ^ flip;
      const int x = c & 1u, y = (c >> 1) & 1u, z = (c >> 2) & 1u;
      const V t_in = max_f(max_f(tmin, near[0][x]), max_f(near[1][y], near[2][z]));
      const V t_out = min_f(min_f(stop, far[0][x]), min_f(far[1][y], far[2][z]));
      enters[k] = in & (!(t_in > t_out)).bits() & -static_cast<int>(node.child[c] != kNoCell);
    }
    for (int k = 7; k >= 0; --k) {
      const uint32_t c = static_cast<uint32_t>(k) ^ flip;
      // Written whatever the verdict, kept only where a register enters: no branch to mispredict.
      stack[top] = Cube{node.child[c], {e.lo[0] + ((c & 1u) ? half : 0.0f), e.lo[1] + ((c & 2u) ? half : 0.0f), e.lo[2] + ((c & 4u) ? half : 0.0f)}, half, enters[k]};
      top += enters[k] != 0;
    }
  }
}

template <Query Q, class W, class S>
void tiles(const OctreeView& v, const Ray* rays, Hit* hits, RayStats* stats, size_t begin, size_t end, const int32_t* skip) {
  constexpr int kN = W::kWidth;
  constexpr int kRegisters = static_cast<int>(kTileRays) / kN;
  if (v.root_ref == kNoCell) {  // no triangle: every ray misses
    for (size_t i = begin; i < end; ++i) hits[i] = Hit{};
    if (stats) std::fill(stats + begin, stats + end, RayStats{});
    return;
  }
  Register<W, S> regs[kRegisters];
  for (size_t first = begin; first < end; first += kTileRays) {
    const Ray* r = rays + first;
    // The rays stream through once, 32 bytes each: fetched a tile ahead of their use.
    for (size_t k = 0; k < kTileRays; k += 2) __builtin_prefetch(r + kTileRays + k);
    int descending[kRegisters] = {}, count = 0;
    for (size_t at = first; at < end && count < kRegisters; at += kN, ++count) {
      const int n = static_cast<int>(end - at < kN ? end - at : kN);
      descending[count] = set_lanes(v, rays + at, n, skip, at, regs[count]);
      for (int l = 0; l < n; ++l) {
        if (descending[count] >> l & 1) continue;
        RayStats one;
        hits[at + l] = trace_octree<Q, RayStats, HostLeaf>(v, rays[at + l], one, skip_of(skip, at + l));
        if (stats) stats[at + l] = one;
      }
    }
    int all[kRegisters];
    for (int k = 0; k < count; ++k) all[k] = descending[k];
    for (;;) {  // one descent per octant among the lanes
      int from = 0;
      while (from < count && !descending[from]) ++from;
      if (from == count) break;
      const uint32_t flip = regs[from].octant[__builtin_ctz(static_cast<unsigned>(descending[from]))];
      int same[kRegisters];
      for (int k = 0; k < count; ++k) {
        same[k] = descending[k] & (lanes::Uint<W>::load(regs[k].octant) == lanes::Uint<W>(flip)).bits();
        descending[k] &= ~same[k];
      }
      descend<Q>(v, r, regs, count, same, flip);
    }
    for (int k = 0; k < count; ++k)
      for (int m = all[k]; m; m &= m - 1) {
        const int l = __builtin_ctz(static_cast<unsigned>(m));
        hits[first + k * kN + l] = regs[k].best[l].hit;
        if constexpr (std::is_same_v<S, RayStats>) stats[first + k * kN + l] = regs[k].stats[l];
      }
  }
}

}  // namespace

template <Query Q, int Width>
void trace_octree_tiles(const OctreeView& v, const Ray* rays, Hit* hits, RayStats* stats, size_t begin, size_t end, const int32_t* skip) {
#if OCTRACE_LANES16
  static_assert(Width == 16, "the width of this instruction set");
  using W = lanes::Ops16;
#else
  static_assert(Width == 8, "the width of this instruction set");
  using W = lanes::Ops8;
#endif
  if (stats) tiles<Q, W, RayStats>(v, rays, hits, stats, begin, end, skip);
  else tiles<Q, W, NoStats>(v, rays, hits, stats, begin, end, skip);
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
