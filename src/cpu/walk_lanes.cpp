// The lane walk: see walk_lanes.h for why and what it guarantees.
#include "walk_lanes.h"

#if OCTRACE_WALK_LANES

#include "lane_types.h"
#include "start_lanes.h"
#include "triangle_lanes.h"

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
/// next_leaf() of traverse_octree.h, and the slab test of the leaf's triangles, lane by lane,
/// through the same pieces (corner_offsets, exit_face_bits, median_bits, misses_slab,
/// cell::neighbor_count and neighbor_offset) on lane types. None of it depends on the leaf's
/// triangles, so it runs before they are tested.
template <class W>
void look_ahead(const OctreeView& v, Lanes<W>& s, lanes::Mask<W> active) {
  using F = lanes::Float<W>;
  using U = lanes::Uint<W>;
  using M = lanes::Mask<W>;
  const U addr = U::load(s.cell);
  // The record's header, each lane's six words loaded and transposed (load_records), and
  // below its slab's five: two transposes instead of ten gathers, the step's dearest
  // instructions here (about 40% of look_ahead's samples on ambient occlusion). Measured at one
  // thread (docs/results.md, twenty-first session): rays from inside and bounces 1.02-1.06x,
  // ambient occlusion 1.03x, a camera's frame (which descends) unchanged.
  static_assert(cell::kHeaderWords == 6 && cell::kBoxCode + 1 < cell::kHeaderWords, "the header's words");
  U header[cell::kHeaderWords];
  load_records(active, v.cells, addr, header);
  const U counts = header[cell::kNeighborCounts];
  // The leaf's triangles from the record just loaded: read here and not with the next leaf's
  // address in the previous step, where they were a second cache miss in the step's chain.
  const U tri_count = header[cell::kTriCount];
  tri_count.store(s.tri_count);
  header[cell::kTriOffset].store(s.tri_offset);
  // The leaf's box from its record's words (cell::decode_box): no load after the record's.
  F lo[3], size, o[3], d[3], high[3], r[3], m[3];
  cell::decode_box(header[cell::kBoxCode], header[cell::kBoxCode + 1], counts, lo, size);
  for (int k = 0; k < 3; ++k) {
    o[k] = F::load(s.org[k]);
    d[k] = F::load(s.dir[k]);
    high[k] = F::load(s.high[k]);
  }
  // leaf_misses_slab()'s slab, for the lanes with triangles, from the record's last words
  // (cell::kSlabWords): loaded before the exit face's arithmetic.
  const M with_triangles = active & !(tri_count == U(0u));
  static_assert(cell::kSlabWords == 5, "n, lo, hi");
  U slab[cell::kSlabWords];
  load_records(with_triangles, v.cells, addr + cell::slab_offset(counts), slab);
  F n[3];
  for (int k = 0; k < 3; ++k) n[k] = bits_to_float(slab[k]);
  const F slab_lo = bits_to_float(slab[3]), slab_hi = bits_to_float(slab[4]);

  // leaf_exit: the exit face from three signs (§4.2.1), a lookup in the ray's packed row of
  // the table (3 bits an entry), and the median signs of the three candidate faces (§4.2.2).
  corner_offsets(o, high, lo, size, r, m);
  const U face = (U::load(s.exit_row) >> (exit_face_bits<U>(r, d) * U(3u))) & U(7u);
  const U median = median_bits<U>(r, m, d);
  const U face_even = face & U(~1u);  // 2a: the exit axis times two
  const U quadrant_bits = (median >> face_even) & U(3u);
  const U quadrant_at = (face_even << 2) + (quadrant_bits << 1);
  const U quadrant = (U::load(s.quadrant_row) >> quadrant_at) & U(3u);
  for (int k = 0; k < 3; ++k) r[k].store(s.corner_offset[k]);

  // leaf_misses_slab(), for the lanes with triangles.
  F inv[3];
  for (int k = 0; k < 3; ++k) inv[k] = F::load(s.inv[k]);
  const M misses = misses_slab(o, d, inv, lo, size, n, slab_lo, slab_hi);
  s.test = (with_triangles & !misses).bits();

  // next_leaf (§4.2.3): entry (n / 4) q + (n / 16) s of the exit face's addresses: the only
  // one, quadrant q of four, or sub-quadrant s of quadrant q of sixteen.
  const U count = cell::neighbor_count(counts, face);
  const M sixteen = count == U(16u);
  const U offset = cell::neighbor_offset(counts, face);
  // exit_sub_quadrant(), the same operations, when some lane's face has sixteen: a tenth of
  // the lane steps of a primary frame, in about half the group steps (Bunny 46%, Dragon 57%);
  // the other half skip its 50 operations.
  const U sub = !sixteen.bits() ? U(0u) : [&] {
    const U axis = face >> 1;
    const M axis0 = axis == U(0u), axis1 = axis == U(1u);
    auto pick = [&](const F* x, int shift) {  // x[(a + shift) % 3] in each lane, a the exit axis
      return select(axis0, x[shift], select(axis1, x[(1 + shift) % 3], x[(2 + shift) % 3]));
    };
    const F r_a = pick(r, 0), d_a = pick(d, 0), d_b = pick(d, 1), d_c = pick(d, 2);
    auto quarter_line = [&](int shift, uint32_t quadrant_bit) {  // o - (lo + 1/4 or 3/4 of the size) on axis b or c
      const M upper = !((quadrant & U(quadrant_bit)) == U(0u));
      return pick(o, shift) - (pick(lo, shift) + select(upper, F(0.75f), F(0.25f)) * size);
    };
    const F m_b = quarter_line(1, 1), m_c = quarter_line(2, 2);
    const F zero(0.0f);
    const U sub_bits = masked(m_c * d_a - r_a * d_c > zero, U(1u)) | masked(r_a * d_b - m_b * d_a > zero, U(2u));
    const U sub_at = (face_even << 2) + (sub_bits << 1);
    return (U::load(s.quadrant_row) >> sub_at) & U(3u);
  }();
  const U entry = (count >> 2) * quadrant + (count >> 4) * sub;
  const U at = (addr + U(cell::kHeaderWords)) + (offset + entry);
  const U steps = U::load(s.steps) - U(1u);
  const M go = active & !(count == U(0u)) & !(steps == U(0u));
  gather(go, v.cells, at).store(s.next);
  steps.store(s.steps);
  s.may_go = go.bits();
  // The next leaf's record, the head of the next step's chain of loads, on its way during the
  // triangle round: 5-8% of `octrace trace` on the Dragon's bounces and rays from inside, at
  // one thread (docs/results.md, eighteenth session). Fetching the leaf's triangles here too
  // gained nothing. Since the record holds its box and slab (6 + neighbors + 5 words) most
  // records span two cache lines: word 15 is in the second unless the record starts a line
  // (rays from inside 1.13x on both meshes, nineteenth session).
  for (int m = s.may_go; m; m &= m - 1) {
    const uint32_t* rec = v.cells + s.next[__builtin_ctz(static_cast<unsigned>(m))];
    __builtin_prefetch(rec);
    __builtin_prefetch(rec + 15);
  }
}

/// The second half, once the leaf's triangles are tested: the stop test of leaf_exit()
/// (before_exit_planes) for the lanes in `walking`. Returns the lanes that go on; their `cell`
/// is the next leaf.
template <class W>
[[gnu::always_inline]] inline int settle(Lanes<W>& s, int walking) {
  using F = lanes::Float<W>;
  using U = lanes::Uint<W>;
  using M = lanes::Mask<W>;
  F r[3], d[3], sign[3];
  for (int k = 0; k < 3; ++k) r[k] = F::load(s.corner_offset[k]), d[k] = F::load(s.dir[k]), sign[k] = F::load(s.sign[k]);
  const M before = M::of_bits(walking) & before_exit_planes(r, F::load(s.tau_stop), d, sign);
  const M go = M::of_bits(walking & s.may_go) & !before;
  select(go, U::load(s.next), U::load(s.cell)).store(s.cell);
  (U::load(s.visits) + masked(go, U(1u))).store(s.visits);
  return go.bits();
}

/// The triangle blocks of the last few leaves tested (LeafBlocks), by the word where the
/// leaf's triangle block starts. Secondary rays in a caller's order (ambient occlusion and
/// bounces from a frame's hits) start on the same surface as their neighbours and stay near it:
/// a consecutive batch of 8 such rays starts in 3 distinct leaves on the Bunny, so a leaf's
/// vertices are gathered and transposed once for several lanes. Measured at one thread
/// (docs/results.md, twenty-first session): ambient occlusion 1.04x, bounces 1.03-1.04x, rays
/// from random points (which rarely share a leaf) 0.96-1.03x, shadow rays in rows 1.00x.
class RecentLeaves {
 public:
  /// The blocks of the run whose block starts at word `at` (LeafBlocks::fits(run)).
  const LeafBlocks& blocks(uint32_t at, const TriangleRun& run) {
    Entry& e = entry_[(at * 2654435761u) >> (32 - kBits)];  // Fibonacci hashing
    if (e.at != at) e.blocks.make(run), e.at = at;
    return e.blocks;
  }

 private:
  static constexpr int kBits = 3;  // 4 and 16 entries measured alike
  struct Entry {
    uint64_t at = ~0ull;  // no 32-bit word offset: empty
    LeafBlocks blocks;
  };
  Entry entry_[1 << kBits];
};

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
  RecentLeaves recent;
  for (;;) {
    bool any = false;
    for (Group& g : groups)
      if (g.active) look_ahead(v, g.s, lanes::Mask<W>::of_bits(g.active)), any = true;
    if (!any) break;
    int go[kGroups];
    for (int k = 0; k < kGroups; ++k) {
      // The triangles of each lane's leaf that the slab test left, one lane at a time (the
      // triangle lanes of triangle_lanes.h serve one leaf's triangles).
      Lanes<W>& s = groups[k].s;
      int found = 0;  // any-hit lanes done: they do not go on
      for (int todo = s.test; todo; todo &= todo - 1) {
        const int l = __builtin_ctz(static_cast<unsigned>(todo));
        const TriangleRun run = triangle_run(v.triangles, s.tri_offset[l], s.tri_count[l]);
        const bool changed = LeafBlocks::fits(run)
                                 ? intersect_blocks<Q>(s.shear[l], recent.blocks(s.tri_offset[l], run), rays[s.ray[l]], s.best[l], s.stats[l])
                                 : intersect_leaf<Q>(s.shear[l], run, rays[s.ray[l]], s.best[l], s.stats[l]);
        if (!changed) continue;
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
