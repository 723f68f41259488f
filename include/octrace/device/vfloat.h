// Eight floats in one AVX2 register with ordinary operators (host only), so that code written
// for `float` (the float filter, triangle_filter.h) runs on eight lanes unchanged: each
// operator is one IEEE operation per lane, as the scalar code performs it.
#pragma once

#if !defined(__CUDACC__) && defined(__AVX2__)
#include <immintrin.h>

#include <cstdint>

namespace octrace {
OCTRACE_ISA_BEGIN
namespace simd {

/// A lane mask: all ones where true.
struct vmask8 {
  __m256 m;
  int bits() const { return _mm256_movemask_ps(m); }
  friend vmask8 operator|(vmask8 a, vmask8 b) { return {_mm256_or_ps(a.m, b.m)}; }
  friend vmask8 operator&(vmask8 a, vmask8 b) { return {_mm256_and_ps(a.m, b.m)}; }
};

struct vfloat8 {
  static constexpr uint32_t kWidth = 8;
  __m256 v;
  vfloat8() = default;
  vfloat8(float x) : v(_mm256_set1_ps(x)) {}  // NOLINT: broadcasts, as a scalar mixes with a float
  explicit vfloat8(__m256 x) : v(x) {}
  /// p[0..k) and zeros after: nothing past p[k-1] is read.
  static vfloat8 load(const float* p, uint32_t k) {
    const __m256i used = _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(k)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    return vfloat8(_mm256_maskload_ps(p, used));
  }
  friend vfloat8 operator+(vfloat8 a, vfloat8 b) { return vfloat8(_mm256_add_ps(a.v, b.v)); }
  friend vfloat8 operator-(vfloat8 a, vfloat8 b) { return vfloat8(_mm256_sub_ps(a.v, b.v)); }
  friend vfloat8 operator*(vfloat8 a, vfloat8 b) { return vfloat8(_mm256_mul_ps(a.v, b.v)); }
  friend vmask8 operator<(vfloat8 a, vfloat8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ)}; }
  friend vmask8 operator>(vfloat8 a, vfloat8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ)}; }
  /// The sign bit cleared, as abs_f gives for every number (NaN aside).
  friend vfloat8 lane_abs(vfloat8 a) { return vfloat8(_mm256_andnot_ps(_mm256_set1_ps(-0.0f), a.v)); }
  /// a > b ? a : b, as max_f: vmaxps returns its first operand where it is greater, else the second.
  friend vfloat8 lane_max(vfloat8 a, vfloat8 b) { return vfloat8(_mm256_max_ps(a.v, b.v)); }
};

}  // namespace simd
OCTRACE_ISA_END
}  // namespace octrace

#endif
