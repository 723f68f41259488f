// The leaf-to-leaf walk of the paper (§4): entry leaf from the cube map (§4.1), exit face from
// three Plücker signs (§4.2.1), the neighbor among four from two more (§4.2.2), one code path
// for one, four or sixteen neighbors (§4.2.3; sixteen come from octrace's 4:1 balance,
// cell::kMaxLevelStep). Host and device share this code.
//
// Why the walk ends: every exit face lies on the side of the direction's sign (tables.h), so
// the leaves follow the ray's line in the order it crosses them and none is visited twice; a
// sign that rounding flips picks a neighbor whose closed box lies within rounding of the line
// (docs/design.md, "Termination"). `leaf_count` bounds the steps even on a corrupt structure.
#pragma once
#include <cstdint>

#include "config.h"
#include "leaf_triangles.h"
#include "octree_view.h"
#include "query.h"
#include "ray.h"
#include "tables.h"
#include "triangle.h"

namespace octrace {

/// The ray in the octree's local frame, reparameterized for the walk: p(tau) = org + tau * dir
/// with tau = (t - t_start) * scale, the origin moved to where the walk starts (so that
/// differences to nearby cell corners are small and exact), and the largest direction component
/// scaled to 1.
struct WalkRay {
  // Four lanes, the fourth zero, so the host can load each as one SSE register.
  alignas(16) float org[4];
  alignas(16) float dir[4];
  alignas(16) float high[4];  ///< 1 on axes where the exit corner is the high one, else 0
  alignas(16) float sign[4];  ///< +1 or -1: the side the walk moves to on each axis
  alignas(16) float inv[4];   ///< 1 / dir, for the slab test (leaf_misses_slab)
  int corner;     ///< exit corner index, see tables.h
  float tau_end;  ///< where the walk may stop: tmax, or the exit from the scene's bounds
  /// tau = (t - t_start) * scale, in double: the stop test takes the nearest hit's double t
  /// to tau (stop_tau), where a float t 10^4 scene sizes away rounds by more than the leaves'
  /// 2^-18 pad and the walk stopped one leaf early (57 of 4414 windows cut at a hit, 10^5
  /// sizes away).
  double t_start, scale;
  uint32_t cell;  ///< address of the first leaf, kNoCell on a miss of the root
};

OCTRACE_ISA_BEGIN
namespace detail {

/// The Morton key at key_level of the finest cell that holds p (clamped into the root).
OCTRACE_HD inline uint64_t point_key(const OctreeView& v, const float p[3]) {
  const float res = static_cast<float>(1u << v.key_level);
  const uint32_t last = (1u << v.key_level) - 1u;
  uint32_t q[3];
  for (int a = 0; a < 3; ++a) {
    const float x = p[a] * res;
    const uint32_t i = x > 0.0f ? static_cast<uint32_t>(x) : 0u;
    q[a] = i < last ? i : last;
  }
  return morton3(q[0], q[1], q[2]);
}

/// The index of the leaf holding the cell of `key`.
OCTRACE_HD inline uint32_t search_leaf(const OctreeView& v, uint64_t key) {
  // Leaves tile the root in Morton order: the last leaf whose key is <= key contains the point.
  // The coarse table brackets it: every leaf from (first of this coarse cell) - 1 up to the
  // first of the next coarse cell.
  const uint32_t shift = 3 * (v.key_level - v.locate_level);
  const uint64_t coarse = key >> shift;
  const uint32_t first = v.locate_table[coarse], next = v.locate_table[coarse + 1];
  uint32_t lo = first > 0 ? first - 1 : 0, n = next - lo;
  while (n > 1) {
    const uint32_t half = n / 2;
    if (v.leaf_keys[lo + half] <= key) lo += half;
    n -= half;
  }
  return lo;
}

OCTRACE_HD inline uint32_t locate_leaf(const OctreeView& v, const float p[3]) { return v.leaf_cells[search_leaf(v, point_key(v, p))]; }

/// locate_leaf, given a guess: the index of the leaf that held the point located before. The
/// guess is the answer exactly when its key <= key < the next leaf's key, the test the search
/// ends on, so the answer is the search's; points located one after the other (the secondary
/// rays of neighbouring pixels, every ray of a camera inside the scene) often share a leaf, and
/// then the search is skipped. `guess` becomes the leaf found.
OCTRACE_HD inline uint32_t locate_leaf(const OctreeView& v, const float p[3], uint32_t& guess) {
  const uint64_t key = point_key(v, p);
  const bool held = guess < v.leaf_count && read_only(v.leaf_keys + guess) <= key &&
                    (guess + 1 == v.leaf_count || key < read_only(v.leaf_keys + guess + 1));
  if (!held) guess = search_leaf(v, key);
  return v.leaf_cells[guess];
}

/// The leaf of point p on face `face` of the scene's bounds, from the bounds map, or kNoCell
/// where the map does not know it. The texel is the one that holds p, so the leaf's closed box
/// holds p along b and c; along the face's axis p lies on the face's plane, which the leaf
/// meets (bounds_map.cpp).
OCTRACE_HD inline uint32_t bounds_map_leaf(const OctreeView& v, int face, const float p[3]) {
  if (v.bounds_res == 0) return kNoCell;
  const BoundsFace& f = v.bounds_faces[face];
  const int b = face >= 4 ? 0 : face / 2 + 1, c = b == 2 ? 0 : b + 1;
  const float res = static_cast<float>(v.bounds_res);
  const uint32_t x = static_cast<uint32_t>(p[b] * res) - f.lo[0], y = static_cast<uint32_t>(p[c] * res) - f.lo[1];
  if (x >= f.n[0] || y >= f.n[1]) return kNoCell;
  return v.bounds_map[f.first + y * f.n[0] + x];
}

/// The walk's start point computed in double from the ray itself: where the ray meets the
/// plane `plane` of axis `axis`, or at tmin when `axis` < 0. Returns the ray's t there, or NaN
/// (out untouched) for a ray parallel to that plane. See kFarOrigin.
OCTRACE_HD inline double start_point_exactly(const OctreeView& v, const Ray& ray, int axis, float plane, float out[3]) {
  if (axis >= 0 && ray.dir[axis] == 0.0f) return __builtin_nan("");
  const double inv_size = 1.0 / v.root_size;
  double o[3], d[3];
  for (int a = 0; a < 3; ++a) {
    o[a] = (static_cast<double>(ray.org[a]) - static_cast<double>(v.root_lo[a])) * inv_size;
    d[a] = static_cast<double>(ray.dir[a]) * inv_size;
  }
  const double t = axis >= 0 ? (static_cast<double>(plane) - o[axis]) / d[axis] : static_cast<double>(ray.tmin);
  for (int a = 0; a < 3; ++a) out[a] = min_f(max_f(static_cast<float>(o[a] + t * d[a]), 0.0f), 1.0f);
  if (axis >= 0) out[axis] = plane;
  return t;
}

/// §4.1: the texel of the cube map under the start point p on the root face the ray enters
/// through (axis `in_axis`, on the side `high` says): its index in OctreeView::cube_map (below
/// 2^32: the map has at most 2^kMaxMapLevel texels a side).
template <class U, class F>
OCTRACE_HD inline U cube_map_texel(const OctreeView& v, U in_axis, const F high[3], const F p[3]) {
  const U b = next_axis(in_axis), c = next_axis(b);
  const U face = (in_axis << 1) + masked(!(on_axis(high, in_axis) > F(0.0f)), U(1u));  // 2a + (high ? 0 : 1)
  const F res(static_cast<float>(v.map_res));
  const U last(v.map_res - 1u), width(v.map_res);
  const U ub = min_u(to_uint(on_axis(p, b) * res), last), uc = min_u(to_uint(on_axis(p, c) * res), last);
  return (face * width + uc) * width + ub;
}

/// The walk's direction scale, max |dir| / root size, is taken in float where it lies in
/// [2^-100, 2^100]; outside (|d| = 3e38 on a small mesh, 1e-40 on a large one, where it
/// overflows or loses its bits) start_walk takes it in double, and the lanes hand such rays to
/// start_walk.
constexpr float kOrdinaryScaleMin = 7.8886091e-31f, kOrdinaryScaleMax = 1.2676506e30f;  // 2^-100, 2^100
OCTRACE_HD inline bool ordinary_scale(float big) { return big >= kOrdinaryScaleMin && big <= kOrdinaryScaleMax; }

/// A product rounded to float as float arithmetic would: the product of two floats is exact
/// in double, so only the conversion rounds.
OCTRACE_HD inline float to_tau(float t, double scale) { return static_cast<float>(static_cast<double>(t) * scale); }

}  // namespace detail

/// The far end of a clipped stretch, widened as in Ize 2013 (whatever its sign) so that
/// rounding culls nothing.
template <class F>
OCTRACE_HD inline F widened(F far) {
  return far + (abs_f(far) * F(4e-7f) + F(1e-30f));
}

// start_walk's pieces, for one lane (F = float, U = uint32_t) and for the lanes
// (src/cpu/start_lanes.cpp), like leaf_exit's.

/// The walk direction and the root's slabs along it, in units of tau. `o` is the origin in the
/// local frame, `d` the direction over the root size, `inv_big` 1 / its largest magnitude. Out:
/// `dir` the direction scaled by inv_big, zero components tilted (vec.h); `high` 1 where the
/// exit corner is on the axis's high side; `inv` 1 / dir; `corner` the exit corner (tables.h);
/// [t_in, t_out] where the ray's line crosses the root; `in_axis` the axis of the face it
/// enters through.
template <class F, class U>
OCTRACE_HD inline void enter_root(const F o[3], const F d[3], F inv_big, F dir[3], F high[3], F inv[3], U& corner, F& t_in, F& t_out,
                                  U& in_axis) {
  const F zero(0.0f), one(1.0f);
  corner = U(0u);
  in_axis = U(0u);
  t_in = F(-kInf);
  t_out = F(kInf);
  for (int a = 0; a < 3; ++a) {
    dir[a] = tilted(d[a] * inv_big);
    const auto up = dir[a] > zero;
    high[a] = select(up, one, zero);
    corner = corner | masked(up, U(1u << a));
    inv[a] = one / dir[a];
    const F near = (select(up, zero, one) - o[a]) * inv[a], far = (high[a] - o[a]) * inv[a];
    const auto take = near > t_in;
    t_in = select(take, near, t_in);
    in_axis = select(take, U(static_cast<uint32_t>(a)), in_axis);
    t_out = min_f(t_out, far);
  }
}

/// The stretch [in, out] of the walk ray, in tau, cut to the triangles' bounds, the far end
/// widened; `axis`: of the face through which the ray enters them.
template <class F, class U>
OCTRACE_HD inline void clip_to_bounds(const OctreeView& v, const F o[3], const F inv[3], F& in, F& out, U& axis) {
  axis = U(0u);
  for (int a = 0; a < 3; ++a) {
    const F n = (F(v.scene_lo[a]) - o[a]) * inv[a], f = (F(v.scene_hi[a]) - o[a]) * inv[a];
    const F near = min_f(n, f);
    axis = select(!(in > near), U(static_cast<uint32_t>(a)), axis);
    in = max_f(in, near);
    out = min_f(out, max_f(n, f));
  }
  out = widened(out);
}

/// [in, out] cut to the triangles' k-DOP (octree_view.h), the far end widened. Its slabs are
/// widened by the rounding of n . o, which grows with the origin's distance (2^-20 of |o|_1
/// against at most 2^-23 of it, besides the 2^-16 pad of the derived bounds).
template <class F>
OCTRACE_HD inline void clip_to_dop(const OctreeView& v, const F o[3], const F dir[3], F& in, F& out) {
  F no[kDopDirections], nd[kDopDirections];
  dop_dots(o, no);
  dop_dots(dir, nd);
  const F widen = (abs_f(o[0]) + abs_f(o[1]) + abs_f(o[2])) * F(9.5367432e-7f);  // 2^-20
  for (int k = 0; k < kDopDirections; ++k) {
    const F inv = F(1.0f) / tilted(nd[k]);
    const F n = (F(v.dop_lo[k]) - widen - no[k]) * inv, f = (F(v.dop_hi[k]) + widen - no[k]) * inv;
    in = max_f(in, min_f(n, f));
    out = min_f(out, max_f(n, f));
  }
  out = widened(out);
}

/// An origin farther than this from the root's corner, in root sizes on some axis, gets its
/// start point in double (start_walk). In float, o + start * dir rounds by up to about
/// 4 * 2^-24 of that distance, and beside the walk's own 40 * 2^-24 it must stay inside the
/// leaves' 2^-18 pad; rays aimed at the Bunny's extreme vertices from 1000 sizes away missed
/// or hit a neighbor (3 of 2400) before (docs/robustness.md). The lanes repeat these
/// operations (start_lanes.cpp).
constexpr float kFarOrigin = 4.0f;

/// Prepares the walk; `cell` is kNoCell when the ray misses the root box or is invalid.
OCTRACE_HD inline WalkRay start_walk(const OctreeView& v, const Ray& ray) {
  WalkRay w;
  w.cell = kNoCell;
  w.org[3] = w.dir[3] = w.high[3] = w.sign[3] = w.inv[3] = 0.0f;
  if (!is_valid(ray) || v.leaf_count == 0) return w;
  float o[3], d[3], big = 0.0f;
  for (int a = 0; a < 3; ++a) {
    o[a] = (ray.org[a] - v.root_lo[a]) / v.root_size;  // a division: 1/size overflows for a denormal root
    d[a] = ray.dir[a] / v.root_size;
    big = max_f(big, abs_f(d[a]));
  }
  double scale = big;
  if (!detail::ordinary_scale(big)) {
    double dd[3];
    scale = 0.0;
    for (int a = 0; a < 3; ++a) {
      dd[a] = static_cast<double>(ray.dir[a]) / static_cast<double>(v.root_size);
      scale = dd[a] > scale ? dd[a] : (-dd[a] > scale ? -dd[a] : scale);
    }
    if (!(scale > 0.0)) return w;
    for (int a = 0; a < 3; ++a) d[a] = static_cast<float>(dd[a] / scale);
    big = 1.0f;
  }
  w.scale = scale;
  uint32_t corner, entry_axis;
  float t_in, t_out;
  enter_root(o, d, 1.0f / big, w.dir, w.high, w.inv, corner, t_in, t_out, entry_axis);
  for (int a = 0; a < 3; ++a) w.sign[a] = w.dir[a] > 0.0f ? 1.0f : -1.0f;
  w.corner = static_cast<int>(corner);
  const int in_axis = static_cast<int>(entry_axis);
  const float tau_min = detail::to_tau(ray.tmin, scale), tau_max = detail::to_tau(ray.tmax, scale);
  const bool from_inside = tau_min >= t_in;
  const float tau = from_inside ? tau_min : t_in;
  if (!(tau <= t_out) || !(tau <= tau_max)) return w;
  // The triangles' own bounds: a ray that misses them is done; one that hits them need not
  // walk past them.
  float s_in = tau_min, s_out = tau_max;
  uint32_t bounds_axis;  // the axis of the face through which the ray enters the bounds
  clip_to_bounds(v, o, w.inv, s_in, s_out, bounds_axis);
  const int s_axis = static_cast<int>(bounds_axis);
  if (!(s_in <= s_out)) return w;
  // The triangles' k-DOP (octree_view.h) culls rays that pass beside them inside their box, and
  // ends the walk where a ray leaves it.
  float k_in = s_in, k_out = s_out;
  clip_to_dop(v, o, w.dir, k_in, k_out);
  if (!(k_in <= k_out)) return w;
  s_out = min_f(s_out, k_out);
  // Where the scene's bounds begin after the root's face, the walk starts there: the empty
  // leaves before them hold nothing (their pad covers the rounding of s_in). The start point
  // is put on the bounds' face exactly, so that the leaf the bounds map names holds it.
  const bool skip = s_in > tau;
  const float start = skip ? s_in : tau;
  for (int a = 0; a < 3; ++a) w.org[a] = min_f(max_f(o[a] + start * w.dir[a], 0.0f), 1.0f);
  const bool rises = w.dir[s_axis] > 0.0f;  // enters through the low face
  if (skip) w.org[s_axis] = rises ? v.scene_lo[s_axis] : v.scene_hi[s_axis];
  w.t_start = static_cast<double>(start) / scale;
  if (max_f(max_f(abs_f(o[0]), abs_f(o[1])), abs_f(o[2])) > kFarOrigin) {
    double t = skip ? detail::start_point_exactly(v, ray, s_axis, w.org[s_axis], w.org)
               : from_inside ? detail::start_point_exactly(v, ray, -1, 0.0f, w.org)
                             : detail::start_point_exactly(v, ray, in_axis, 1.0f - w.high[in_axis], w.org);  // the root's face
    if (t == t) w.t_start = t;  // not NaN: the start point is the ray's at t
  }
  w.tau_end = s_out - start;
  if (skip) w.cell = detail::bounds_map_leaf(v, 2 * s_axis + (rises ? 0 : 1), w.org);
  if (!from_inside && !skip) {
    // Paper §4.1: the entry point on the root's face indexes the cube map.
    w.cell = read_only(v.cube_map + detail::cube_map_texel(v, entry_axis, w.high, w.org));
  }
  // A texel of either map covered by several leaves (or a ray starting inside) is located
  // exactly.
  if (w.cell == kNoCell) w.cell = detail::locate_leaf(v, w.org);
  return w;
}

/// Where the walk may stop, in tau: at the nearest hit so far (its double t) or at the end.
/// The float rounding of tau itself is 2^-24 of a few root sizes, far inside the 2^-18 pad.
/// (The lanes keep the walk ray's fields apart, hence the fields as arguments.)
OCTRACE_HD inline float stop_tau(double t, double t_start, double scale, float tau_end) {
  const double tau = (t - t_start) * scale;
  return tau < static_cast<double>(tau_end) ? static_cast<float>(tau) : tau_end;
}

/// What the signs say about leaving one leaf (§4.2.1-4.2.2).
struct LeafExit {
  int face;              ///< the exit face (tables.h numbering)
  uint32_t median_bits;  ///< quadrant sign bits of each candidate exit face, 2 per axis
  bool stop;             ///< the stop distance (nearest hit so far, tmax, end of the scene) lies in this leaf
};

// The pieces of one leaf step, written once for one lane (F = float, U = uint32_t: the device
// and the one-ray walk) and for a register of lanes (vfloat<N>, vuint<N>: src/cpu/lane_types.h,
// the lane walk), with the same IEEE operations in the same order in each lane.

/// The walk origin relative to the leaf's exit corner (r) and to its center (m).
template <class F>
OCTRACE_HD inline void corner_offsets(const F org[3], const F high[3], const F lo[3], F size, F r[3], F m[3]) {
  const F half = F(0.5f) * size;
  for (int k = 0; k < 3; ++k) {
    r[k] = org[k] - (lo[k] + high[k] * size);
    m[k] = org[k] - (lo[k] + half);
  }
}

/// §4.2.1: the orientation of the ray against the three box edges through the exit corner,
/// bit c set where (r x d)_c > 0: the index of the exit table's row.
template <class U, class F>
OCTRACE_HD inline U exit_face_bits(const F r[3], const F d[3]) {
  const F zero(0.0f);
  return masked(r[1] * d[2] - r[2] * d[1] > zero, U(1u)) | masked(r[2] * d[0] - r[0] * d[2] > zero, U(2u)) |
         masked(r[0] * d[1] - r[1] * d[0] > zero, U(4u));
}

/// §4.2.2: against the two median lines of each candidate exit face (axis a, b = a+1, c = a+2):
/// (r x d)_b and (r x d)_c with r taken from the face's center, two bits per axis (bits 2a, 2a+1).
template <class U, class F>
OCTRACE_HD inline U median_bits(const F r[3], const F m[3], const F d[3]) {
  const F zero(0.0f);
  U bits = masked(m[2] * d[0] - r[0] * d[2] > zero, U(1u)) | masked(r[0] * d[1] - m[1] * d[0] > zero, U(2u));
  bits = bits | (masked(m[0] * d[1] - r[1] * d[0] > zero, U(4u)) | masked(r[1] * d[2] - m[2] * d[1] > zero, U(8u)));
  return bits | (masked(m[1] * d[2] - r[2] * d[1] > zero, U(16u)) | masked(r[2] * d[0] - m[0] * d[2] > zero, U(32u)));
}

/// The stop test: the walk's point at tau_stop (the nearest hit so far, or the end) lies
/// strictly before all three exit planes. The paper returns the first hit found in a leaf, but
/// a triangle that spans several leaves can be hit beyond this one, behind a nearer triangle of
/// a later leaf (DIGEST, "traps"), hence the test. Wrongly continuing is harmless: every
/// triangle nearer than the kept hit overlaps a leaf already visited or still ahead.
template <class F>
OCTRACE_HD inline auto before_exit_planes(const F r[3], F tau_stop, const F d[3], const F sign[3]) {
  const F zero(0.0f);
  return ((r[0] + tau_stop * d[0]) * sign[0] < zero) & ((r[1] + tau_stop * d[1]) * sign[1] < zero) &
         ((r[2] + tau_stop * d[2]) * sign[2] < zero);
}

/// The exit face, the quadrant signs and the stop test of one leaf. Everything depends on the
/// box only, not on the exit face, so the products for the face, the quadrant and the stop test
/// run side by side rather than in one chain. (The host's one-ray walk runs leaf_exit_sse,
/// src/cpu/host_leaf.h, the same operations; a test checks that both agree bit for bit.)
OCTRACE_HD inline LeafExit leaf_exit(const WalkRay& w, const LeafBox& box, float tau_stop) {
  float r[3], m[3];
  corner_offsets(w.org, w.high, box.lo, box.size, r, m);
  LeafExit e;
  e.face = tables::exit_face(w.corner, static_cast<int>(exit_face_bits<uint32_t>(r, w.dir)));
  e.median_bits = median_bits<uint32_t>(r, m, w.dir);
  e.stop = before_exit_planes(r, tau_stop, w.dir, w.sign);
  return e;
}


/// True when the walk ray's stretch through the leaf (its box padded by 2^-18 of the root,
/// the pad of the triangle references) lies on one side of the leaf's slab: then none of the
/// leaf's triangles can hold the nearest hit there, and their test is skipped. Measured on the
/// Bunny's and the Dragon's primary rays: 62% of the visits to leaves with triangles.
///
/// Why skipping is safe: the nearest hit P lies within the root's 2^-24 of the walk ray, in the
/// padded box of a leaf the walk visits, and on a triangle that leaf references, whose vertices
/// lie inside the slab; so the slab meets the walk ray's stretch through that box. Computing
/// the stretch's ends in float moves them by about 40 * 2^-24 (coordinates and tau are at most
/// a few units in the local frame), and the slab's bounds are padded by 2^-16, more than both.
/// A slab with n = 0 has infinite bounds and culls nothing. The lanes (src/cpu/walk_lanes.cpp)
/// call misses_slab too, on lane types, so both walks skip the same leaves.
/// The pad of the triangle references: a leaf references every triangle that meets its box
/// grown by this much (in root sizes).
constexpr float kReferencePad = 1.0f / (1 << 18);

/// [t_in, t_out] cut to the stretch of the line org + t dir through the box at `lo` of side
/// `size`, padded by kReferencePad (inv = 1 / dir). The walk's slab test and the tile
/// descent's leaves (src/cpu/tile_descent.cpp) take it.
template <class F>
OCTRACE_HD inline void padded_stretch(const F org[3], const F inv[3], const F lo[3], F size, F& t_in, F& t_out) {
  const F pad(kReferencePad);
  for (int a = 0; a < 3; ++a) {
    const F low = (lo[a] - pad - org[a]) * inv[a], high = (lo[a] + size + pad - org[a]) * inv[a];
    t_in = max_f(t_in, min_f(low, high));
    t_out = min_f(t_out, max_f(low, high));
  }
}

/// True where the line's stretch [t_in, t_out] through the leaf's padded box (padded_stretch
/// from [-inf, inf]) lies wholly on one side of the slab.
template <class F>
OCTRACE_HD inline auto stretch_misses_slab(const F org[3], const F dir[3], F t_in, F t_out, const F n[3], F slab_lo, F slab_hi) {
  const F at_origin = n[0] * org[0] + n[1] * org[1] + n[2] * org[2];
  const F rate = n[0] * dir[0] + n[1] * dir[1] + n[2] * dir[2];
  const F d_in = at_origin + t_in * rate, d_out = at_origin + t_out * rate;
  return ((d_in < slab_lo) & (d_out < slab_lo)) | ((slab_hi < d_in) & (slab_hi < d_out));
}

template <class F>
OCTRACE_HD inline auto misses_slab(const F org[3], const F dir[3], const F inv[3], const F lo[3], F size, const F n[3], F slab_lo,
                                   F slab_hi) {
  F t_in(-kInf), t_out(kInf);
  padded_stretch(org, inv, lo, size, t_in, t_out);
  return stretch_misses_slab(org, dir, t_in, t_out, n, slab_lo, slab_hi);
}
OCTRACE_HD inline bool leaf_misses_slab(const float org[3], const float dir[3], const float inv[3], const LeafBox& box, const LeafSlab& slab) {
  return misses_slab(org, dir, inv, box.lo, box.size, slab.n, slab.lo, slab.hi);
}

/// For a face with sixteen neighbors (the 4:1 balance, cell::kMaxLevelStep): the quarter of
/// the chosen quadrant the ray crosses, from the same two signs as §4.2.2's against the median
/// lines of that quadrant (at 1/4 or 3/4 of the face, exact in float: the box is dyadic).
OCTRACE_HD inline int exit_sub_quadrant(const WalkRay& w, const LeafBox& box, int face, int quadrant) {
  const int a = face >> 1, b = a == 2 ? 0 : a + 1, c = b == 2 ? 0 : b + 1;
  const float r_a = w.org[a] - (box.lo[a] + w.high[a] * box.size);  // as leaf_exit's r
  const float m_b = w.org[b] - (box.lo[b] + ((quadrant & 1) ? 0.75f : 0.25f) * box.size);
  const float m_c = w.org[c] - (box.lo[c] + ((quadrant >> 1) ? 0.75f : 0.25f) * box.size);
  const uint32_t bits = (m_c * w.dir[a] - r_a * w.dir[c] > 0.0f) | (r_a * w.dir[b] - m_b * w.dir[a] > 0.0f) << 1;
  return tables::exit_quadrant(face, static_cast<int>(bits));
}

/// The neighbor across the exit face (§4.2.3), or kNoCell at the root's boundary. n/4 is 0
/// for one neighbor, 1 for four and 4 for sixteen, n/16 is 1 for sixteen only, so the three
/// cases share one line: entry (n/4) q + (n/16) s of the face's list.
OCTRACE_HD inline uint32_t next_leaf(const uint32_t* rec, const LeafExit& e, const WalkRay& w, const LeafBox& box) {
  const uint32_t counts = read_only(rec + cell::kNeighborCounts);
  const uint32_t n = cell::neighbor_count(counts, e.face);
  if (n == 0) return kNoCell;
  const int q = tables::exit_quadrant(e.face, (e.median_bits >> (e.face & ~1)) & 3u);
  const int sub = n == 16 ? exit_sub_quadrant(w, box, e.face, q) : 0;
  return read_only(rec + cell::kHeaderWords + cell::neighbor_offset(counts, e.face) + (n >> 2) * q + (n >> 4) * sub);
}

/// The walk's per-leaf operations as the device runs them: leaf_exit() and the filtered
/// triangle test one triangle at a time. The host passes its own (HostLeaf, src/cpu/host_leaf.h:
/// SSE and AVX lanes performing the same IEEE operations), so the code here has one plain path.
struct PortableLeaf {
  OCTRACE_HD static LeafExit exit(const WalkRay& w, const LeafBox& box, float tau_stop) { return leaf_exit(w, box, tau_stop); }
  template <Query Q, class Stats>
  OCTRACE_HD static bool triangles(const RayShear& s, const TriangleRun& run, const Ray& ray, Nearest& best, Stats& stats) {
    return intersect_each<Q>(s, run, ray, best, stats);
  }
};

/// The ray's answer; `skip` names a triangle it ignores (Nearest::skip).
template <Query Q = Query::Closest, class Stats = NoStats, class Leaf = PortableLeaf>
OCTRACE_HD Hit trace_octree(const OctreeView& v, const Ray& ray, Stats& stats, int32_t skip = kNoSkip) {
  Nearest best;
  best.skip = skip;
  const WalkRay w = start_walk(v, ray);
  if (w.cell == kNoCell) return best.hit;
  const RayShear shear = make_shear(ray);
  float tau_stop = w.tau_end;
  uint32_t address = w.cell;
  for (uint32_t step = 0; step < v.leaf_count; ++step) {
    const uint32_t* rec = v.cells + address;
    stats.cell();
    const LeafBox box = record_box(rec);
    if (read_only(rec + cell::kTriCount) && !leaf_misses_slab(w.org, w.dir, w.inv, box, record_slab(rec)) &&
        Leaf::template triangles<Q>(shear, v.leaf_triangles(rec), ray, best, stats)) {
      if (Q == Query::Any) return best.hit;
      tau_stop = stop_tau(best.t, w.t_start, w.scale, w.tau_end);
    }
    const LeafExit e = Leaf::exit(w, box, tau_stop);
    if (e.stop) break;
    address = next_leaf(rec, e, w, box);
    if (address == kNoCell) break;  // left the root
  }
  return best.hit;
}

template <Query Q = Query::Closest, class Leaf = PortableLeaf>
OCTRACE_HD Hit trace_octree(const OctreeView& v, const Ray& ray, int32_t skip = kNoSkip) {
  NoStats none;
  return trace_octree<Q, NoStats, Leaf>(v, ray, none, skip);
}

OCTRACE_ISA_END
}  // namespace octrace
