// Watertight ray/triangle intersection: Woop, Benthin, Wald, "Watertight Ray/Triangle
// Intersection", JCGT 2(1), 2013. Rays through a shared edge or vertex hit at least one of the
// triangles that share it, so closed meshes have no cracks.
#pragma once
#include <cstdint>

#include "config.h"
#include "ray.h"
#include "vec.h"

namespace octrace {

/// One triangle as the test takes it: the three vertices in world space and the index of the
/// triangle in the input mesh. (Leaves store their triangles transposed: triangle_run.h.)
struct Triangle {
  Vec3 v0, v1, v2;
  uint32_t prim;
};

OCTRACE_ISA_BEGIN

/// Per-ray constants of the watertight test (WBW 2013, §3): the dominant axis of the direction
/// becomes z, and a shear maps the direction onto +z.
///
/// The test runs in double. In float, the shear of vertices taken relative to a distant origin
/// rounds by about 2^-24 times the distance, which for a small triangle seen from afar is
/// 1e-5 of its size in barycentric terms: rays aimed at vertices and silhouette edges of the
/// Stanford meshes then disagreed with a float64 reference (raycheck `vertex` rays: 172 wrong
/// in 100k). Differences of floats are exact in double and the edge functions stay exactly
/// antisymmetric, so the test keeps WBW's watertightness and becomes exact to ~1e-16.
constexpr double kEdgeTolerance = 1e-7;

struct RayShear {
  double org[3];
  int kx, ky, kz;
  double sx, sy;
  /// t = t_scale * plane_numerator() / det: 1 / dz with the sign of the determinant of the
  /// axes (kx, ky, kz), -1 for their even order and +1 where kx and ky were swapped.
  double t_scale;
  float fsx, fsy, ft_scale;  ///< sx, sy and t_scale rounded to float, for the float filter (triangle_filter.h)
};

/// a . ((b - a) x (c - a)) in double, the vertices relative to the ray origin: a . (b x c), the
/// numerator of t up to its sign. WBW 2013 take it from the sheared edge functions, which round
/// to about 1e-16 where it is zero; with tmin = 0, 22% of the rays leaving a flat mesh at a
/// slant got t = -1e-17 and missed the triangle they start on. This form is exactly zero when
/// the origin shares an axis-aligned plane with the triangle (the edges' cross product is then
/// normal to that axis, and the origin's offset along it is zero), or is the first vertex. The
/// edges are exact differences of floats, so it keeps the sheared form's accuracy from far
/// away, where a . (b x c) itself would cancel terms of distance^3 (1e-4 of t at 10^4 sizes).
OCTRACE_HD inline double plane_numerator(const double a[3], const double b[3], const double c[3]) {
  const double e[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, f[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  return a[0] * (e[1] * f[2] - e[2] * f[1]) + a[1] * (e[2] * f[0] - e[0] * f[2]) + a[2] * (e[0] * f[1] - e[1] * f[0]);
}

/// A bound on the rounding of the test's determinant (docs/design.md, "Edge-on triangles"):
/// |det - exact det| <= 70 * 2^-53 * len * big + 96 * 2^-106 * len^2, where len is the largest
/// |q|_1 of the vertices relative to the origin and big the largest |sheared coordinate|; this
/// is 128 * 2^-53 * len * (big + 2^-53 * len), margin for its own rounding included. A ray
/// in the triangle's plane (exact det = 0) is then always refused, as is every ray against a
/// collinear triangle: the sheared coordinates round, so the computed det of such a ray was a
/// tiny number of either sign that passed the edge test, and a mesh on a coarse float grid (far
/// from the origin) gave hits at t = 0 on segments and on faces seen edge-on (raycheck).
OCTRACE_HD inline double det_rounding(double len, double big) { return 0x1p-46 * len * (big + 0x1p-53 * len); }

OCTRACE_HD inline RayShear make_shear(const Ray& ray) {
  const float ax = abs_f(ray.dir.x), ay = abs_f(ray.dir.y), az = abs_f(ray.dir.z);
  RayShear s;
  for (int a = 0; a < 3; ++a) s.org[a] = ray.org[a];
  s.kz = ax > ay ? (ax > az ? 0 : 2) : (ay > az ? 1 : 2);
  s.kx = s.kz == 2 ? 0 : s.kz + 1;
  s.ky = s.kx == 2 ? 0 : s.kx + 1;
  // Swapping kx and ky keeps the winding, so both orientations are accepted alike.
  const bool swapped = ray.dir[s.kz] < 0.0f;
  if (swapped) {
    const int k = s.kx;
    s.kx = s.ky;
    s.ky = k;
  }
  const double dz = ray.dir[s.kz];
  s.sx = ray.dir[s.kx] / dz;
  s.sy = ray.dir[s.ky] / dz;
  s.t_scale = (swapped ? 1.0 : -1.0) / dz;  // exact: a sign times the quotient
  s.fsx = static_cast<float>(s.sx);
  s.fsy = static_cast<float>(s.sy);
  s.ft_scale = static_cast<float>(s.t_scale);
  return s;
}

/// Tests one triangle against the window [tmin, tmax] and replaces `best` when the hit is
/// closer under the shared tie rule, both on the double t (in_window, closer). Returns true
/// when it replaced it.
OCTRACE_HD inline bool intersect(const RayShear& s, const Triangle& tri, float tmin, float tmax, Nearest& best) {
  if (static_cast<int32_t>(tri.prim) == best.skip) return false;
  double a[3], b[3], c[3];
  for (int k = 0; k < 3; ++k) {
    a[k] = static_cast<double>(tri.v0[k]) - s.org[k];
    b[k] = static_cast<double>(tri.v1[k]) - s.org[k];
    c[k] = static_cast<double>(tri.v2[k]) - s.org[k];
  }
  const double ax = a[s.kx] - s.sx * a[s.kz], ay = a[s.ky] - s.sy * a[s.kz];
  const double bx = b[s.kx] - s.sx * b[s.kz], by = b[s.ky] - s.sy * b[s.kz];
  const double cx = c[s.kx] - s.sx * c[s.kz], cy = c[s.ky] - s.sy * c[s.kz];
  const double u = cx * by - cy * bx;
  const double v = ax * cy - ay * cx;
  const double w = bx * ay - by * ax;
  const double det = u + v + w;
  const double* vertices[3] = {a, b, c};
  const double sheared[6] = {ax, ay, bx, by, cx, cy};
  double len = 0.0, big = 0.0;
  for (const double* q : vertices) len = max_d(len, (abs_d(q[0]) + abs_d(q[1])) + abs_d(q[2]));
  for (double p : sheared) big = max_d(big, abs_d(p));
  // Zero-area triangles, and triangles seen edge-on to within the rounding, are not hit (a NaN
  // det neither).
  if (!(abs_d(det) > det_rounding(len, big))) return false;
  // Edges are inclusive by kEdgeTolerance in barycentric terms. A ray aimed exactly at a
  // vertex or a silhouette edge carries a float32 direction that misses it by rounding; the
  // float64 reference (shared/tools/raycheck) counts such rays as hits with the same 1e-7, and
  // so do we. A more inclusive test stays watertight.
  const double slack = -kEdgeTolerance * (det > 0.0 ? det : -det);
  const double su = det > 0.0 ? u : -u, sv = det > 0.0 ? v : -v, sw = det > 0.0 ? w : -w;
  if (su < slack || sv < slack || sw < slack) return false;
  const double inv_det = 1.0 / det;
  // The shear maps the direction onto z with determinant 1, so u a_z + v b_z + w c_z, WBW's
  // numerator, is the determinant of the sheared vertices: -+ a . (b x c), the sign in t_scale.
  const double t = plane_numerator(a, b, c) * s.t_scale * inv_det;
  if (!in_window(t, tmin, tmax)) return false;
  const int32_t prim = static_cast<int32_t>(tri.prim);
  if (!closer(t, prim, best)) return false;
  best.t = t;
  best.hit = {static_cast<float>(t), prim, static_cast<float>(v * inv_det), static_cast<float>(w * inv_det)};
  return true;
}

OCTRACE_ISA_END
}  // namespace octrace
