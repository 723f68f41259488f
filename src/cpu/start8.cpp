// start_walk8: start_walk() of traverse_octree.h, lane by lane; the comments there say why
// each operation is there, the ones here only what is different.
#include "start8.h"

#if !defined(__CUDACC__) && defined(__AVX2__)
#include <immintrin.h>

namespace octrace {

namespace {

inline __m256 set(float x) { return _mm256_set1_ps(x); }
inline __m256 select(__m256 if_false, __m256 if_true, __m256 mask) { return _mm256_blendv_ps(if_false, if_true, mask); }
inline __m256 gt(__m256 a, __m256 b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
inline __m256 le(__m256 a, __m256 b) { return _mm256_cmp_ps(a, b, _CMP_LE_OQ); }
inline __m256 finite(__m256 x) { return _mm256_cmp_ps(_mm256_sub_ps(x, x), _mm256_setzero_ps(), _CMP_EQ_OQ); }
// |x| with the sign bit cleared. abs_f() keeps -0 as -0; no result below depends on the sign
// of a zero magnitude (a zero `big` is refused either way, and 0 * 4e-7 + 1e-30 is 1e-30).
inline __m256 magnitude(__m256 x) { return _mm256_andnot_ps(set(-0.0f), x); }
// min_f(a, b) = a < b ? a : b and max_f(a, b) = a > b ? a : b are exactly MINPS / MAXPS.
inline __m256 min_f8(__m256 a, __m256 b) { return _mm256_min_ps(a, b); }
inline __m256 max_f8(__m256 a, __m256 b) { return _mm256_max_ps(a, b); }
inline __m256 tilted8(__m256 d) {
  const __m256 tilt = select(set(kDirectionTilt), set(-kDirectionTilt), _mm256_cmp_ps(d, _mm256_setzero_ps(), _CMP_LT_OQ));
  return select(d, tilt, _mm256_cmp_ps(magnitude(d), set(kDirectionTilt), _CMP_LT_OQ));
}

}  // namespace

void start_walk8(const OctreeView& v, const Ray* rays, uint32_t n, WalkRay* out) {
  for (uint32_t l = 0; l < n; ++l) {
    out[l].cell = kNoCell;
    out[l].org[3] = out[l].dir[3] = out[l].high[3] = out[l].sign[3] = 0.0f;
  }
  if (v.leaf_count == 0 || n == 0) return;
  // The rays, transposed: field k of ray l is word 8 l + k. Lanes past n read ray 0.
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i used = _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(n)), lane);
  const __m256i at = _mm256_and_si256(_mm256_slli_epi32(lane, 3), used);
  const float* base = &rays[0].org.x;
  __m256 org[3], dir[3];
  for (int a = 0; a < 3; ++a) {
    org[a] = _mm256_i32gather_ps(base + a, at, 4);
    dir[a] = _mm256_i32gather_ps(base + 4 + a, at, 4);
  }
  const __m256 tmin = _mm256_i32gather_ps(base + 3, at, 4), tmax = _mm256_i32gather_ps(base + 7, at, 4);
  const __m256 zero = _mm256_setzero_ps();

  // is_valid()
  __m256 ok = _mm256_and_ps(_mm256_castsi256_ps(used), _mm256_and_ps(finite(tmin), le(tmin, tmax)));
  __m256 nonzero = zero;
  for (int a = 0; a < 3; ++a) {
    ok = _mm256_and_ps(ok, _mm256_and_ps(finite(org[a]), finite(dir[a])));
    nonzero = _mm256_or_ps(nonzero, _mm256_cmp_ps(dir[a], zero, _CMP_NEQ_UQ));
  }
  ok = _mm256_and_ps(ok, nonzero);

  __m256 o[3], d[3], big = zero;
  const __m256 size = set(v.root_size);
  for (int a = 0; a < 3; ++a) {
    o[a] = _mm256_div_ps(_mm256_sub_ps(org[a], set(v.root_lo[a])), size);
    d[a] = _mm256_div_ps(dir[a], size);
    big = max_f8(big, magnitude(d[a]));
  }
  ok = _mm256_and_ps(ok, _mm256_and_ps(gt(big, zero), finite(big)));
  const __m256 inv_big = _mm256_div_ps(set(1.0f), big);
  __m256 da[3], high[3], inv[3], t_in = set(-kInf), t_out = set(kInf);
  __m256i corner = _mm256_setzero_si256(), in_axis = _mm256_setzero_si256();
  for (int a = 0; a < 3; ++a) {
    da[a] = tilted8(_mm256_mul_ps(d[a], inv_big));
    const __m256 up = gt(da[a], zero);
    high[a] = _mm256_and_ps(up, set(1.0f));
    corner = _mm256_or_si256(corner, _mm256_and_si256(_mm256_castps_si256(up), _mm256_set1_epi32(1 << a)));
    inv[a] = _mm256_div_ps(set(1.0f), da[a]);
    const __m256 near = _mm256_mul_ps(_mm256_sub_ps(select(set(1.0f), zero, up), o[a]), inv[a]);
    const __m256 far = _mm256_mul_ps(_mm256_sub_ps(high[a], o[a]), inv[a]);
    const __m256 take = gt(near, t_in);
    t_in = select(t_in, near, take);
    in_axis = _mm256_blendv_epi8(in_axis, _mm256_set1_epi32(a), _mm256_castps_si256(take));
    t_out = min_f8(t_out, far);
  }
  const __m256 tau_min = _mm256_mul_ps(tmin, big), tau_max = _mm256_mul_ps(tmax, big);
  const __m256 from_inside = _mm256_cmp_ps(tau_min, t_in, _CMP_GE_OQ);
  const __m256 tau = select(t_in, tau_min, from_inside);
  ok = _mm256_and_ps(ok, _mm256_and_ps(le(tau, t_out), le(tau, tau_max)));
  __m256 s_in = tau_min, s_out = tau_max;
  for (int a = 0; a < 3; ++a) {
    const __m256 near = _mm256_mul_ps(_mm256_sub_ps(set(v.scene_lo[a]), o[a]), inv[a]);
    const __m256 far = _mm256_mul_ps(_mm256_sub_ps(set(v.scene_hi[a]), o[a]), inv[a]);
    s_in = max_f8(s_in, min_f8(near, far));
    s_out = min_f8(s_out, max_f8(near, far));
  }
  s_out = _mm256_add_ps(s_out, _mm256_add_ps(_mm256_mul_ps(magnitude(s_out), set(4e-7f)), set(1e-30f)));
  ok = _mm256_and_ps(ok, le(s_in, s_out));
  const __m256 skip = gt(s_in, tau);
  const __m256 start = select(tau, s_in, skip);
  __m256 p[3];
  for (int a = 0; a < 3; ++a) p[a] = min_f8(max_f8(_mm256_add_ps(o[a], _mm256_mul_ps(start, da[a])), zero), set(1.0f));

  // §4.1: the cube-map texel of the entry point, for rays entering through the root's face.
  const __m256i entering = _mm256_castps_si256(_mm256_andnot_ps(_mm256_or_ps(from_inside, skip), ok));
  auto next_axis = [](__m256i a) {  // a == 2 ? 0 : a + 1
    return _mm256_blendv_epi8(_mm256_add_epi32(a, _mm256_set1_epi32(1)), _mm256_setzero_si256(), _mm256_cmpeq_epi32(a, _mm256_set1_epi32(2)));
  };
  const __m256i axis_b = next_axis(in_axis), axis_c = next_axis(axis_b);
  auto on_axis = [&](const __m256* x, __m256i axis) {
    __m256 r = x[0];
    for (int a = 1; a < 3; ++a) r = select(r, x[a], _mm256_castsi256_ps(_mm256_cmpeq_epi32(axis, _mm256_set1_epi32(a))));
    return r;
  };
  const __m256i low_side = _mm256_castps_si256(_mm256_cmp_ps(on_axis(high, in_axis), zero, _CMP_NGT_UQ));
  const __m256i face = _mm256_sub_epi32(_mm256_slli_epi32(in_axis, 1), low_side);  // 2a + (high ? 0 : 1)
  const __m256 res = set(static_cast<float>(v.map_res));
  const __m256i last = _mm256_set1_epi32(static_cast<int>(v.map_res - 1u));
  const __m256i ub = _mm256_min_epu32(_mm256_cvttps_epi32(_mm256_mul_ps(on_axis(p, axis_b), res)), last);
  const __m256i uc = _mm256_min_epu32(_mm256_cvttps_epi32(_mm256_mul_ps(on_axis(p, axis_c), res)), last);
  const __m256i width = _mm256_set1_epi32(static_cast<int>(v.map_res));
  const __m256i texel = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_add_epi32(_mm256_mullo_epi32(face, width), uc), width), ub);
  const __m256i no_cell = _mm256_set1_epi32(static_cast<int>(kNoCell));
  const __m256i cell = _mm256_mask_i32gather_epi32(no_cell, reinterpret_cast<const int*>(v.cube_map), texel, entering, 4);

  alignas(32) float lanes[15][8];
  alignas(32) uint32_t ints[2][8];
  for (int a = 0; a < 3; ++a) {
    _mm256_store_ps(lanes[a], p[a]);
    _mm256_store_ps(lanes[3 + a], da[a]);
    _mm256_store_ps(lanes[6 + a], high[a]);
    _mm256_store_ps(lanes[9 + a], select(set(-1.0f), set(1.0f), gt(da[a], zero)));
  }
  _mm256_store_ps(lanes[12], big);
  _mm256_store_ps(lanes[13], _mm256_div_ps(start, big));
  _mm256_store_ps(lanes[14], _mm256_sub_ps(s_out, start));
  _mm256_store_si256(reinterpret_cast<__m256i*>(ints[0]), corner);
  _mm256_store_si256(reinterpret_cast<__m256i*>(ints[1]), cell);
  const int valid = _mm256_movemask_ps(ok);
  for (uint32_t l = 0; l < n; ++l) {
    if (!(valid >> l & 1)) continue;
    WalkRay& w = out[l];
    for (int a = 0; a < 3; ++a) {
      w.org[a] = lanes[a][l];
      w.dir[a] = lanes[3 + a][l];
      w.high[a] = lanes[6 + a][l];
      w.sign[a] = lanes[9 + a][l];
    }
    w.scale = lanes[12][l];
    w.t_start = lanes[13][l];
    w.tau_end = lanes[14][l];
    w.corner = static_cast<int>(ints[0][l]);
    w.cell = ints[1][l];
    // A texel covered by several leaves, or a ray starting inside: located exactly.
    if (w.cell == kNoCell) w.cell = detail::locate_leaf(v, w.org);
  }
}

}  // namespace octrace

#endif
