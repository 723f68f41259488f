// Watertight ray/triangle intersection: Woop, Benthin, Wald, "Watertight Ray/Triangle
// Intersection", JCGT 2(1), 2013. Rays through a shared edge or vertex hit at least one of the
// triangles that share it, so closed meshes have no cracks.
#pragma once
#include <cstdint>

#include "config.h"
#include "ray.h"
#include "vec.h"

namespace octrace {

/// One triangle reference as stored in leaf order (paper §3, array 2): the three vertices in
/// world space and the index of the triangle in the input mesh.
struct Triangle {
  Vec3 v0, v1, v2;
  uint32_t prim;
};
static_assert(sizeof(Triangle) == 40, "serialized triangle record");

/// Per-ray constants of the watertight test (WBW 2013, §3): the dominant axis of the direction
/// becomes z, and a shear maps the direction onto +z.
struct RayShear {
  Vec3 org;
  int kx, ky, kz;
  float sx, sy, sz;
};

OCTRACE_HD inline RayShear make_shear(const Ray& ray) {
  const float ax = abs_f(ray.dir.x), ay = abs_f(ray.dir.y), az = abs_f(ray.dir.z);
  RayShear s;
  s.org = ray.org;
  s.kz = ax > ay ? (ax > az ? 0 : 2) : (ay > az ? 1 : 2);
  s.kx = s.kz == 2 ? 0 : s.kz + 1;
  s.ky = s.kx == 2 ? 0 : s.kx + 1;
  // Swapping kx and ky keeps the winding, so both orientations are accepted alike.
  if (ray.dir[s.kz] < 0.0f) {
    const int k = s.kx;
    s.kx = s.ky;
    s.ky = k;
  }
  s.sx = ray.dir[s.kx] / ray.dir[s.kz];
  s.sy = ray.dir[s.ky] / ray.dir[s.kz];
  s.sz = 1.0f / ray.dir[s.kz];
  return s;
}

/// Tests one triangle against [tmin, best.t] and replaces `best` when the hit is closer
/// under the shared tie rule. Returns true when it replaced it.
OCTRACE_HD inline bool intersect(const RayShear& s, const Triangle& tri, float tmin, float tmax,
                                 Hit& best) {
  const Vec3 a = tri.v0 - s.org, b = tri.v1 - s.org, c = tri.v2 - s.org;
  const float ax = a[s.kx] - s.sx * a[s.kz], ay = a[s.ky] - s.sy * a[s.kz];
  const float bx = b[s.kx] - s.sx * b[s.kz], by = b[s.ky] - s.sy * b[s.kz];
  const float cx = c[s.kx] - s.sx * c[s.kz], cy = c[s.ky] - s.sy * c[s.kz];
  float u = cx * by - cy * bx;
  float v = ax * cy - ay * cx;
  float w = bx * ay - by * ax;
  // WBW §3.3: an edge function that rounds to exactly zero is recomputed in double, so the
  // sign decision on a shared edge is the same for both triangles.
  if (u == 0.0f || v == 0.0f || w == 0.0f) {
    u = static_cast<float>(static_cast<double>(cx) * by - static_cast<double>(cy) * bx);
    v = static_cast<float>(static_cast<double>(ax) * cy - static_cast<double>(ay) * cx);
    w = static_cast<float>(static_cast<double>(bx) * ay - static_cast<double>(by) * ax);
  }
  if ((u < 0.0f || v < 0.0f || w < 0.0f) && (u > 0.0f || v > 0.0f || w > 0.0f)) return false;
  const float det = u + v + w;
  if (det == 0.0f) return false;  // degenerate in projection: zero-area or seen edge-on
  const float az = s.sz * a[s.kz], bz = s.sz * b[s.kz], cz = s.sz * c[s.kz];
  const float t = (u * az + v * bz + w * cz) / det;
  if (!(t >= tmin && t <= tmax)) return false;
  const int32_t prim = static_cast<int32_t>(tri.prim);
  if (!closer(t, prim, best)) return false;
  best.t = t;
  best.prim = prim;
  best.u = v / det;
  best.v = w / det;
  return true;
}

}  // namespace octrace
