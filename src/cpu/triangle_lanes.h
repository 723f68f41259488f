// Several watertight triangle tests at once (host only): the float filter on eight triangles
// (vfloat<8>, lane_types.h; sixteen, two blocks, for any-hit rays under AVX-512), then the exact test in double lanes, eight with AVX-512, four with
// AVX2 (double_lanes.h), behind it (intersect_leaf). Each lane performs the operations of
// intersect() in triangle.h in the same order, so its t, u and v are bit-identical to the
// scalar test's, and the lanes are merged under the same tie rule.
#pragma once

#if !defined(__CUDACC__) && defined(__AVX2__)
#include <immintrin.h>

#include <cstdint>

#include "double_lanes.h"
#include "lane_types.h"
#include "octrace/device/query.h"
#include "octrace/device/triangle.h"
#include "octrace/device/triangle_filter.h"
#include "octrace/device/triangle_run.h"

#define OCTRACE_TRIANGLE_SIMD 1

namespace octrace {
OCTRACE_ISA_BEGIN

/// Up to eight references of a run, transposed for the lanes: coordinate c (0..8 = v0.xyz
/// v1.xyz v2.xyz) of reference i at c[c][i]. A leaf's triangles share its vertices
/// (triangle_run.h), so they are gathered here: for each corner, eight vertices read as four
/// floats each and transposed in registers.
struct TriangleBlock {
  alignas(32) float c[9][8];
  const uint32_t* prims = nullptr;  ///< the block's references (mesh indices)
  uint32_t n = 0;

  TriangleBlock() = default;
  TriangleBlock(const TriangleRun& run, uint32_t first, uint32_t count) : prims(run.prims + first), n(count) {
    // Each reference's three vertices as float offsets, eight references at a time; lanes past
    // `count` read some vertex of the leaf (masked later).
    const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    const __m256i present = _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(count)), lane);
    alignas(32) int32_t at[3][8];
    if (run.corners) {  // three 10-bit vertex numbers a word; absent lanes load 0, the first vertex
      const __m256i w = _mm256_maskload_epi32(reinterpret_cast<const int*>(run.corners + first), present);
      for (int k = 0; k < 3; ++k) {
        const __m256i number = _mm256_and_si256(_mm256_srli_epi32(w, leaf_block::kCornerBits * k), _mm256_set1_epi32(leaf_block::kCornerMask));
        _mm256_store_si256(reinterpret_cast<__m256i*>(at[k]), _mm256_mullo_epi32(number, _mm256_set1_epi32(3)));
      }
    } else {  // wide: vertex k of reference i is vertex 3 i + k; absent lanes take reference `first`'s
      const __m256i i = _mm256_add_epi32(lane, _mm256_set1_epi32(static_cast<int>(first)));
      const __m256i i9 = _mm256_blendv_epi8(_mm256_set1_epi32(9 * static_cast<int>(first)), _mm256_add_epi32(_mm256_slli_epi32(i, 3), i), present);
      for (int k = 0; k < 3; ++k) _mm256_store_si256(reinterpret_cast<__m256i*>(at[k]), _mm256_add_epi32(i9, _mm256_set1_epi32(3 * k)));
    }
    for (int k = 0; k < 3; ++k) {
      __m128 v[8];  // x y z and a word beyond (the next vertex, or the array's pad)
      for (int i = 0; i < 8; ++i) v[i] = _mm_loadu_ps(run.vertices + at[k][i]);
      __m256 a[4];
      for (int i = 0; i < 4; ++i) a[i] = _mm256_set_m128(v[i + 4], v[i]);  // triangle i low, i + 4 high
      const __m256 t0 = _mm256_unpacklo_ps(a[0], a[1]), t1 = _mm256_unpackhi_ps(a[0], a[1]);
      const __m256 t2 = _mm256_unpacklo_ps(a[2], a[3]), t3 = _mm256_unpackhi_ps(a[2], a[3]);
      _mm256_store_ps(c[3 * k], _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0)));
      _mm256_store_ps(c[3 * k + 1], _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2)));
      _mm256_store_ps(c[3 * k + 2], _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0)));
    }
  }
  const float* row(int coordinate, uint32_t first) const { return c[coordinate] + first; }
};

/// The float filter (triangle_filter.h) on a register of references (F: vfloat<8> or
/// vfloat<16>), their corners relative to the ray origin in q, for the window [ray.tmin, limit]:
/// bit i set where reference i (in `present`) may be hit, that is, where the filter did not
/// rule it out.
template <class F>
inline uint32_t filter_verdicts(const RayShear& s, const Ray& ray, const F (&q)[3][3], uint32_t present, float limit) {
  const filter::EdgeFunctions<F> e = filter::edge_functions(s, q);
  const uint32_t on_edges = static_cast<uint32_t>(~filter::surely_missed(e).bits()) & present;
  if (!on_edges) return 0;  // most blocks: the plane need not be asked
  return on_edges & static_cast<uint32_t>(~filter::surely_outside(s, q, e, F(ray.tmin), F(limit)).bits());
}

/// filter_verdicts for the block's references.
inline uint32_t filter_lanes(const RayShear& s, const Ray& ray, const TriangleBlock& b, float limit) {
  vfloat<8> q[3][3];
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) q[k][a] = vfloat<8>::load(b.c[3 * k + a]) - vfloat<8>(ray.org[a]);
  return filter_verdicts(s, ray, q, (1u << b.n) - 1u, limit);
}

#if OCTRACE_LANES16
/// filter_lanes for two blocks in one register of sixteen lanes (AVX-512) and one window: bits
/// 0-7 are block a's verdicts, bits 8-15 block b's. Each lane performs the operations of
/// filter_lanes (one IEEE operation a lane, in its order), so each bit is the one it gives.
inline uint32_t filter_pair(const RayShear& s, const Ray& ray, const TriangleBlock& a, const TriangleBlock& b, float limit) {
  vfloat<16> q[3][3];
  for (int k = 0; k < 3; ++k)
    for (int axis = 0; axis < 3; ++axis) {
      const __m512 row = _mm512_insertf32x8(_mm512_castps256_ps512(_mm256_load_ps(a.c[3 * k + axis])), _mm256_load_ps(b.c[3 * k + axis]), 1);
      q[k][axis] = vfloat<16>(row) - vfloat<16>(ray.org[axis]);
    }
  return filter_verdicts(s, ray, q, ((1u << a.n) - 1u) | ((1u << b.n) - 1u) << kFilterGroup, limit);
}
#endif

/// Tests references [first, first + n) of block `b` (n <= L::kWidth) as intersect() would, one
/// after the other; returns true when `best` was replaced.
template <class L>
inline bool intersect_lanes(const RayShear& s, const TriangleBlock& b, uint32_t first, uint32_t n, float tmin, float tmax, Nearest& best) {
  using D = typename L::D;
  // Vertex k's coordinate on `axis`, relative to the ray origin (one load of the block's row).
  auto coordinate = [&](int k, int axis) { return L::sub(L::load(b.row(3 * k + axis, first), n), L::set(s.org[axis])); };
  const D sx = L::set(s.sx), sy = L::set(s.sy);
  D q[3][3], px[3], py[3], pz[3];  // k = 0, 1, 2 are a, b, c of the scalar test; q unsheared
  for (int k = 0; k < 3; ++k) {
    for (int axis = 0; axis < 3; ++axis) q[k][axis] = coordinate(k, axis);
    pz[k] = q[k][s.kz];
    px[k] = L::sub(q[k][s.kx], L::mul(sx, pz[k]));
    py[k] = L::sub(q[k][s.ky], L::mul(sy, pz[k]));
  }
  const D u = L::sub(L::mul(px[2], py[1]), L::mul(py[2], px[1]));
  const D v = L::sub(L::mul(px[0], py[2]), L::mul(py[0], px[2]));
  const D w = L::sub(L::mul(px[1], py[0]), L::mul(py[1], px[0]));
  const D det = L::add(L::add(u, v), w);
  // det_rounding(len, big) of the scalar test, in its order of operations.
  D len = L::set(0.0), big = L::set(0.0);
  for (int k = 0; k < 3; ++k) {
    len = L::max(len, L::add(L::add(L::magnitude(q[k][0]), L::magnitude(q[k][1])), L::magnitude(q[k][2])));
    big = L::max(L::max(big, L::magnitude(px[k])), L::magnitude(py[k]));
  }
  const D rounding = L::mul(L::mul(L::set(0x1p-46), len), L::add(big, L::mul(L::set(0x1p-53), len)));
  // The scalar test's su = det > 0 ? u : -u is a sign flip by det's sign, and its
  // det > 0 ? det : -det is |det|.
  const D slack = L::mul(L::set(-kEdgeTolerance), L::magnitude(det));
  typename L::M ok = L::compare_gt(L::magnitude(det), rounding);
  ok = L::both(ok, L::compare_ge(L::flip(u, det), slack));
  ok = L::both(ok, L::compare_ge(L::flip(v, det), slack));
  ok = L::both(ok, L::compare_ge(L::flip(w, det), slack));
  int mask = L::bits(ok) & ((1 << n) - 1);
  if (!mask) return false;
  const D inv_det = L::div(L::set(1.0), det);
  // plane_numerator(a, b, c) of triangle.h, term by term.
  D e[3], f[3];
  for (int axis = 0; axis < 3; ++axis) e[axis] = L::sub(q[1][axis], q[0][axis]), f[axis] = L::sub(q[2][axis], q[0][axis]);
  auto cross = [&](int i, int j) { return L::sub(L::mul(e[i], f[j]), L::mul(e[j], f[i])); };
  const D num = L::add(L::add(L::mul(q[0][0], cross(1, 2)), L::mul(q[0][1], cross(2, 0))), L::mul(q[0][2], cross(0, 1)));
  const D t = L::mul(L::mul(num, L::set(s.t_scale)), inv_det);
  // in_window(), on the double t.
  mask &= L::bits(L::both(L::compare_ge(t, L::set(tmin)), L::compare_le(t, L::set(window_end(tmax)))));
  if (!mask) return false;
  double td[L::kWidth];
  float tl[L::kWidth], bu[L::kWidth], bv[L::kWidth];
  L::store(td, t);
  // static_cast<float> and the packed conversion both round to nearest: the scalar test's t.
  L::store(tl, L::to_float(t));
  L::store(bu, L::to_float(L::mul(v, inv_det)));
  L::store(bv, L::to_float(L::mul(w, inv_det)));
  bool replaced = false;
  for (; mask; mask &= mask - 1) {
    const int l = __builtin_ctz(static_cast<unsigned>(mask));
    const int32_t prim = static_cast<int32_t>(b.prims[first + l]);
    if (prim == best.skip || !closer(td[l], prim, best)) continue;  // a group is tested whole: its skipped triangle too
    best.t = td[l];
    best.hit = {tl[l], prim, bu[l], bv[l]};
    replaced = true;
  }
  return replaced;
}

/// The references of `block` that the float filter left (`maybe`, bit i for reference i) in
/// the exact test: each group of the double lanes that holds one of them. The double test of a
/// whole group gives the same answer as of its survivors alone: it rejects the others too.
/// True when `best` changed.
template <Query Q, class Stats>
inline bool test_survivors(const RayShear& shear, const TriangleBlock& block, const Ray& ray, Nearest& best, Stats& stats, uint32_t maybe) {
  using Lanes = simd::WidestTriangleLanes;
  const uint32_t k = block.n;
  if (best.skip != kNoSkip)  // the ray's own surface: not tested (Nearest::skip)
    for (uint32_t j = 0; j < k; ++j) maybe &= static_cast<int32_t>(block.prims[j]) == best.skip ? ~(1u << j) : ~0u;
  for (uint32_t j = 0; j < k; ++j) stats.tri();
  for (uint32_t m = maybe; m; m &= m - 1) stats.exact_test();
  bool found = false;
  for (uint32_t h = 0; h < k; h += Lanes::kWidth) {
    if (!((maybe >> h) & ((1u << Lanes::kWidth) - 1u))) continue;
    found |= intersect_lanes<Lanes>(shear, block, h, k - h < Lanes::kWidth ? k - h : Lanes::kWidth, ray.tmin, ray.tmax, best);
    if (Q == Query::Any && found) return true;
  }
  return found;
}

/// One block's triangles against one ray, as intersect_each() tests them (the same answers):
/// through the float filter, then the exact test of what it did not rule out. True when `best`
/// changed.
template <Query Q, class Stats>
inline bool intersect_block(const RayShear& shear, const TriangleBlock& block, const Ray& ray, Nearest& best, Stats& stats) {
  return test_survivors<Q>(shear, block, ray, best, stats, filter_lanes(shear, ray, block, filter_limit(ray, best)));
}

/// A leaf's run in blocks, made once for every ray that tests the leaf (the tile descent's lanes),
/// where it has at most kMaxBlocks of them.
struct LeafBlocks {
  static constexpr uint32_t kMaxBlocks = 4;
  TriangleBlock block[kMaxBlocks];
  uint32_t count = 0;
  static bool fits(const TriangleRun& run) { return run.n <= kMaxBlocks * kFilterGroup; }
  void make(const TriangleRun& run) {
    count = (run.n + kFilterGroup - 1) / kFilterGroup;
    for (uint32_t b = 0; b < count; ++b) {
      const uint32_t first = b * kFilterGroup;
      block[b] = TriangleBlock(run, first, run.n - first < kFilterGroup ? run.n - first : kFilterGroup);
    }
  }
};

/// intersect_leaf() on a leaf already in blocks: the same tests in the same order.
template <Query Q, class Stats>
inline bool intersect_blocks(const RayShear& shear, const LeafBlocks& blocks, const Ray& ray, Nearest& best, Stats& stats) {
  bool found = false;
  uint32_t b = 0;
#if OCTRACE_LANES16
  // Any-hit rays: two blocks a filter (filter_pair). The window stays [tmin, tmax] until a hit
  // ends the ray, so the second block's verdicts are the ones intersect_block would find.
  // Measured (docs/results.md): ambient occlusion 1.04-1.07x at one thread; closest-hit rays,
  // whose window shrinks at each hit and whose second block must then be asked again, 0.95-0.98x
  // on a camera's and on random rays: they keep one block a filter.
  if constexpr (Q == Query::Any)
    for (; b + 1 < blocks.count; b += 2) {
      const uint32_t both = filter_pair(shear, ray, blocks.block[b], blocks.block[b + 1], filter_limit(ray, best));
      if (test_survivors<Q>(shear, blocks.block[b], ray, best, stats, both & 0xFFu) ||
          test_survivors<Q>(shear, blocks.block[b + 1], ray, best, stats, both >> kFilterGroup))
        return true;
    }
#endif
  for (; b < blocks.count; ++b) {
    found |= intersect_block<Q>(shear, blocks.block[b], ray, best, stats);
    if (Q == Query::Any && found) return true;
  }
  return found;
}

/// The run's triangles against one ray, eight at a time (intersect_block). True when `best`
/// changed (for any-hit: as soon as a hit is found).
template <Query Q, class Stats>
inline bool intersect_leaf(const RayShear& shear, const TriangleRun& run, const Ray& ray, Nearest& best, Stats& stats) {
  bool found = false;
  static_assert(kFilterGroup == 8, "vfloat<8>: filter_lanes");
  for (uint32_t i = 0; i < run.n; i += kFilterGroup) {
    found |= intersect_block<Q>(shear, TriangleBlock(run, i, run.n - i < kFilterGroup ? run.n - i : kFilterGroup), ray, best, stats);
    if (Q == Query::Any && found) return true;
  }
  return found;
}

OCTRACE_ISA_END
}  // namespace octrace

#else
#define OCTRACE_TRIANGLE_SIMD 0
#endif
