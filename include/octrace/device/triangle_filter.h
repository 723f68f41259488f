// A float filter in front of the exact (double) watertight test: it rules out the triangles
// that the ray surely misses, and those whose plane it meets surely outside its window (before
// tmin, or beyond the nearest hit so far), so that only hits and near misses pay for the
// double test.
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

/// Above this |q|_1 the plane's products (L^3 and more) could overflow: no verdict on t.
constexpr float kLargestForPlane = 1e12f;

/// WBW's edge functions of the triangle whose vertices, minus the ray's origin in float, are
/// q[vertex][axis], in float, with what the bounds below take from them.
template <class F>
struct EdgeFunctions {
  F u, v, w;
  F err;  ///< each is within err of the double test's
  F len;  ///< L = max |q|_1 over the vertices
  F sum;  ///< |u| + |v| + |w|
};

/// The edges' bound (docs/design.md, "The float filter"): each sheared coordinate p is within
/// delta = 4.02 * 2^-24 * L of the one the double test computes, so each edge function is
/// within 20.1 * 2^-24 * L * P + 32.4 * 2^-48 * L^2 of the double one (P = max |p|); err is
/// 24 * 2^-24 * L * (P + 2 * 2^-24 * L), rounded in float by less than 4 * 2^-24 of itself.
template <class F>
OCTRACE_HD inline EdgeFunctions<F> edge_functions(const RayShear& s, const F (&q)[3][3]) {
  const F sx(s.fsx), sy(s.fsy);
  F px[3], py[3], len(0.0f), big(0.0f);
  for (int k = 0; k < 3; ++k) {
    px[k] = q[k][s.kx] - sx * q[k][s.kz];
    py[k] = q[k][s.ky] - sy * q[k][s.kz];
    len = max_f(len, abs_f(q[k][0]) + abs_f(q[k][1]) + abs_f(q[k][2]));
    big = max_f(big, max_f(abs_f(px[k]), abs_f(py[k])));
  }
  EdgeFunctions<F> e;
  e.u = px[2] * py[1] - py[2] * px[1];
  e.v = px[0] * py[2] - py[0] * px[2];
  e.w = px[1] * py[0] - py[1] * px[0];
  e.err = F(24.0f * kRound) * len * (big + F(2.0f * kRound) * len) + F(kFloor);
  e.len = len;
  e.sum = abs_f(e.u) + abs_f(e.v) + abs_f(e.w);
  return e;
}

/// True (lane by lane) where the double test surely rejects the triangle on its edges. It
/// accepts when all three edge functions, signed by the determinant, are >= -1e-7 |det|, and
/// |det| <= |u| + |v| + |w| + 3 err: so below -B and above +B, with B = err + 1.000001e-7
/// (|u| + |v| + |w| + 3 err), no sign of the determinant accepts.
template <class F>
OCTRACE_HD inline auto surely_missed(const EdgeFunctions<F>& e) {
  const F bound = e.err + F(1.000001e-7f) * (e.sum + F(3.0f) * e.err);
  const F low = F(0.0f) - bound;
  return (e.len < F(kLargest)) & ((e.u < low) | (e.v < low) | (e.w < low)) & ((e.u > bound) | (e.v > bound) | (e.w > bound));
}

/// True (lane by lane) where the double test surely finds the t of the triangle's plane below
/// tmin or above `limit` (which may be infinite). Its t is X / |det|, X = +-(its
/// plane_numerator) t_scale signed by det (triangle.h). The same numerator in float is within
/// num_err of the exact one (twice the bound derived in docs/design.md), det within det_err of
/// the double test's; where |det| is more than twice det_err, t lies between (X -+ X_err) /
/// (|det| -+ det_err), and the window test is decided on those ends, cross-multiplied, with 8
/// roundings of slack.
template <class F>
OCTRACE_HD inline auto surely_outside(const RayShear& s, const F (&q)[3][3], const EdgeFunctions<F>& edges, F tmin, F limit) {
  F e[3], f[3], e_max(0.0f), f_max(0.0f);
  for (int a = 0; a < 3; ++a) {
    e[a] = q[1][a] - q[0][a];
    f[a] = q[2][a] - q[0][a];
    e_max = max_f(e_max, abs_f(e[a]));
    f_max = max_f(f_max, abs_f(f[a]));
  }
  const F len = edges.len;
  const F num = q[0][0] * (e[1] * f[2] - e[2] * f[1]) + q[0][1] * (e[2] * f[0] - e[0] * f[2]) + q[0][2] * (e[0] * f[1] - e[1] * f[0]);
  const F num_err = F(32.0f * kRound) * len * (e_max * f_max + len * (e_max + f_max)) + F(128.0f * kRound * kRound) * len * len * len + F(kFloor);
  const F det = edges.u + edges.v + edges.w;
  const F det_size = abs_f(det);
  const F det_err = F(8.0f) * edges.err + F(8.0f * kRound) * (edges.sum + det_size);
  const F scaled = num * F(s.ft_scale);
  const F x = select(det < F(0.0f), F(0.0f) - scaled, scaled);
  const F x_err = F(2.0f) * (num_err + F(4.0f * kRound) * abs_f(num)) * F(abs_f(s.ft_scale)) + F(8.0f * kRound) * abs_f(x);
  const F d_lo = det_size - det_err, d_hi = det_size + det_err;
  const F below = min_f(tmin * d_lo, tmin * d_hi), above = max_f(limit * d_lo, limit * d_hi);
  const F slack(8.0f * kRound);
  const auto decided = (len < F(kLargestForPlane)) & (det_size > F(2.0f) * det_err) & (abs_f(x) + x_err < F(1e38f));
  return decided & ((x + x_err < below - slack * abs_f(below)) | (x - x_err > above + slack * abs_f(above)));
}

}  // namespace filter

/// A float at or above t (t may be infinite): t rounded to float is within 2^-24 of itself (or
/// below the smallest normal, or at most one float below it past the largest), and 2^-22 of it
/// plus 1e-37 lifts it past t; a window's end the filter may use for the double t of the
/// nearest hit so far.
OCTRACE_HD inline float float_at_least(double t) {
  const float f = static_cast<float>(t);
  return f + abs_f(f) * 2.4e-7f + 1e-37f;
}

/// The filter takes a leaf's triangles this many at a time, the host's lanes (vfloat<8>) as
/// the device's one at a time, with the window's end as it stood before each group: so every
/// backend passes the same triangles to the double test, and counts the same exact tests.
constexpr uint32_t kFilterGroup = 8;

/// The end of the window the filter may use: tmax, or the nearest hit so far where closer (a
/// triangle beyond it cannot replace it: closer() needs t <= best.t).
OCTRACE_HD inline float filter_limit(const Ray& ray, const Nearest& best) { return min_f(ray.tmax, float_at_least(best.t)); }

/// The filter for triangle i of `run` against one ray and the window [ray.tmin, limit]: true
/// when the double test surely rejects it, on its edges or on its plane.
OCTRACE_HD inline bool surely_rejected(const RayShear& s, const Ray& ray, const TriangleRun& run, uint32_t i, float limit) {
  float q[3][3];
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) q[k][a] = run.coordinate(3 * k + a, i) - ray.org[a];
  const filter::EdgeFunctions<float> e = filter::edge_functions(s, q);
  return filter::surely_missed(e) || filter::surely_outside(s, q, e, ray.tmin, limit);
}

OCTRACE_ISA_END
}  // namespace octrace
