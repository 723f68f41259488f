// Minimal 3-vectors for host+device code: no std containers, no allocation.
#pragma once
#include "config.h"

namespace octrace {

struct Vec3 {
  float x, y, z;
  OCTRACE_HD_INLINE float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  OCTRACE_HD_INLINE float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
};

OCTRACE_ISA_BEGIN

OCTRACE_HD inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
OCTRACE_HD inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
OCTRACE_HD inline Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
OCTRACE_HD inline bool operator==(Vec3 a, Vec3 b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
OCTRACE_HD inline float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
OCTRACE_HD inline Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
OCTRACE_HD inline float abs_f(float a) { return a < 0.0f ? -a : a; }
OCTRACE_HD inline float min_f(float a, float b) { return a < b ? a : b; }
OCTRACE_HD inline float max_f(float a, float b) { return a > b ? a : b; }
OCTRACE_HD inline double abs_d(double a) { return a < 0.0 ? -a : a; }
OCTRACE_HD inline double max_d(double a, double b) { return a > b ? a : b; }
// True for finite values; written without <cmath> so it compiles everywhere.
OCTRACE_HD inline bool is_finite_f(float a) { return a - a == 0.0f; }
OCTRACE_HD inline bool is_finite(Vec3 a) { return is_finite_f(a.x) && is_finite_f(a.y) && is_finite_f(a.z); }

/// One lane of the host's lane types (src/cpu/lane_types.h), so that the walk's pieces are
/// written once for one lane and for many: the scalar ?:, mask first.
template <class T>
OCTRACE_HD inline T select(bool m, T if_true, T if_false) { return m ? if_true : if_false; }
/// x where m, else 0.
OCTRACE_HD inline uint32_t masked(bool m, uint32_t x) { return m ? x : 0u; }
/// x[axis].
template <class F>
OCTRACE_HD inline F on_axis(const F x[3], uint32_t axis) { return x[axis]; }
/// The axis after `a`, cyclically: a == 2 ? 0 : a + 1.
OCTRACE_HD inline uint32_t next_axis(uint32_t a) { return a == 2u ? 0u : a + 1u; }
/// The float truncated toward zero, for 0 <= x < 2^31 (the lanes convert as signed).
OCTRACE_HD inline uint32_t to_uint(float x) { return static_cast<uint32_t>(x); }
OCTRACE_HD inline uint32_t min_u(uint32_t a, uint32_t b) { return a < b ? a : b; }
/// x as a float, for 0 <= x < 2^31 (the lanes convert as signed): exact below 2^24.
OCTRACE_HD inline float to_float(uint32_t x) { return static_cast<float>(static_cast<int32_t>(x)); }
/// The float whose bits are x.
OCTRACE_HD inline float bits_to_float(uint32_t x) {
#if defined(__CUDA_ARCH__)
  return __uint_as_float(x);
#else
  return __builtin_bit_cast(float, x);
#endif
}

/// A direction component of a direction scaled so its largest component is 1, with a zero (or
/// vanishing) value replaced by +-2^-60: an infinitesimal tilt that keeps every Plücker product
/// and slab distance meaningful, so rays along an axis or inside a cell face are ordinary. The
/// tilt moves the ray by 2^-60 per unit of travel, far below float resolution of any hit.
constexpr float kDirectionTilt = 8.6736174e-19f;  // 2^-60
template <class F>
OCTRACE_HD inline F tilted(F d) {
  return select(abs_f(d) < F(kDirectionTilt), select(d < F(0.0f), F(-kDirectionTilt), F(kDirectionTilt)), d);
}

OCTRACE_ISA_END
}  // namespace octrace
