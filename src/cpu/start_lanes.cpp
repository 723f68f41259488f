// start_walk_lanes: start_walk() of traverse_octree.h, lane by lane; the comments there say
// why each operation is there, the ones here only what is different.
#include "start_lanes.h"

#include "lane_types.h"

#if !defined(__CUDACC__) && defined(__AVX2__)

namespace octrace {
OCTRACE_ISA_BEGIN

namespace {

template <class W>
void start(const OctreeView& v, const Ray* rays, uint32_t n, WalkRay* out, uint32_t& guess) {
  using F = typename W::F;
  using I = typename W::I;
  using M = typename W::M;
  constexpr int kN = W::kWidth;
  auto le = [](F a, F b) { return W::template compare<_CMP_LE_OQ>(a, b); };
  auto gt = [](F a, F b) { return W::template compare<_CMP_GT_OQ>(a, b); };
  auto finite = [](F x) { return W::template compare<_CMP_EQ_OQ>(W::sub(x, x), W::f(0.0f)); };
  for (uint32_t l = 0; l < n; ++l) {
    out[l].cell = kNoCell;
    out[l].org[3] = out[l].dir[3] = out[l].high[3] = out[l].sign[3] = out[l].inv[3] = 0.0f;
  }
  if (v.leaf_count == 0 || n == 0) return;
  // The rays, transposed: word k of ray l in lane l of field[k]. Lanes past n read nothing.
  const M used = W::mask(static_cast<int>((1u << n) - 1u));
  F field[8];
  W::load_rays(&rays[0].org.x, static_cast<int>(n), field);
  const F org[3] = {field[0], field[1], field[2]}, dir[3] = {field[4], field[5], field[6]};
  const F tmin = field[3], tmax = field[7];
  const F zero = W::f(0.0f), one = W::f(1.0f);

  // is_valid()
  M ok = W::both(used, W::both(finite(tmin), le(tmin, tmax)));
  M nonzero = W::mask(0);
  for (int a = 0; a < 3; ++a) {
    ok = W::both(ok, W::both(finite(org[a]), finite(dir[a])));
    nonzero = W::either(nonzero, W::template compare<_CMP_NEQ_UQ>(dir[a], zero));
  }
  ok = W::both(ok, nonzero);

  F o[3], d[3], big = zero;
  const F size = W::f(v.root_size);
  for (int a = 0; a < 3; ++a) {
    o[a] = W::div(W::sub(org[a], W::f(v.root_lo[a])), size);
    d[a] = W::div(dir[a], size);
    big = W::max(big, W::magnitude(d[a]));
  }
  // detail::ordinary_scale(): the other lanes are start_walk's (below).
  const M ordinary = W::both(W::template compare<_CMP_GE_OQ>(big, W::f(detail::kOrdinaryScaleMin)), le(big, W::f(detail::kOrdinaryScaleMax)));
  const int extreme = W::bits(W::but_not(ok, ordinary));
  ok = W::both(ok, ordinary);
  // enter_root, clip_to_bounds and clip_to_dop of traverse_octree.h, on lane types.
  using LF = lanes::Float<W>;
  using LU = lanes::Uint<W>;
  const LF lo[3] = {LF(o[0]), LF(o[1]), LF(o[2])}, ld[3] = {LF(d[0]), LF(d[1]), LF(d[2])};
  LF dir_l[3], high_l[3], inv_l[3], t_in, t_out;
  LU corner_l, in_axis_l;
  enter_root(lo, ld, LF(one) / LF(big), dir_l, high_l, inv_l, corner_l, t_in, t_out, in_axis_l);
  const F da[3] = {dir_l[0].v, dir_l[1].v, dir_l[2].v}, high[3] = {high_l[0].v, high_l[1].v, high_l[2].v};
  const F inv[3] = {inv_l[0].v, inv_l[1].v, inv_l[2].v};
  const I corner = corner_l.v, in_axis = in_axis_l.v;
  const F tau_min = W::mul(tmin, big), tau_max = W::mul(tmax, big);
  const M from_inside = W::template compare<_CMP_GE_OQ>(tau_min, t_in.v);
  const F tau = W::select(from_inside, t_in.v, tau_min);
  ok = W::both(ok, W::both(le(tau, t_out.v), le(tau, tau_max)));
  LF s_in_l(tau_min), s_out_l(tau_max);
  LU s_axis_l;
  clip_to_bounds(v, lo, inv_l, s_in_l, s_out_l, s_axis_l);
  const F s_in = s_in_l.v;
  F s_out = s_out_l.v;
  const I s_axis = s_axis_l.v;
  ok = W::both(ok, le(s_in, s_out));
  LF k_in = s_in_l, k_out = s_out_l;
  clip_to_dop(v, lo, dir_l, k_in, k_out);
  ok = W::both(ok, le(k_in.v, k_out.v));
  s_out = W::min(s_out, k_out.v);
  const M skip = gt(s_in, tau);
  const F begin = W::select(skip, tau, s_in);
  F p[3];
  for (int a = 0; a < 3; ++a) {
    p[a] = W::min(W::max(W::add(o[a], W::mul(begin, da[a])), zero), one);
    // On the bounds' face exactly, where the ray enters them.
    const M on_face = W::both(skip, W::equal(s_axis, W::u(static_cast<uint32_t>(a))));
    p[a] = W::select(on_face, p[a], W::select(gt(da[a], zero), W::f(v.scene_hi[a]), W::f(v.scene_lo[a])));
  }

  // lanes::next_axis and lanes::on_axis (lane_types.h) on this function's plain registers.
  auto next_axis = [](I a) { return lanes::next_axis(LU(a)).v; };
  auto on_axis = [](const F* x, I axis) {
    const LF l[3] = {LF(x[0]), LF(x[1]), LF(x[2])};
    return lanes::on_axis(l, LU(axis)).v;
  };
  // Far origins (kFarOrigin): detail::start_point_exactly(), in double half a register at a
  // time. Both of its points, through the entry plane and at tmin, are computed; each lane
  // keeps its own, and its t (t_through, or tmin) as t_start.
  alignas(64) double t_through[kN];
  const M far = W::both(ok, gt(W::max(W::max(W::magnitude(o[0]), W::magnitude(o[1])), W::magnitude(o[2])), W::f(kFarOrigin)));
  int exact_start = 0, at_tmin_start = 0;
  if (W::bits(far)) {
    using L = typename W::Doubles;
    using D = typename L::D;
    const I axis = W::blend(skip, in_axis, s_axis);
    const F plane = W::select(skip, W::sub(one, on_axis(high, in_axis)), on_axis(p, s_axis));
    const M at_tmin = W::but_not(from_inside, skip);
    const M exact = W::both(far, W::either(at_tmin, W::template compare<_CMP_NEQ_UQ>(on_axis(dir, axis), zero)));
    const F root_lo[3] = {W::f(v.root_lo[0]), W::f(v.root_lo[1]), W::f(v.root_lo[2])};
    const D inv_size = L::set(1.0 / v.root_size);
    auto local = [&](F org_a, F lo_a, int h) { return L::mul(L::sub(W::half_to_double(org_a, h), W::half_to_double(lo_a, h)), inv_size); };
    D via_plane[3][2], via_tmin[3][2];
    constexpr int kHalf = static_cast<int>(L::kWidth);
    for (int h = 0; h < 2; ++h) {
      const D through = L::div(L::sub(W::half_to_double(plane, h), local(on_axis(org, axis), on_axis(root_lo, axis), h)),
                               L::mul(W::half_to_double(on_axis(dir, axis), h), inv_size));
      const D at = W::half_to_double(tmin, h);
      L::store(t_through + h * kHalf, through);
      for (int a = 0; a < 3; ++a) {
        const D od = local(org[a], root_lo[a], h), dd = L::mul(W::half_to_double(dir[a], h), inv_size);
        via_plane[a][h] = L::add(od, L::mul(through, dd));
        via_tmin[a][h] = L::add(od, L::mul(at, dd));
      }
    }
    exact_start = W::bits(exact);
    at_tmin_start = W::bits(at_tmin);
    for (int a = 0; a < 3; ++a) {
      F q = W::select(at_tmin, W::from_doubles(via_plane[a][0], via_plane[a][1]), W::from_doubles(via_tmin[a][0], via_tmin[a][1]));
      q = W::min(W::max(q, zero), one);
      q = W::select(W::but_not(W::equal(axis, W::u(static_cast<uint32_t>(a))), at_tmin), q, plane);
      p[a] = W::select(exact, p[a], q);
    }
  }

  // §4.1: the cube-map texel of the entry point, for rays entering through the root's face.
  const M entering = W::but_not(ok, W::either(from_inside, skip));
  const LF p_l[3] = {LF(p[0]), LF(p[1]), LF(p[2])};
  const I texel = detail::cube_map_texel(v, in_axis_l, high_l, p_l).v;
  I cell = W::blend(entering, W::u(kNoCell), W::gather(entering, reinterpret_cast<const int*>(v.cube_map), texel));
  // bounds_map_leaf(), for the lanes that begin on the scene's bounds.
  const M on_bounds = W::both(ok, skip);
  if (v.bounds_res && W::bits(on_bounds)) {
    const I bounds_b = next_axis(s_axis), bounds_c = next_axis(bounds_b);
    const I bounds_face = W::add(W::shift_left(s_axis, 1), W::bit(W::template compare<_CMP_NGT_UQ>(on_axis(da, s_axis), zero), 1));
    const int* faces = reinterpret_cast<const int*>(v.bounds_faces);
    const I face_at = W::mul(bounds_face, W::u(sizeof(BoundsFace) / sizeof(uint32_t)));
    const F bounds_res = W::f(static_cast<float>(v.bounds_res));
    const I x = W::sub(W::truncate(W::mul(on_axis(p, bounds_b), bounds_res)), W::gather(on_bounds, faces + 1, face_at));
    const I y = W::sub(W::truncate(W::mul(on_axis(p, bounds_c), bounds_res)), W::gather(on_bounds, faces + 2, face_at));
    const I nx = W::gather(on_bounds, faces + 3, face_at), ny = W::gather(on_bounds, faces + 4, face_at);
    auto below = [](I i, I n) { return W::equal(W::min(i, W::sub(n, W::u(1))), i); };  // i < n, unsigned
    const M known = W::both(on_bounds, W::both(below(x, nx), below(y, ny)));
    const I at = W::add(W::gather(known, faces, face_at), W::add(W::mul(y, nx), x));
    cell = W::blend(known, cell, W::gather(known, reinterpret_cast<const int*>(v.bounds_map), at));
  }

  alignas(64) float lanes[18][kN];
  alignas(64) uint32_t ints[2][kN];
  for (int a = 0; a < 3; ++a) {
    W::store(lanes[a], p[a]);
    W::store(lanes[3 + a], da[a]);
    W::store(lanes[6 + a], high[a]);
    W::store(lanes[9 + a], W::select(gt(da[a], zero), W::f(-1.0f), one));
    W::store(lanes[15 + a], inv[a]);
  }
  W::store(lanes[12], big);
  W::store(lanes[13], begin);
  W::store(lanes[14], W::sub(s_out, begin));
  W::store(ints[0], corner);
  W::store(ints[1], cell);
  const int valid = W::bits(ok);
  for (uint32_t l = 0; l < n; ++l) {
    if (!(valid >> l & 1)) continue;
    WalkRay& w = out[l];
    for (int a = 0; a < 3; ++a) {
      w.org[a] = lanes[a][l];
      w.dir[a] = lanes[3 + a][l];
      w.high[a] = lanes[6 + a][l];
      w.sign[a] = lanes[9 + a][l];
      w.inv[a] = lanes[15 + a][l];
    }
    w.scale = lanes[12][l];
    w.t_start = static_cast<double>(lanes[13][l]) / w.scale;
    if (exact_start >> l & 1) w.t_start = at_tmin_start >> l & 1 ? static_cast<double>(rays[l].tmin) : t_through[l];
    w.tau_end = lanes[14][l];
    w.corner = static_cast<int>(ints[0][l]);
    w.cell = ints[1][l];
    // A texel covered by several leaves, or a ray starting inside: located exactly.
    if (w.cell == kNoCell) w.cell = detail::locate_leaf(v, w.org, guess);
  }
  for (int todo = extreme; todo; todo &= todo - 1) {
    const int l = __builtin_ctz(static_cast<unsigned>(todo));
    out[l] = start_walk(v, rays[l]);
  }
}

}  // namespace

template <int Width>
void start_walk_lanes(const OctreeView& v, const Ray* rays, uint32_t n, WalkRay* out, uint32_t& locate_guess) {
#if OCTRACE_LANES16
  static_assert(Width == 16, "the width of this instruction set");
  start<lanes::Ops16>(v, rays, n, out, locate_guess);
#else
  static_assert(Width == 8, "the width of this instruction set");
  start<lanes::Ops8>(v, rays, n, out, locate_guess);
#endif
}

#if OCTRACE_LANES16
template void start_walk_lanes<16>(const OctreeView&, const Ray*, uint32_t, WalkRay*, uint32_t&);
#else
template void start_walk_lanes<8>(const OctreeView&, const Ray*, uint32_t, WalkRay*, uint32_t&);
#endif

OCTRACE_ISA_END
}  // namespace octrace

#endif
