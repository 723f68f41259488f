// closest_points.h. A box holds every triangle below it, so a box farther than the nearest
// triangle found can hold no nearer one: passing over it changes no answer.
#include "closest_points.h"

#include <algorithm>
#include <cmath>

#include "../cpu/parallel.h"

namespace octrace {

namespace {

double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/// The nearest point of segment x + s (y - x), s in [0, 1], to p.
double nearest_on_segment(const double p[3], const double x[3], const double y[3], double& s, double q[3]) {
  const double e[3] = {y[0] - x[0], y[1] - x[1], y[2] - x[2]}, w[3] = {p[0] - x[0], p[1] - x[1], p[2] - x[2]};
  const double ee = dot3(e, e);
  s = ee > 0.0 ? std::clamp(dot3(w, e) / ee, 0.0, 1.0) : 0.0;
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    q[a] = x[a] + s * e[a];
    d2 += (p[a] - q[a]) * (p[a] - q[a]);
  }
  return d2;
}

/// A lower bound of the squared distance from p to a box: its distance, less a relative 1e-12
/// for rounding, so that no box that could hold an equally near point is passed over.
double box_d2(const float lo[3], const float hi[3], const double p[3]) {
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double d = p[a] < lo[a] ? lo[a] - p[a] : (p[a] > hi[a] ? p[a] - hi[a] : 0.0);
    d2 += d * d;
  }
  return d2 * (1.0 - 1e-12);
}

ClosestPoint closest_point(const BvhView& v, const float point[3]) {
  ClosestPoint best;
  const double p[3] = {point[0], point[1], point[2]};
  if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) || v.node_count == 0) return best;
  // Entries to visit: an inner node (count 0) or a leaf's triangles, with its box's distance.
  // Depth first, so the stack holds at most two entries a level (SAH trees stay below 64).
  struct Entry {
    uint32_t ref, count;
    double d2;
  } stack[2 * 64 + 2];
  int sp = 0;
  stack[sp++] = {0, 0, 0.0};
  while (sp > 0) {
    const Entry e = stack[--sp];
    if (e.d2 > best.at.d2) continue;  // farther than the nearest point found
    if (e.count > 0) {
      const TriangleRun run = triangle_run(v.triangles, e.ref, e.count);
      for (uint32_t i = 0; i < run.n; ++i) {
        const Triangle t = run[i];
        best.consider(closest_on_triangle(p, t), static_cast<int32_t>(t.prim));
      }
      continue;
    }
    const BvhNode& n = v.nodes[e.ref];
    const double d0 = box_d2(n.lo[0], n.hi[0], p), d1 = box_d2(n.lo[1], n.hi[1], p);
    const int near = d1 < d0 ? 1 : 0;  // pushed last, taken first
    const double d_far = near ? d0 : d1, d_near = near ? d1 : d0;
    if (d_far <= best.at.d2) stack[sp++] = {n.child[1 - near], n.count[1 - near], d_far};
    if (d_near <= best.at.d2) stack[sp++] = {n.child[near], n.count[near], d_near};
  }
  return best;
}

}  // namespace

PointOnTriangle closest_on_triangle(const double p[3], const Triangle& t) {
  const double a[3] = {t.v0.x, t.v0.y, t.v0.z}, b[3] = {t.v1.x, t.v1.y, t.v1.z}, c[3] = {t.v2.x, t.v2.y, t.v2.z};
  const double e[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, f[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double s[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
  const double ee = dot3(e, e), ef = dot3(e, f), ff = dot3(f, f), se = dot3(s, e), sf = dot3(s, f);
  const double det = ee * ff - ef * ef;  // |e x f|^2
  PointOnTriangle out;
  if (det > 1e-12 * ee * ff) {
    const double u = (ff * se - ef * sf) / det, v = (ee * sf - ef * se) / det;
    if (u >= 0.0 && v >= 0.0 && u + v <= 1.0) {
      out.u = u, out.v = v, out.d2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        out.q[k] = a[k] + u * e[k] + v * f[k];
        out.d2 += (p[k] - out.q[k]) * (p[k] - out.q[k]);
      }
      return out;
    }
  }
  // Outside (or flat): the nearest edge. Weights of (v1, v2) at edge parameter s: v0v1 (s, 0),
  // v1v2 (1 - s, s), v2v0 (0, 1 - s).
  const double* ends[3][2] = {{a, b}, {b, c}, {c, a}};
  for (int k = 0; k < 3; ++k) {
    double at = 0.0, q[3];
    const double d2 = nearest_on_segment(p, ends[k][0], ends[k][1], at, q);
    if (!(d2 < out.d2)) continue;
    out.d2 = d2;
    std::copy(q, q + 3, out.q);
    out.u = k == 0 ? at : (k == 1 ? 1.0 - at : 0.0);
    out.v = k == 0 ? 0.0 : (k == 1 ? at : 1.0 - at);
  }
  return out;
}

void closest_points(const Bvh& bvh, const float* points, size_t n, ClosestPoint* out, unsigned threads) {
  const BvhView v = bvh.view();
  parallel_for(n, 1024, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) out[i] = closest_point(v, points + 3 * i);
  }, threads);
}

}  // namespace octrace
