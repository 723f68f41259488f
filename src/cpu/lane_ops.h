// The operations the lane walk (walk_lanes.cpp, start_lanes.cpp) performs on a register of rays, for two
// widths: eight lanes in AVX2 and sixteen in AVX-512. One walk body serves both, as one
// triangle-test body serves two widths in triangle_lanes.h. Every operation is one IEEE
// operation per lane, so each lane computes what the one-ray walk computes.
//
// Masks: AVX2 has no mask registers, so a lane mask there is a vector of all-ones lanes;
// AVX-512 keeps masks in k registers.
#pragma once

#if !defined(__CUDACC__) && defined(__AVX2__)
#include <immintrin.h>

#include <cstdint>

#include "double_lanes.h"

namespace octrace {
OCTRACE_ISA_BEGIN
namespace lanes {

/// Eight lanes, AVX2.
struct Ops8 {
  static constexpr int kWidth = 8;
  using F = __m256;
  using I = __m256i;
  using M = __m256i;
  static F load(const float* p) { return _mm256_load_ps(p); }
  static I load(const uint32_t* p) { return _mm256_load_si256(reinterpret_cast<const __m256i*>(p)); }
  static void store(uint32_t* p, I x) { _mm256_store_si256(reinterpret_cast<__m256i*>(p), x); }
  static F f(float x) { return _mm256_set1_ps(x); }
  static I u(uint32_t x) { return _mm256_set1_epi32(static_cast<int>(x)); }
  static F add(F a, F b) { return _mm256_add_ps(a, b); }
  static F sub(F a, F b) { return _mm256_sub_ps(a, b); }
  static F mul(F a, F b) { return _mm256_mul_ps(a, b); }
  static F min(F a, F b) { return _mm256_min_ps(a, b); }
  static I where(M m, I x) { return _mm256_and_si256(m, x); }  ///< x where m, else 0
  static I bit(M m, uint32_t b) { return where(m, u(b)); }  ///< b where m, else 0
  static M invert(M m) { return _mm256_xor_si256(m, _mm256_set1_epi32(-1)); }
  static I add(I a, I b) { return _mm256_add_epi32(a, b); }
  static I sub(I a, I b) { return _mm256_sub_epi32(a, b); }
  static I mul(I a, I b) { return _mm256_mullo_epi32(a, b); }
  static I bit_and(I a, I b) { return _mm256_and_si256(a, b); }
  static I bit_or(I a, I b) { return _mm256_or_si256(a, b); }
  static I shift_right(I a, I by) { return _mm256_srlv_epi32(a, by); }
  static I shift_left(I a, I by) { return _mm256_sllv_epi32(a, by); }
  static I shift_right(I a, int by) { return _mm256_srli_epi32(a, by); }
  static I shift_left(I a, int by) { return _mm256_slli_epi32(a, by); }
  static M both(M a, M b) { return _mm256_and_si256(a, b); }
  static M but_not(M a, M b) { return _mm256_andnot_si256(b, a); }  ///< a and not b
  static I blend(M m, I if_false, I if_true) { return _mm256_blendv_epi8(if_false, if_true, m); }
  static I gather(M m, const int* base, I at) { return _mm256_mask_i32gather_epi32(_mm256_setzero_si256(), base, at, m, 4); }
  static F gather(M m, const float* base, I at) {
    return _mm256_mask_i32gather_ps(_mm256_setzero_ps(), base, at, _mm256_castsi256_ps(m), 4);
  }
  static int bits(M m) { return _mm256_movemask_ps(_mm256_castsi256_ps(m)); }
  static M mask(int bits) {
    const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    return _mm256_cmpeq_epi32(_mm256_and_si256(u(static_cast<uint32_t>(bits)), bit), bit);
  }
  // For the ray setup (start_lanes.cpp).
  static void store(float* p, F x) { _mm256_store_ps(p, x); }
  static F div(F a, F b) { return _mm256_div_ps(a, b); }
  static F max(F a, F b) { return _mm256_max_ps(a, b); }
  static F magnitude(F x) { return _mm256_andnot_ps(f(-0.0f), x); }  ///< the sign bit cleared
  static F select(M m, F if_false, F if_true) { return _mm256_blendv_ps(if_false, if_true, _mm256_castsi256_ps(m)); }
  template <int Predicate>
  static M compare(F a, F b) { return _mm256_castps_si256(_mm256_cmp_ps(a, b, Predicate)); }
  static M equal(I a, I b) { return _mm256_cmpeq_epi32(a, b); }
  static M either(M a, M b) { return _mm256_or_si256(a, b); }
  static I truncate(F x) { return _mm256_cvttps_epi32(x); }
  static F to_float(I x) { return _mm256_cvtepi32_ps(x); }
  static F bits_to_float(I x) { return _mm256_castsi256_ps(x); }
  static I min(I a, I b) { return _mm256_min_epu32(a, b); }  ///< unsigned
  static I lane_index() { return _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7); }
  /// The eight words of each of n <= 8 consecutive rays (Ray: org, tmin, dir, tmax), transposed:
  /// word k of ray l in lane l of field[k]; lanes from n on 0. Eight loads and an 8 x 8
  /// transpose in registers, where eight gathers cost several times as much (the ray setup was
  /// a tenth of a camera's frame).
  static void load_rays(const float* rays, int n, F (&field)[8]) {
    F r[8];
    for (int l = 0; l < 8; ++l) r[l] = l < n ? _mm256_loadu_ps(rays + 8 * l) : _mm256_setzero_ps();
    transpose(r, field);
  }
  /// Words [0, words) of the record at base + at in each lane of m, transposed as load_rays
  /// transposes rays: word k of lane l's record in lane l of field[k], 0 in lanes outside m and
  /// in fields from `words` on. Masked loads read no word past a record, nor any for a lane
  /// outside m. Eight loads and a transpose instead of a gather per word.
  static void load_rows(M m, const int* base, I at, int words, I (&field)[8]) {
    alignas(32) int32_t from[8], on[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(from), _mm256_and_si256(at, m));
    _mm256_store_si256(reinterpret_cast<__m256i*>(on), m);
    const __m256i first = _mm256_cmpgt_epi32(_mm256_set1_epi32(words), lane_index());
    F r[8], f[8];
    for (int l = 0; l < 8; ++l) r[l] = _mm256_castsi256_ps(_mm256_maskload_epi32(base + from[l], _mm256_and_si256(first, _mm256_set1_epi32(on[l]))));
    transpose(r, f);
    for (int k = 0; k < 8; ++k) field[k] = _mm256_castps_si256(f[k]);
  }
  /// The 8 x 8 transpose in registers: word k of r[l] to lane l of field[k].
  static void transpose(const F (&r)[8], F (&field)[8]) {
    F t[8], q[8];
    for (int h = 0; h < 2; ++h) {  // rays 4h .. 4h + 3: words k and k + 4 of each in q[4h + k]
      const F* x = r + 4 * h;
      t[4 * h] = _mm256_unpacklo_ps(x[0], x[1]), t[4 * h + 1] = _mm256_unpackhi_ps(x[0], x[1]);
      t[4 * h + 2] = _mm256_unpacklo_ps(x[2], x[3]), t[4 * h + 3] = _mm256_unpackhi_ps(x[2], x[3]);
      q[4 * h] = _mm256_shuffle_ps(t[4 * h], t[4 * h + 2], _MM_SHUFFLE(1, 0, 1, 0));
      q[4 * h + 1] = _mm256_shuffle_ps(t[4 * h], t[4 * h + 2], _MM_SHUFFLE(3, 2, 3, 2));
      q[4 * h + 2] = _mm256_shuffle_ps(t[4 * h + 1], t[4 * h + 3], _MM_SHUFFLE(1, 0, 1, 0));
      q[4 * h + 3] = _mm256_shuffle_ps(t[4 * h + 1], t[4 * h + 3], _MM_SHUFFLE(3, 2, 3, 2));
    }
    for (int k = 0; k < 4; ++k) {
      field[k] = _mm256_permute2f128_ps(q[k], q[4 + k], 0x20);
      field[k + 4] = _mm256_permute2f128_ps(q[k], q[4 + k], 0x31);
    }
  }
  // Doubles, half a register at a time (the start point of far origins, start_lanes.cpp): the
  // arithmetic of the triangle test's double lanes, and the conversions to and from them.
  using Doubles = simd::TriangleLanes4;
  static Doubles::D half_to_double(F x, int half) { return _mm256_cvtps_pd(half ? _mm256_extractf128_ps(x, 1) : _mm256_castps256_ps128(x)); }
  static F from_doubles(Doubles::D low, Doubles::D high) {
    return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm256_cvtpd_ps(low)), _mm256_cvtpd_ps(high), 1);
  }
};

#if OCTRACE_TRIANGLE_LANES8  // AVX-512 F and VL
#define OCTRACE_LANES16 1
/// Sixteen lanes, AVX-512: half the instructions per lane-step of Ops8, so the out-of-order
/// window holds twice as many rays' record loads in flight.
struct Ops16 {
  static constexpr int kWidth = 16;
  using F = __m512;
  using I = __m512i;
  using M = __mmask16;
  // The maskz forms with every lane set: GCC 12 warns that the plain forms read an
  // uninitialized register.
  static constexpr M kAll = 0xFFFF;
  static F load(const float* p) { return _mm512_load_ps(p); }
  static I load(const uint32_t* p) { return _mm512_load_si512(p); }
  static void store(uint32_t* p, I x) { _mm512_store_si512(p, x); }
  static F f(float x) { return _mm512_set1_ps(x); }
  static I u(uint32_t x) { return _mm512_set1_epi32(static_cast<int>(x)); }
  static F add(F a, F b) { return _mm512_add_ps(a, b); }
  static F sub(F a, F b) { return _mm512_sub_ps(a, b); }
  static F mul(F a, F b) { return _mm512_mul_ps(a, b); }
  static F min(F a, F b) { return _mm512_maskz_min_ps(kAll, a, b); }
  static I where(M m, I x) { return _mm512_maskz_mov_epi32(m, x); }
  static I bit(M m, uint32_t b) { return where(m, u(b)); }
  static M invert(M m) { return static_cast<M>(~m); }
  static I add(I a, I b) { return _mm512_add_epi32(a, b); }
  static I sub(I a, I b) { return _mm512_sub_epi32(a, b); }
  static I mul(I a, I b) { return _mm512_mullo_epi32(a, b); }
  static I bit_and(I a, I b) { return _mm512_and_si512(a, b); }
  static I bit_or(I a, I b) { return _mm512_or_si512(a, b); }
  static I shift_right(I a, I by) { return _mm512_maskz_srlv_epi32(kAll, a, by); }
  static I shift_left(I a, I by) { return _mm512_maskz_sllv_epi32(kAll, a, by); }
  static I shift_right(I a, int by) { return _mm512_maskz_srli_epi32(kAll, a, static_cast<unsigned>(by)); }
  static I shift_left(I a, int by) { return _mm512_maskz_slli_epi32(kAll, a, static_cast<unsigned>(by)); }
  static M both(M a, M b) { return a & b; }
  static M but_not(M a, M b) { return a & static_cast<M>(~b); }
  static I blend(M m, I if_false, I if_true) { return _mm512_mask_blend_epi32(m, if_false, if_true); }
  static I gather(M m, const int* base, I at) { return _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), m, at, base, 4); }
  static F gather(M m, const float* base, I at) { return _mm512_mask_i32gather_ps(_mm512_setzero_ps(), m, at, base, 4); }
  static int bits(M m) { return m; }
  static M mask(int bits) { return static_cast<M>(bits); }
  static void store(float* p, F x) { _mm512_store_ps(p, x); }
  static F div(F a, F b) { return _mm512_div_ps(a, b); }
  static F max(F a, F b) { return _mm512_maskz_max_ps(kAll, a, b); }
  static F magnitude(F x) { return _mm512_castsi512_ps(_mm512_maskz_andnot_epi32(kAll, u(0x80000000u), _mm512_castps_si512(x))); }
  static F select(M m, F if_false, F if_true) { return _mm512_mask_blend_ps(m, if_false, if_true); }
  template <int Predicate>
  static M compare(F a, F b) { return _mm512_cmp_ps_mask(a, b, Predicate); }
  static M equal(I a, I b) { return _mm512_cmpeq_epi32_mask(a, b); }
  static M either(M a, M b) { return a | b; }
  static I truncate(F x) { return _mm512_maskz_cvttps_epi32(kAll, x); }
  static F to_float(I x) { return _mm512_maskz_cvtepi32_ps(kAll, x); }  // maskz: GCC 12 warns of the plain form's undefined source
  static F bits_to_float(I x) { return _mm512_castsi512_ps(x); }
  static I min(I a, I b) { return _mm512_maskz_min_epu32(kAll, a, b); }
  static I lane_index() { return _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15); }
  /// Ops8::load_rows's fields, by a gather per word.
  static void load_rows(M m, const int* base, I at, int words, I (&field)[8]) {
    for (int k = 0; k < 8; ++k) field[k] = k < words ? gather(m, base + k, at) : _mm512_setzero_si512();
  }
  /// Ops8::load_rays for n <= 16 rays: eight at a time, the halves joined.
  static void load_rays(const float* rays, int n, F (&field)[8]) {
    Ops8::F low[8], high[8];
    Ops8::load_rays(rays, n < 8 ? n : 8, low);
    Ops8::load_rays(rays + 64, n > 8 ? n - 8 : 0, high);
    for (int k = 0; k < 8; ++k) field[k] = _mm512_maskz_insertf32x8(kAll, _mm512_castps256_ps512(low[k]), high[k], 1);
  }
  using Doubles = simd::TriangleLanes8;
  static Doubles::D half_to_double(F x, int half) {
    return _mm512_maskz_cvtps_pd(0xFF, half ? _mm512_maskz_extractf32x8_ps(0xFF, x, 1) : _mm512_maskz_extractf32x8_ps(0xFF, x, 0));
  }
  static F from_doubles(Doubles::D low, Doubles::D high) {
    return _mm512_maskz_insertf32x8(kAll, _mm512_castps256_ps512(_mm512_maskz_cvtpd_ps(0xFF, low)), _mm512_maskz_cvtpd_ps(0xFF, high), 1);
  }
};
#else
#define OCTRACE_LANES16 0
#endif

}  // namespace lanes
OCTRACE_ISA_END
}  // namespace octrace

#endif
