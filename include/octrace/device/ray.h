// Rays and hits in the layout of the `.npy` interface (README, "The command line"): a ray is
// `ox oy oz tmin dx dy dz tmax` (32 bytes), a hit is `t prim u v` (16 bytes).
#pragma once
#include <cstddef>
#include <cstdint>

#include "config.h"
#include "vec.h"

namespace octrace {

struct Ray {
  Vec3 org;
  float tmin;
  Vec3 dir;  ///< need not be unit length; t is measured in units of |dir|
  float tmax;
};
static_assert(sizeof(Ray) == 32, "Ray must match the (N,8) float32 .npy layout");

constexpr float kInf = __builtin_huge_valf();

struct Hit {
  float t = kInf;    ///< ray parameter of the hit, +inf on a miss
  int32_t prim = -1; ///< index of the triangle in the input mesh, -1 on a miss
  float u = 0.0f;    ///< barycentric weight of vertex 1: p = (1-u-v) v0 + u v1 + v v2
  float v = 0.0f;    ///< barycentric weight of vertex 2 (u, v >= -1e-7: edges are inclusive)
  OCTRACE_HD_INLINE bool hit() const { return prim >= 0; }
};
static_assert(sizeof(Hit) == 16, "Hit must match the structured .npy layout");

OCTRACE_ISA_BEGIN

/// The search state of one ray: the nearest hit so far and its t as the triangle test computed
/// it, in double, before rounding to float. The window test and the tie rule compare this t:
/// two triangles whose t round to one float are told apart, and a t just below tmin that rounds
/// up to it stays outside the window, in every backend alike (README, "Answers you can rely on").
constexpr int32_t kNoSkip = -1;

/// The triangle ray i skips: skip[i] where the batch names them (TraceOptions::skip_prims), else none.
OCTRACE_HD inline int32_t skip_of(const int32_t* skip, size_t i) { return skip ? skip[i] : kNoSkip; }

struct Nearest {
  double t = __builtin_huge_val();
  Hit hit;
  /// A triangle the ray ignores (its mesh index; kNoSkip: none): the surface a secondary ray
  /// leaves, named by the hit it leaves from, so that it needs no self-intersection epsilon
  /// (what Embree users write a filter callback for). Every test reads it: answers are the
  /// brute force's over the other triangles.
  int32_t skip = kNoSkip;
};

/// Tie rule shared by every backend and the brute force: the smallest double t wins and, at
/// equal t (a ray through an edge shared by two triangles), the smaller triangle index. This
/// makes the answer independent of the order in which a structure happens to test triangles.
OCTRACE_HD inline bool closer(double t, int32_t prim, const Nearest& n) {
  return t < n.t || (t == n.t && static_cast<uint32_t>(prim) < static_cast<uint32_t>(n.hit.prim));
}

/// The window's end: tmax, or the largest float where tmax is beyond it (a hit past 3.4e38
/// would read as a miss, so it is one).
OCTRACE_HD inline double window_end(float tmax) {
  constexpr double kFloatMax = 3.4028234663852886e38;
  return static_cast<double>(tmax) > kFloatMax ? kFloatMax : static_cast<double>(tmax);  // NaN stays NaN
}

/// The window of the contract, on the double t: tmin <= t <= window_end(tmax). NaN is outside.
OCTRACE_HD inline bool in_window(double t, float tmin, float tmax) { return t >= static_cast<double>(tmin) && t <= window_end(tmax); }

/// A ray is traced only when its origin and direction are finite, the direction is not zero
/// and tmin <= tmax (tmin finite, tmax may be +inf). Any other ray is a documented miss.
OCTRACE_HD inline bool is_valid(const Ray& r) {
  const bool dir_nonzero = r.dir.x != 0.0f || r.dir.y != 0.0f || r.dir.z != 0.0f;
  return is_finite(r.org) && is_finite(r.dir) && dir_nonzero && is_finite_f(r.tmin) &&
         r.tmin <= r.tmax;  // false when tmax is NaN
}

OCTRACE_ISA_END
}  // namespace octrace
