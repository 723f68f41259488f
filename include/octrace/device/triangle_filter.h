// A float filter in front of the exact (double) watertight test: it rules out the triangles
// that the ray surely misses, so that only hits and near misses pay for the double test.
//
// The filter evaluates WBW's edge functions (triangle.h) in float, with the shear's slopes
// rounded to float, and bounds their error against the double test's (docs/design.md, "The
// float filter"). A triangle is ruled out only where one edge function is below -B and another
// above B, B covering that error and the test's 1e-7 edge tolerance: then the double test
// rejects it too, whatever the sign of its determinant. So the filter changes no answer, only
// which triangles reach the double test. One body serves one lane (`float`, the device and the
// scalar walk) and the host's float lanes (`vfloat<8>`, src/cpu/lane_types.h: eight triangles
// at once).
#pragma once

#include "config.h"
#include "triangle.h"
#include "triangle_run.h"

namespace octrace {
OCTRACE_ISA_BEGIN

namespace filter {

constexpr float kRound = 5.9604645e-8f;  // 2^-24, float's unit roundoff
/// Above this (in |q|_1, the vertices from the origin) products could overflow: no verdict.
constexpr float kLargest = 1e18f;
/// An absolute floor under the error bound: roundings of subnormal results are absolute, at
/// most 2^-150 each.
constexpr float kFloor = 7.8886091e-31f;  // 2^-100

/// True (lane by lane) where the double test of the triangle whose vertices, minus the ray's
/// origin in float, are q[vertex][axis] surely rejects it on its edges.
///
/// The bound (docs/design.md): each sheared coordinate p is within delta = 4.02 * 2^-24 * L of
/// the one the double test computes (L = max |q|_1 over the vertices), so each edge function is
/// within 20.1 * 2^-24 * L * P + 32.4 * 2^-48 * L^2 of the double one (P = max |p|); err below
/// is 24 * 2^-24 * L * (P + 2 * 2^-24 * L), rounded in float by less than 4 * 2^-24 of itself.
/// The double test accepts when all three edge functions, signed by the determinant, are
/// >= -1e-7 |det|, and |det| <= |u| + |v| + |w| + 3 err: so below -B and above +B, with B = err +
/// 1.000001e-7 (|u| + |v| + |w| + 3 err), no sign of the determinant accepts.
template <class F>
OCTRACE_HD inline auto surely_missed(const RayShear& s, const F (&q)[3][3]) {
  const F sx(s.fsx), sy(s.fsy);
  F px[3], py[3], len(0.0f), big(0.0f);
  for (int k = 0; k < 3; ++k) {
    px[k] = q[k][s.kx] - sx * q[k][s.kz];
    py[k] = q[k][s.ky] - sy * q[k][s.kz];
    len = max_f(len, abs_f(q[k][0]) + abs_f(q[k][1]) + abs_f(q[k][2]));
    big = max_f(big, max_f(abs_f(px[k]), abs_f(py[k])));
  }
  const F u = px[2] * py[1] - py[2] * px[1];
  const F v = px[0] * py[2] - py[0] * px[2];
  const F w = px[1] * py[0] - py[1] * px[0];
  const F err = F(24.0f * kRound) * len * (big + F(2.0f * kRound) * len) + F(kFloor);
  const F bound = err + F(1.000001e-7f) * (abs_f(u) + abs_f(v) + abs_f(w) + F(3.0f) * err);
  const F low = F(0.0f) - bound;
  return (len < F(kLargest)) & ((u < low) | (v < low) | (w < low)) & ((u > bound) | (v > bound) | (w > bound));
}

}  // namespace filter

/// The filter for triangle i of `run` against one ray: true when the double test surely
/// rejects it.
OCTRACE_HD inline bool surely_missed(const RayShear& s, const Ray& ray, const TriangleRun& run, uint32_t i) {
  float q[3][3];
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) q[k][a] = run.coordinate(3 * k + a, i) - ray.org[a];
  return static_cast<bool>(filter::surely_missed(s, q));
}

OCTRACE_ISA_END
}  // namespace octrace
