// The host's versions of the walk's per-leaf operations (PortableLeaf, device/traverse_octree.h):
// the exit signs in SSE and the triangles in AVX lanes, each performing the portable code's IEEE
// operations in its order, so the host's one-ray walk answers as the device's, bit for bit.
#pragma once

#include "octrace/device/traverse_octree.h"
#include "triangle_lanes.h"

#if defined(__SSE2__)
#include <immintrin.h>
#define OCTRACE_WALK_SSE 1
#else
#define OCTRACE_WALK_SSE 0
#endif

namespace octrace {
OCTRACE_ISA_BEGIN

#if OCTRACE_WALK_SSE
/// leaf_exit() in SSE: the same IEEE operations in the same order on four lanes (the
/// fourth unused), so the answers are identical. Measured: the walk's instructions per leaf
/// fell from about 155 to about 95 per leaf, the Bunny's single-thread rate rose 11%
/// (docs/results.md).
inline LeafExit leaf_exit_sse(const WalkRay& w, const LeafBox& box, float tau_stop) {
  const __m128 b = _mm_loadu_ps(box.lo);  // lo.x lo.y lo.z size
  const __m128 size = _mm_shuffle_ps(b, b, _MM_SHUFFLE(3, 3, 3, 3));
  const __m128 org = _mm_load_ps(w.org), dir = _mm_load_ps(w.dir);
  const __m128 r = _mm_sub_ps(org, _mm_add_ps(b, _mm_mul_ps(_mm_load_ps(w.high), size)));
  const __m128 m = _mm_sub_ps(org, _mm_add_ps(b, _mm_mul_ps(_mm_set1_ps(0.5f), size)));
  auto yzx = [](__m128 v) { return _mm_shuffle_ps(v, v, _MM_SHUFFLE(3, 0, 2, 1)); };
  auto zxy = [](__m128 v) { return _mm_shuffle_ps(v, v, _MM_SHUFFLE(3, 1, 0, 2)); };
  const __m128 zero = _mm_setzero_ps();
  const __m128 p = _mm_sub_ps(_mm_mul_ps(yzx(r), zxy(dir)), _mm_mul_ps(zxy(r), yzx(dir)));
  const __m128 pb = _mm_sub_ps(_mm_mul_ps(zxy(m), dir), _mm_mul_ps(r, zxy(dir)));
  const __m128 pc = _mm_sub_ps(_mm_mul_ps(r, yzx(dir)), _mm_mul_ps(yzx(m), dir));
  const __m128 stop = _mm_mul_ps(_mm_add_ps(r, _mm_mul_ps(_mm_set1_ps(tau_stop), dir)), _mm_load_ps(w.sign));
  const int face_bits = _mm_movemask_ps(_mm_cmpgt_ps(p, zero)) & 7;
  const uint32_t b_bits = static_cast<uint32_t>(_mm_movemask_ps(_mm_cmpgt_ps(pb, zero)) & 7);
  const uint32_t c_bits = static_cast<uint32_t>(_mm_movemask_ps(_mm_cmpgt_ps(pc, zero)) & 7);
  auto spread = [](uint32_t x) { return (x & 1u) | (x & 2u) << 1 | (x & 4u) << 2; };  // bit a -> bit 2a
  LeafExit e;
  e.face = tables::exit_face(w.corner, face_bits);
  e.median_bits = spread(b_bits) | spread(c_bits) << 1;
  e.stop = (_mm_movemask_ps(_mm_cmplt_ps(stop, zero)) & 7) == 7;
  return e;
}
#endif

struct HostLeaf {
  static LeafExit exit(const WalkRay& w, const LeafBox& box, float tau_stop) {
#if OCTRACE_WALK_SSE
    return leaf_exit_sse(w, box, tau_stop);
#else
    return leaf_exit(w, box, tau_stop);
#endif
  }
  template <Query Q, class Stats>
  static bool triangles(const RayShear& s, const TriangleRun& run, const Ray& ray, Nearest& best, Stats& stats) {
#if OCTRACE_TRIANGLE_SIMD
    return intersect_leaf<Q>(s, run, ray, best, stats);
#else
    return intersect_each<Q>(s, run, ray, best, stats);
#endif
  }
};

OCTRACE_ISA_END
}  // namespace octrace
