// Baseline traversal of the Aila-Laine BVH: the "while-while" loop of Aila & Laine 2009 (inner
// nodes until a leaf is found, then the leaf), nearer child first, a fixed 64-entry stack.
// Host and device share this code; the triangle test and tie rule are the octree's.
#pragma once
#include <cstdint>

#include "bvh_view.h"
#include "config.h"
#include "leaf_triangles.h"
#include "query.h"
#include "ray.h"
#include "triangle.h"

namespace octrace {
OCTRACE_ISA_BEGIN

namespace detail {

constexpr int kBvhStack = 64;  // SAH trees from binning stay far below 64 levels
// Ize 2013, "Robust BVH Ray Traversal": every slab distance is computed within gamma(3) of its
// exact value, relative, so a box that the ray meets between t0 and t1 passes the float test
// t0 <= t1 + 2 gamma(3) (|t0| + |t1|). Where t0 >= 0 (tmin >= 0) that is Ize's t0 <= t1 (1 +
// 2 gamma(3)); a window behind the origin (tmin < 0) takes the sum of magnitudes, since the
// scaled form narrows a negative t1: it refused every flat box behind the origin (316 of 2000
// rays with [-6.35, -2] missed on a CAD part). The general form on every ray cost 18% of the
// BVH's frame time (Bunny, 1 thread). Two more 2^-24 cover the far distance: the nearest hit's
// t rounded to float, times the scale.
constexpr float kSlabSlack = 2.0f * (3.0f * 5.9604645e-8f) / (1.0f - 3.0f * 5.9604645e-8f) + 2.0f * 5.9604645e-8f;

/// The ray for box tests: the direction scaled so its largest component is 1 (distances along
/// it are t * scale), then zero components tilted by 2^-60, as in the octree walk. Scaling first
/// keeps the tilt relative, so a ray whose direction is itself tiny (1e-30) is not bent.
struct BoxRay {
  float org[3];
  float inv[3];
  float scale;
  bool behind;  ///< tmin < 0: the slab test's general form
};

OCTRACE_HD inline bool slab(const BoxRay& r, const float lo[3], const float hi[3], float tmin, float tmax, float& entry) {
  float t0 = tmin, t1 = tmax;
  for (int a = 0; a < 3; ++a) {
    const float n = (lo[a] - r.org[a]) * r.inv[a], f = (hi[a] - r.org[a]) * r.inv[a];
    t0 = max_f(t0, min_f(n, f));
    t1 = min_f(t1, max_f(n, f));
  }
  entry = t0;
  return r.behind ? t0 <= t1 + kSlabSlack * (abs_f(t0) + abs_f(t1)) : t0 <= t1 * (1.0f + kSlabSlack);
}

}  // namespace detail

/// The ray's answer; `skip` names a triangle it ignores (Nearest::skip).
template <Query Q = Query::Closest, class Stats = NoStats>
OCTRACE_HD Hit trace_bvh(const BvhView& v, const Ray& ray, Stats& stats, int32_t skip = kNoSkip) {
  Nearest best;
  best.skip = skip;
  if (!is_valid(ray) || v.node_count == 0) return best.hit;
  const RayShear shear = make_shear(ray);
  detail::BoxRay br;
  br.scale = max_f(abs_f(ray.dir.x), max_f(abs_f(ray.dir.y), abs_f(ray.dir.z)));
  for (int a = 0; a < 3; ++a) {
    br.org[a] = ray.org[a];
    br.inv[a] = 1.0f / tilted(ray.dir[a] / br.scale);
  }
  br.behind = ray.tmin < 0.0f;
  const float near = ray.tmin * br.scale;
  uint32_t stack_ref[detail::kBvhStack], stack_count[detail::kBvhStack];
  int sp = 0;
  uint32_t ref = 0, count = 0;  // the current entry: an inner node (count 0) or a leaf
  for (;;) {
    // Inner nodes until a leaf turns up or nothing is left.
    while (count == 0) {
      const BvhNode& n = v.nodes[ref];
      stats.cell();
      const float far = (Q == Query::Closest ? min_f(best.hit.t, ray.tmax) : ray.tmax) * br.scale;
      float e0, e1;
      const bool h0 = detail::slab(br, n.lo[0], n.hi[0], near, far, e0);
      const bool h1 = detail::slab(br, n.lo[1], n.hi[1], near, far, e1);
      if (h0 && h1) {
        const int near = e1 < e0 ? 1 : 0;
        stack_ref[sp] = n.child[1 - near];
        stack_count[sp] = n.count[1 - near];
        ++sp;
        ref = n.child[near];
        count = n.count[near];
      } else if (h0 || h1) {
        ref = n.child[h0 ? 0 : 1];
        count = n.count[h0 ? 0 : 1];
      } else {
        if (sp == 0) return best.hit;
        --sp;
        ref = stack_ref[sp];
        count = stack_count[sp];
      }
    }
    // The leaf.
    // One triangle at a time: leaves hold one or two (1.1 tested per primary ray), and the lane
    // test's larger code slows the whole loop (measured: Bunny 194 -> 165 ms per frame).
    if (intersect_each<Q>(shear, triangle_run(v.triangles, ref, count), ray, best, stats) && Q == Query::Any) return best.hit;
    if (sp == 0) return best.hit;
    --sp;
    ref = stack_ref[sp];
    count = stack_count[sp];
  }
}

template <Query Q = Query::Closest>
OCTRACE_HD Hit trace_bvh(const BvhView& v, const Ray& ray, int32_t skip = kNoSkip) {
  NoStats none;
  return trace_bvh<Q>(v, ray, none, skip);
}

OCTRACE_ISA_END
}  // namespace octrace
