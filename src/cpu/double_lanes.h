// Doubles in lanes (host only): eight with AVX-512, four with AVX2, for the exact triangle test
// of a leaf's triangles (triangle_lanes.h) and for the far origins of the lane walk's setup
// (start_lanes.cpp). One test body serves both widths through these small types; every
// operation is one IEEE operation per lane.
#pragma once

#if !defined(__CUDACC__) && defined(__AVX2__)
#include <immintrin.h>

#include <cstdint>

#include "octrace/device/config.h"

namespace octrace {
OCTRACE_ISA_BEGIN
namespace simd {


#if defined(__AVX512F__) && defined(__AVX512VL__)
#define OCTRACE_TRIANGLE_LANES8 1
/// Eight lanes: AVX-512 doubles, masks in k registers.
struct TriangleLanes8 {
  static constexpr uint32_t kWidth = 8;
  using D = __m512d;
  using M = __mmask8;
  using F = __m256;
  static D set(double x) { return _mm512_set1_pd(x); }
  static D add(D a, D b) { return _mm512_add_pd(a, b); }
  static D sub(D a, D b) { return _mm512_sub_pd(a, b); }
  static D mul(D a, D b) { return _mm512_mul_pd(a, b); }
  static D div(D a, D b) { return _mm512_div_pd(a, b); }
  static M compare_ge(D a, D b) { return _mm512_cmp_pd_mask(a, b, _CMP_GE_OQ); }
  static M compare_le(D a, D b) { return _mm512_cmp_pd_mask(a, b, _CMP_LE_OQ); }
  static M compare_gt(D a, D b) { return _mm512_cmp_pd_mask(a, b, _CMP_GT_OQ); }
  static D max(D a, D b) { return _mm512_maskz_max_pd(0xFF, a, b); }  // maskz: GCC 12 warns on the plain form
  static M both(M a, M b) { return a & b; }
  /// x with its sign flipped where `sign` has the sign bit set (exact: a negation).
  static D flip(D x, D sign) { return _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(x), sign_bits(sign))); }
  static D magnitude(D x) { return _mm512_castsi512_pd(_mm512_maskz_andnot_epi64(0xFF, sign_bits(set(-0.0)), _mm512_castpd_si512(x))); }
  static __m512i sign_bits(D x) { return _mm512_and_si512(_mm512_castpd_si512(x), _mm512_castpd_si512(set(-0.0))); }
  static int bits(M m) { return m; }
  /// Floats p[0..k) as doubles, the other lanes 0 (masked: nothing past p[k-1] is read).
  static D load(const float* p, uint32_t k) {
    return _mm512_maskz_cvtps_pd(0xFF, _mm256_maskz_loadu_ps(static_cast<__mmask8>((1u << k) - 1u), p));  // maskz: GCC 12 warns on the plain form
  }
  static F to_float(D x) { return _mm512_maskz_cvtpd_ps(0xFF, x); }
  static void store(float* out, F x) { _mm256_storeu_ps(out, x); }
  static void store(double* out, D x) { _mm512_storeu_pd(out, x); }
};
#else
#define OCTRACE_TRIANGLE_LANES8 0
#endif

/// Four lanes: AVX2 doubles, masks as all-ones lanes.
struct TriangleLanes4 {
  static constexpr uint32_t kWidth = 4;
  using D = __m256d;
  using M = __m256d;
  using F = __m128;
  static D set(double x) { return _mm256_set1_pd(x); }
  static D add(D a, D b) { return _mm256_add_pd(a, b); }
  static D sub(D a, D b) { return _mm256_sub_pd(a, b); }
  static D mul(D a, D b) { return _mm256_mul_pd(a, b); }
  static D div(D a, D b) { return _mm256_div_pd(a, b); }
  static M compare_ge(D a, D b) { return _mm256_cmp_pd(a, b, _CMP_GE_OQ); }
  static M compare_le(D a, D b) { return _mm256_cmp_pd(a, b, _CMP_LE_OQ); }
  static M compare_gt(D a, D b) { return _mm256_cmp_pd(a, b, _CMP_GT_OQ); }
  static D max(D a, D b) { return _mm256_max_pd(a, b); }
  static M both(M a, M b) { return _mm256_and_pd(a, b); }
  static D flip(D x, D sign) { return _mm256_xor_pd(x, _mm256_and_pd(sign, set(-0.0))); }
  static D magnitude(D x) { return _mm256_andnot_pd(set(-0.0), x); }
  static int bits(M m) { return _mm256_movemask_pd(m); }
  static D load(const float* p, uint32_t k) {
    const __m128i used = _mm_cmpgt_epi32(_mm_set1_epi32(static_cast<int>(k)), _mm_setr_epi32(0, 1, 2, 3));
    return _mm256_cvtps_pd(_mm_maskload_ps(p, used));
  }
  static F to_float(D x) { return _mm256_cvtpd_ps(x); }
  static void store(float* out, F x) { _mm_storeu_ps(out, x); }
  static void store(double* out, D x) { _mm256_storeu_pd(out, x); }
};

#if OCTRACE_TRIANGLE_LANES8
using WidestTriangleLanes = TriangleLanes8;
#else
using WidestTriangleLanes = TriangleLanes4;
#endif

}  // namespace simd
OCTRACE_ISA_END
}  // namespace octrace

#endif
