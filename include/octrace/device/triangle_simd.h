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
  alignas(32) double v[3][3][4];  // [vertex][axis][lane], relative to the origin
  for (uint32_t l = 0; l < 4; ++l) {
    const Triangle& t = tris[l < n ? l : 0];
    const Vec3* p[3] = {&t.v0, &t.v1, &t.v2};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) v[k][a][l] = static_cast<double>((*p[k])[a]) - s.org[a];
  }
  const __m256d sx = _mm256_set1_pd(s.sx), sy = _mm256_set1_pd(s.sy);
  __m256d px[3], py[3], pz[3];
  for (int k = 0; k < 3; ++k) {
    const __m256d x = _mm256_load_pd(v[k][s.kx]), y = _mm256_load_pd(v[k][s.ky]);
    pz[k] = _mm256_load_pd(v[k][s.kz]);
    px[k] = _mm256_sub_pd(x, _mm256_mul_pd(sx, pz[k]));
    py[k] = _mm256_sub_pd(y, _mm256_mul_pd(sy, pz[k]));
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
  alignas(32) double t[4], bu[4], bv[4];
  _mm256_store_pd(t, _mm256_mul_pd(_mm256_mul_pd(num, _mm256_set1_pd(s.sz)), inv_det));
  _mm256_store_pd(bu, _mm256_mul_pd(w1, inv_det));
  _mm256_store_pd(bv, _mm256_mul_pd(w2, inv_det));
  bool replaced = false;
  for (uint32_t l = 0; l < n; ++l) {
    if (!(mask >> l & 1)) continue;
    const float tl = static_cast<float>(t[l]);
    if (!(tl >= tmin && tl <= tmax)) continue;
    const int32_t prim = static_cast<int32_t>(tris[l].prim);
    if (!closer(tl, prim, best)) continue;
    best = {tl, prim, static_cast<float>(bu[l]), static_cast<float>(bv[l])};
    replaced = true;
  }
  return replaced;
}

}  // namespace octrace

#else
#define OCTRACE_TRIANGLE_SIMD 0
#endif
