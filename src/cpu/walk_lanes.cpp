// The lane walk: see walk_lanes.h for why and what it guarantees.
#include "walk_lanes.h"

#if OCTRACE_WALK_LANES

#include "start_lanes.h"

namespace octrace {
OCTRACE_ISA_BEGIN

namespace {

// The paper's tables (tables.h), cut to the row a ray needs and packed in one 32-bit word, so a
// lane looks its entry up with one shift instead of a gather. The exit corner of a ray is fixed
// by its direction, so its row of the exit table is too: 8 entries of 3 bits.
constexpr uint32_t exit_row(int corner) {
  uint32_t row = 0;
  for (int bits = 0; bits < 8; ++bits) row |= static_cast<uint32_t>(tables::kExit.face[corner][bits]) << (3 * bits);
  return row;
}
// Of the six faces only the three toward the direction's signs can be exit faces, one per axis:
// the quadrant entries of face 2a + high_a sit at bits 8a + 2 * (sign bits), 2 bits each.
constexpr uint32_t quadrant_row(int corner) {
  uint32_t row = 0;
  for (int a = 0; a < 3; ++a)
    for (int bits = 0; bits < 4; ++bits)
      row |= static_cast<uint32_t>(tables::kQuadrant.quadrant[2 * a + ((corner >> a) & 1)][bits]) << (8 * a + 2 * bits);
  return row;
}
constexpr auto make_rows(uint32_t (*row)(int)) {
  struct Rows {
    uint32_t of[8];
  } r{};
  for (int k = 0; k < 8; ++k) r.of[k] = row(k);
  return r;
}
constexpr auto kExitRows = make_rows(exit_row);
constexpr auto kQuadrantRows = make_rows(quadrant_row);

/// The walk state of W::kWidth rays, one lane each (WalkRay, transposed).
template <class W>
struct Lanes {
  static constexpr int kN = W::kWidth;
  alignas(64) float org[3][kN];
  alignas(64) float dir[3][kN];
  alignas(64) float high[3][kN];
  alignas(64) float sign[3][kN];
  alignas(64) float inv[3][kN];
  alignas(64) float tau_end[kN];
  alignas(64) float tau_stop[kN];  ///< stop_tau() of the nearest hit so far, or tau_end
  alignas(64) uint32_t cell[kN];
  // What look_ahead() found, taken by the triangle round and by settle().
  alignas(64) uint32_t tri_count[kN];  ///< of the current leaf
  alignas(64) uint32_t tri_offset[kN];
  alignas(64) uint32_t next[kN];
  alignas(64) float corner_offset[3][kN];  ///< r of leaf_exit: the walk origin from the exit corner
  int may_go = 0;  ///< lanes whose leaf has a neighbor across the exit face
  int test = 0;    ///< lanes whose leaf's triangles the ray may hit (leaf_misses_slab)
  alignas(64) uint32_t visits[kN];     ///< leaves visited (RayStats::cells)
  alignas(64) uint32_t steps[kN];  ///< leaves left before the corrupt-structure bound
  alignas(64) uint32_t exit_row[kN];
  alignas(64) uint32_t quadrant_row[kN];
  Nearest best[kN];
  double t_start[kN], scale[kN];  ///< for stop_tau(), one lane at a time
  RayShear shear[kN];
  RayStats stats[kN];  ///< the triangle tests intersect_leaf counts (leaves: `visits`)
  size_t ray[kN];

  void load(int l, const WalkRay& w, const Ray& r, int32_t skip, size_t index, const OctreeView& v) {
    for (int a = 0; a < 3; ++a) {
      org[a][l] = w.org[a];
      dir[a][l] = w.dir[a];
      high[a][l] = w.high[a];
      sign[a][l] = w.sign[a];
      inv[a][l] = w.inv[a];
    }
    t_start[l] = w.t_start;
    scale[l] = w.scale;
    tau_end[l] = w.tau_end;
    tau_stop[l] = w.tau_end;
    cell[l] = w.cell;
    visits[l] = 1;
    steps[l] = v.leaf_count;
    exit_row[l] = kExitRows.of[w.corner];
    quadrant_row[l] = kQuadrantRows.of[w.corner];
    best[l] = Nearest{};
    best[l].skip = skip;
    shear[l] = make_shear(r);
    stats[l] = RayStats{};
    ray[l] = index;
  }
};

/// The first half of a leaf step of every lane in `active`: leaf_exit() but its stop test, and
/// next_leaf() of traverse_octree.h, and the slab test of the leaf's triangles, lane by lane.
/// None of it depends on the leaf's triangles, so it runs before they are tested.
template <class W>
void look_ahead(const OctreeView& v, Lanes<W>& s, typename W::M active) {
  using F = typename W::F;
  using I = typename W::I;
  using M = typename W::M;
  const int* cells = reinterpret_cast<const int*>(v.cells);
  const float* boxes = &v.boxes[0].lo[0];
  const I addr = W::load(s.cell);
  const I leaf = W::gather(active, cells + cell::kLeafIndex, addr);
  const I counts = W::gather(active, cells + cell::kNeighborCounts, addr);
  // The leaf's triangles from the record just gathered: read here and not with the next leaf's
  // address in the previous step, where they were a second cache miss in the step's chain.
  const I tri_count = W::gather(active, cells + cell::kTriCount, addr);
  W::store(s.tri_count, tri_count);
  W::store(s.tri_offset, W::gather(active, cells + cell::kTriOffset, addr));
  const I box_at = W::shift_left(leaf, 2);
  F lo[3];
  for (int k = 0; k < 3; ++k) lo[k] = W::gather(active, boxes + k, box_at);
  const F size = W::gather(active, boxes + 3, box_at);

  // leaf_exit: r from the exit corner, m from the center.
  F o[3], d[3], r[3], m[3];
  const F half = W::mul(W::f(0.5f), size);
  for (int k = 0; k < 3; ++k) {
    o[k] = W::load(s.org[k]);
    d[k] = W::load(s.dir[k]);
    r[k] = W::sub(o[k], W::add(lo[k], W::mul(W::load(s.high[k]), size)));
    m[k] = W::sub(o[k], W::add(lo[k], half));
  }
  auto cross = [](F a, F b, F c, F e) { return W::sub(W::mul(a, b), W::mul(c, e)); };
  // 1 << k in the lanes where x > 0: one sign bit of a Plücker product.
  auto sign_bit = [](F x, int k) { return W::bit(W::positive(x), 1u << k); };
  // §4.2.1: the exit face from three signs.
  const I face_bits = W::bit_or(W::bit_or(sign_bit(cross(r[1], d[2], r[2], d[1]), 0), sign_bit(cross(r[2], d[0], r[0], d[2]), 1)),
                                sign_bit(cross(r[0], d[1], r[1], d[0]), 2));
  const I face = W::bit_and(W::shift_right(W::load(s.exit_row), W::mul(face_bits, W::u(3))), W::u(7));
  // §4.2.2: the median signs of the three candidate faces, in leaf_exit's bit order.
  I median = W::bit_or(sign_bit(cross(m[2], d[0], r[0], d[2]), 0), sign_bit(cross(r[0], d[1], m[1], d[0]), 1));
  median = W::bit_or(median, W::bit_or(sign_bit(cross(m[0], d[1], r[1], d[0]), 2), sign_bit(cross(r[1], d[2], m[2], d[1]), 3)));
  median = W::bit_or(median, W::bit_or(sign_bit(cross(m[1], d[2], r[2], d[1]), 4), sign_bit(cross(r[2], d[0], m[0], d[2]), 5)));
  const I face_even = W::and_not(face, W::u(1));  // 2a: the exit axis times two
  const I quadrant_bits = W::bit_and(W::shift_right(median, face_even), W::u(3));
  const I quadrant_at = W::add(W::shift_left(face_even, 2), W::shift_left(quadrant_bits, 1));
  const I quadrant = W::bit_and(W::shift_right(W::load(s.quadrant_row), quadrant_at), W::u(3));
  for (int k = 0; k < 3; ++k) W::store(s.corner_offset[k], r[k]);

  // leaf_misses_slab(), the same operations in the same order, for the lanes with triangles.
  const M with_triangles = W::but_not(active, W::zero(tri_count));
  const float* slabs = &v.slabs[0].n[0];
  const I slab_at = W::mul(leaf, W::u(sizeof(LeafSlab) / sizeof(float)));  // < the cell words: records are longer
  const F pad = W::f(1.0f / (1 << 18));
  F t_in = W::f(-kInf), t_out = W::f(kInf), at_origin, rate;
  for (int k = 0; k < 3; ++k) {
    const F inv = W::load(s.inv[k]);
    const F low = W::mul(W::sub(W::sub(lo[k], pad), o[k]), inv), high = W::mul(W::sub(W::add(W::add(lo[k], size), pad), o[k]), inv);
    t_in = W::max(t_in, W::min(low, high));
    t_out = W::min(t_out, W::max(low, high));
    const F n = W::gather(with_triangles, slabs + k, slab_at);
    at_origin = k == 0 ? W::mul(n, o[k]) : W::add(at_origin, W::mul(n, o[k]));
    rate = k == 0 ? W::mul(n, d[k]) : W::add(rate, W::mul(n, d[k]));
  }
  const F slab_lo = W::gather(with_triangles, slabs + 3, slab_at), slab_hi = W::gather(with_triangles, slabs + 4, slab_at);
  const F d_in = W::add(at_origin, W::mul(t_in, rate)), d_out = W::add(at_origin, W::mul(t_out, rate));
  auto lt = [](F a, F b) { return W::template compare<_CMP_LT_OQ>(a, b); };
  const M misses = W::either(W::both(lt(d_in, slab_lo), lt(d_out, slab_lo)), W::both(lt(slab_hi, d_in), lt(slab_hi, d_out)));
  s.test = W::bits(W::but_not(with_triangles, misses));

  // next_leaf (§4.2.3): neighbor count n of the exit face (a nibble of kSixteen is 16), where
  // its addresses start, and entry (n / 4) q + (n / 16) s of them: the only one, quadrant q of
  // four, or sub-quadrant s of quadrant q of sixteen.
  const I face4 = W::shift_left(face, 2);
  const I nibble = W::bit_and(W::shift_right(counts, face4), W::u(0xF));
  const M sixteen = W::equal(nibble, W::u(cell::kSixteen));
  const I n = W::add_one(sixteen, nibble);
  I below = W::bit_and(counts, W::sub(W::shift_left(W::u(1), face4), W::u(1)));
  I sixteens = W::bit_and(below, W::shift_right(below, 1));  // bit 4f: face f below has sixteen
  sixteens = W::bit_and(W::bit_and(sixteens, W::shift_right(sixteens, 2)), W::u(0x111111));
  below = W::add(W::bit_and(below, W::u(0x0F0F0F)), W::bit_and(W::shift_right(below, 4), W::u(0x0F0F0F)));
  const I offset = W::add(W::bit_and(W::shift_right(W::mul(below, W::u(0x010101)), 16), W::u(0xFF)),
                          W::bit_and(W::shift_right(W::mul(sixteens, W::u(0x111111)), 20), W::u(0xF)));
  // exit_sub_quadrant(), the same operations, when some lane's face has sixteen: a tenth of
  // the lane steps of a primary frame, in about half the group steps (Bunny 46%, Dragon 57%);
  // the other half skip its 50 operations.
  const I sub = !W::bits(sixteen) ? W::u(0) : [&] {
    const I axis = W::shift_right(face, 1);
    const M axis0 = W::equal(axis, W::u(0)), axis1 = W::equal(axis, W::u(1));
    auto pick = [&](const F* x, int shift) {  // x[(a + shift) % 3] in each lane, a the exit axis
      return W::select(axis0, W::select(axis1, x[(2 + shift) % 3], x[(1 + shift) % 3]), x[shift]);
    };
    const F r_a = pick(r, 0), d_a = pick(d, 0), d_b = pick(d, 1), d_c = pick(d, 2);
    auto quarter_line = [&](int shift, uint32_t quadrant_bit) {  // o - (lo + 1/4 or 3/4 of the size) on axis b or c
      const M upper = W::nonzero(W::bit_and(quadrant, W::u(quadrant_bit)));
      return W::sub(pick(o, shift), W::add(pick(lo, shift), W::mul(W::select(upper, W::f(0.25f), W::f(0.75f)), size)));
    };
    const F m_b = quarter_line(1, 1), m_c = quarter_line(2, 2);
    const I sub_bits = W::bit_or(sign_bit(cross(m_c, d_a, r_a, d_c), 0), sign_bit(cross(r_a, d_b, m_b, d_a), 1));
    const I sub_at = W::add(W::shift_left(face_even, 2), W::shift_left(sub_bits, 1));
    return W::bit_and(W::shift_right(W::load(s.quadrant_row), sub_at), W::u(3));
  }();
  const I entry = W::add(W::mul(W::shift_right(n, 2), quadrant), W::mul(W::shift_right(n, 4), sub));
  const I at = W::add(W::add(addr, W::u(cell::kHeaderWords)), W::add(offset, entry));
  const I steps = W::sub(W::load(s.steps), W::u(1));
  const M go = W::but_not(W::but_not(active, W::zero(n)), W::zero(steps));
  const I next = W::gather(go, cells, at);
  W::store(s.next, next);
  W::store(s.steps, steps);
  s.may_go = W::bits(go);
}

/// The second half, once the leaf's triangles are tested: the stop test of leaf_exit() (the
/// nearest hit, or the end, lies before all three exit planes) for the lanes in `walking`.
/// Returns the lanes that go on; their `cell` is the next leaf.
template <class W>
int settle(Lanes<W>& s, int walking) {
  using F = typename W::F;
  using M = typename W::M;
  const F tau_stop = W::load(s.tau_stop);
  M before = W::mask(walking);
  for (int k = 0; k < 3; ++k)
    before = W::both(before, W::negative(W::mul(W::add(W::load(s.corner_offset[k]), W::mul(tau_stop, W::load(s.dir[k]))), W::load(s.sign[k]))));
  const M go = W::but_not(W::mask(walking & s.may_go), before);
  W::store(s.cell, W::blend(go, W::load(s.cell), W::load(s.next)));
  W::store(s.visits, W::add_one(go, W::load(s.visits)));
  return W::bits(go);
}

/// trace_octree_lanes with the operations of W.
template <Query Q, class W>
void walk(const OctreeView& v, const Ray* rays, Hit* hits, RayStats* stats, size_t begin, size_t end, const int32_t* skip) {
  constexpr int kN = W::kWidth;
  // Groups of lanes, stepped one after the other: the steps of a group are one dependent
  // chain of gathers, and the other groups' chains overlap it (docs/results.md: three groups
  // beat two by 3% at eight lanes and by 1-2% at sixteen).
  constexpr int kGroups = 3;
  struct Group {
    Lanes<W> s;
    int active = 0;
  } groups[kGroups];
  // Rays are set up a register at a time (start_lanes.h) and handed to lanes as lanes free up;
  // rays that miss the root are answered at once.
  constexpr uint32_t kBatch = kN;
  WalkRay ready[kBatch];
  size_t next = begin, ready_from = begin;
  uint32_t ready_count = 0, taken = 0;
  uint32_t locate_guess = 0;  // the leaf of the last ray from inside: its neighbours' often (start_walk_lanes)
  auto fill = [&](Group& g, int l) {
    for (;;) {
      if (taken == ready_count) {
        if (next == end) return;
        ready_count = static_cast<uint32_t>(end - next < kBatch ? end - next : kBatch);
        start_walk_lanes<kN>(v, rays + next, ready_count, ready, locate_guess);
        ready_from = next;
        next += ready_count;
        taken = 0;
      }
      const size_t i = ready_from + taken;
      const WalkRay& w = ready[taken++];
      if (w.cell != kNoCell) {
        g.s.load(l, w, rays[i], skip_of(skip, i), i, v);
        g.active |= 1 << l;
        return;
      }
      hits[i] = Hit{};
      if (stats) stats[i] = RayStats{};
    }
  };
  auto finish = [&](Group& g, int l) {
    hits[g.s.ray[l]] = g.s.best[l].hit;
    if (stats) stats[g.s.ray[l]] = {g.s.visits[l], g.s.stats[l].tris, g.s.stats[l].exact};
    g.active &= ~(1 << l);
    fill(g, l);
  };
  for (Group& g : groups)
    for (int l = 0; l < kN; ++l) fill(g, l);
  for (;;) {
    bool any = false;
    for (Group& g : groups)
      if (g.active) look_ahead(v, g.s, W::mask(g.active)), any = true;
    if (!any) break;
    int go[kGroups];
    for (int k = 0; k < kGroups; ++k) {
      // The triangles of each lane's leaf that the slab test left, one lane at a time (the
      // triangle lanes of triangle_simd.h serve one leaf's triangles).
      Lanes<W>& s = groups[k].s;
      int found = 0;  // any-hit lanes done: they do not go on
      for (int todo = s.test; todo; todo &= todo - 1) {
        const int l = __builtin_ctz(static_cast<unsigned>(todo));
        if (!intersect_leaf<Q>(s.shear[l], triangle_run(v.triangles, s.tri_offset[l], s.tri_count[l]), rays[s.ray[l]],
                               s.best[l], s.stats[l]))
          continue;
        if (Q == Query::Any) found |= 1 << l;
        s.tau_stop[l] = stop_tau(s.best[l].t, s.t_start[l], s.scale[l], s.tau_end[l]);
      }
      const int walking = groups[k].active & ~found;
      go[k] = walking ? settle(s, walking) : 0;
    }
    // Refilled lanes start at their first leaf, whose triangles the next round tests.
    for (int k = 0; k < kGroups; ++k)
      for (int done = groups[k].active & ~go[k]; done; done &= done - 1) finish(groups[k], __builtin_ctz(static_cast<unsigned>(done)));
  }
}

}  // namespace

template <Query Q, int Width>
void trace_octree_lanes(const OctreeView& v, const Ray* rays, Hit* hits, RayStats* stats, size_t begin, size_t end, const int32_t* skip) {
  static_assert(Width == kWidestLanes, "the width of this instruction set");
#if OCTRACE_LANES16
  walk<Q, lanes::Ops16>(v, rays, hits, stats, begin, end, skip);
#else
  walk<Q, lanes::Ops8>(v, rays, hits, stats, begin, end, skip);
#endif
}

template void trace_octree_lanes<Query::Closest, kWidestLanes>(const OctreeView&, const Ray*, Hit*, RayStats*, size_t, size_t, const int32_t*);
template void trace_octree_lanes<Query::Any, kWidestLanes>(const OctreeView&, const Ray*, Hit*, RayStats*, size_t, size_t, const int32_t*);

OCTRACE_ISA_END
}  // namespace octrace

#endif
