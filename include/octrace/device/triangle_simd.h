// Four watertight triangle tests at once in AVX2 double (host only): the operations of
// intersect() in triangle.h, lane by lane and in the same order, so every lane's t, u and v are
// bit-identical to the scalar test's, and the lanes are merged under the same tie rule.
#pragma once

#if !defined(__CUDACC__) && defined(__AVX2__)
#include <immintrin.h>

#include <cstdint>

#include "triangle.h"

#define OCTRACE_TRIANGLE_SIMD 1

namespace octrace {

/// Tests tris[0..n) (n <= 4) as intersect() would, one after the other; returns true when
/// `best` was replaced.
inline bool intersect4(const RayShear& s, const Triangle* tris, uint32_t n, float tmin, float tmax, Hit& best) {
  static_assert(sizeof(Triangle) == 10 * sizeof(float), "gather stride below");
  // One gather per (vertex, axis): lane l reads the float at word 10 l + 3 k + axis, and
  // lanes past n read triangle 0 (their answers are masked out).
  const __m128i lane = _mm_setr_epi32(0, 1, 2, 3);
  const __m128i stride = _mm_and_si128(_mm_setr_epi32(0, 10, 20, 30), _mm_cmpgt_epi32(_mm_set1_epi32(static_cast<int>(n)), lane));
  const float* base = &tris[0].v0.x;
  auto coordinate = [&](int k, int axis) {
    const __m128 f = _mm_i32gather_ps(base + 3 * k + axis, stride, 4);
    return _mm256_sub_pd(_mm256_cvtps_pd(f), _mm256_set1_pd(s.org[axis]));
  };
  const __m256d sx = _mm256_set1_pd(s.sx), sy = _mm256_set1_pd(s.sy);
  __m256d px[3], py[3], pz[3];
  for (int k = 0; k < 3; ++k) {
    pz[k] = coordinate(k, s.kz);
    px[k] = _mm256_sub_pd(coordinate(k, s.kx), _mm256_mul_pd(sx, pz[k]));
    py[k] = _mm256_sub_pd(coordinate(k, s.ky), _mm256_mul_pd(sy, pz[k]));
  }
  // k = 0, 1, 2 are a, b, c of the scalar test.
  const __m256d u = _mm256_sub_pd(_mm256_mul_pd(px[2], py[1]), _mm256_mul_pd(py[2], px[1]));
  const __m256d w1 = _mm256_sub_pd(_mm256_mul_pd(px[0], py[2]), _mm256_mul_pd(py[0], px[2]));
  const __m256d w2 = _mm256_sub_pd(_mm256_mul_pd(px[1], py[0]), _mm256_mul_pd(py[1], px[0]));
  const __m256d det = _mm256_add_pd(_mm256_add_pd(u, w1), w2);
  const __m256d zero = _mm256_setzero_pd();
  const __m256d positive = _mm256_cmp_pd(det, zero, _CMP_GT_OQ);
  const __m256d abs_det = _mm256_blendv_pd(_mm256_sub_pd(zero, det), det, positive);
  const __m256d slack = _mm256_mul_pd(_mm256_set1_pd(-kEdgeTolerance), abs_det);
  auto oriented = [&](__m256d x) { return _mm256_blendv_pd(_mm256_sub_pd(zero, x), x, positive); };
  __m256d ok = _mm256_cmp_pd(det, zero, _CMP_NEQ_OQ);
  ok = _mm256_and_pd(ok, _mm256_cmp_pd(oriented(u), slack, _CMP_GE_OQ));
  ok = _mm256_and_pd(ok, _mm256_cmp_pd(oriented(w1), slack, _CMP_GE_OQ));
  ok = _mm256_and_pd(ok, _mm256_cmp_pd(oriented(w2), slack, _CMP_GE_OQ));
  int mask = _mm256_movemask_pd(ok) & ((1 << n) - 1);
  if (!mask) return false;
  const __m256d inv_det = _mm256_div_pd(_mm256_set1_pd(1.0), det);
  const __m256d num = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(u, pz[0]), _mm256_mul_pd(w1, pz[1])), _mm256_mul_pd(w2, pz[2]));
  // static_cast<float> and cvtpd_ps both round to nearest: the scalar test's float t.
  const __m128 t = _mm256_cvtpd_ps(_mm256_mul_pd(_mm256_mul_pd(num, _mm256_set1_pd(s.sz)), inv_det));
  const __m128 in_range = _mm_and_ps(_mm_cmp_ps(t, _mm_set1_ps(tmin), _CMP_GE_OQ), _mm_cmp_ps(t, _mm_set1_ps(tmax), _CMP_LE_OQ));
  mask &= _mm_movemask_ps(in_range);
  if (!mask) return false;
  alignas(16) float tl[4], bu[4], bv[4];
  _mm_store_ps(tl, t);
  _mm_store_ps(bu, _mm256_cvtpd_ps(_mm256_mul_pd(w1, inv_det)));
  _mm_store_ps(bv, _mm256_cvtpd_ps(_mm256_mul_pd(w2, inv_det)));
  bool replaced = false;
  for (; mask; mask &= mask - 1) {
    const int l = __builtin_ctz(static_cast<unsigned>(mask));
    const int32_t prim = static_cast<int32_t>(tris[l].prim);
    if (!closer(tl[l], prim, best)) continue;
    best = {tl[l], prim, bu[l], bv[l]};
    replaced = true;
  }
  return replaced;
}

}  // namespace octrace

#else
#define OCTRACE_TRIANGLE_SIMD 0
#endif
