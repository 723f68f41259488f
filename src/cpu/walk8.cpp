// The eight-lane walk: see walk8.h for why and what it guarantees.
#include "walk8.h"

#if OCTRACE_WALK8
#include <immintrin.h>

#include "start8.h"

namespace octrace {

namespace {

constexpr int kLanes = 8;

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

/// The walk state of eight rays, one lane each (WalkRay, transposed).
struct Lanes {
  alignas(32) float org[3][kLanes];
  alignas(32) float dir[3][kLanes];
  alignas(32) float high[3][kLanes];
  alignas(32) float sign[3][kLanes];
  alignas(32) float t_start[kLanes];
  alignas(32) float scale[kLanes];
  alignas(32) float tau_end[kLanes];
  alignas(32) float best_t[kLanes];
  alignas(32) uint32_t cell[kLanes];
  alignas(32) uint32_t tri_count[kLanes];  ///< of the current leaf, read with its address
  alignas(32) uint32_t tri_offset[kLanes];
  alignas(32) uint32_t visits[kLanes];     ///< leaves visited (RayStats::cells)
  alignas(32) uint32_t steps[kLanes];  ///< leaves left before the corrupt-structure bound
  alignas(32) uint32_t exit_row[kLanes];
  alignas(32) uint32_t quadrant_row[kLanes];
  Hit hit[kLanes];
  RayShear shear[kLanes];
  RayStats stats[kLanes];  ///< the triangle tests intersect_leaf counts (leaves: `visits`)
  size_t ray[kLanes];

  void load(int l, const WalkRay& w, const Ray& r, size_t index, const OctreeView& v) {
    for (int a = 0; a < 3; ++a) {
      org[a][l] = w.org[a];
      dir[a][l] = w.dir[a];
      high[a][l] = w.high[a];
      sign[a][l] = w.sign[a];
    }
    t_start[l] = w.t_start;
    scale[l] = w.scale;
    tau_end[l] = w.tau_end;
    best_t[l] = kInf;
    cell[l] = w.cell;
    tri_count[l] = v.cells[w.cell + cell::kTriCount];
    tri_offset[l] = v.cells[w.cell + cell::kTriOffset];
    visits[l] = 1;
    steps[l] = v.leaf_count;
    exit_row[l] = kExitRows.of[w.corner];
    quadrant_row[l] = kQuadrantRows.of[w.corner];
    hit[l] = Hit{};
    shear[l] = make_shear(r);
    stats[l] = RayStats{};
    ray[l] = index;
  }
};

inline __m256 lane_f(const float* p) { return _mm256_load_ps(p); }
inline __m256i lane_u(const uint32_t* p) { return _mm256_load_si256(reinterpret_cast<const __m256i*>(p)); }
inline __m256i u32(uint32_t x) { return _mm256_set1_epi32(static_cast<int>(x)); }

/// 1 << k in the lanes where x > 0: one sign bit of a Plücker product.
inline __m256i sign_bit(__m256 x, int k) {
  return _mm256_and_si256(_mm256_castps_si256(_mm256_cmp_ps(x, _mm256_setzero_ps(), _CMP_GT_OQ)), u32(1u << k));
}

/// One leaf step of every lane in `active` (all bits set in a lane that walks): leaf_exit()
/// then next_leaf() of traverse_octree.h, lane by lane. Returns the lanes that go on; their
/// `cell` is the next leaf.
int step(const OctreeView& v, Lanes& s, __m256i active) {
  const int* cells = reinterpret_cast<const int*>(v.cells);
  const float* boxes = &v.boxes[0].lo[0];
  const __m256i addr = lane_u(s.cell), zero = _mm256_setzero_si256();
  const __m256i leaf = _mm256_mask_i32gather_epi32(zero, cells + cell::kLeafIndex, addr, active, 4);
  const __m256i counts = _mm256_mask_i32gather_epi32(zero, cells + cell::kNeighborCounts, addr, active, 4);
  const __m256i box_at = _mm256_slli_epi32(leaf, 2);
  const __m256 active_f = _mm256_castsi256_ps(active), zero_f = _mm256_setzero_ps();
  __m256 lo[3];
  for (int k = 0; k < 3; ++k) lo[k] = _mm256_mask_i32gather_ps(zero_f, boxes + k, box_at, active_f, 4);
  const __m256 size = _mm256_mask_i32gather_ps(zero_f, boxes + 3, box_at, active_f, 4);

  // leaf_exit: r from the exit corner, m from the center.
  __m256 r[3], m[3], d[3];
  const __m256 half = _mm256_mul_ps(_mm256_set1_ps(0.5f), size);
  for (int k = 0; k < 3; ++k) {
    const __m256 o = lane_f(s.org[k]);
    d[k] = lane_f(s.dir[k]);
    r[k] = _mm256_sub_ps(o, _mm256_add_ps(lo[k], _mm256_mul_ps(lane_f(s.high[k]), size)));
    m[k] = _mm256_sub_ps(o, _mm256_add_ps(lo[k], half));
  }
  auto cross = [](__m256 a, __m256 b, __m256 c, __m256 e) { return _mm256_sub_ps(_mm256_mul_ps(a, b), _mm256_mul_ps(c, e)); };
  // §4.2.1: the exit face from three signs.
  const __m256i face_bits = _mm256_or_si256(_mm256_or_si256(sign_bit(cross(r[1], d[2], r[2], d[1]), 0), sign_bit(cross(r[2], d[0], r[0], d[2]), 1)),
                                            sign_bit(cross(r[0], d[1], r[1], d[0]), 2));
  const __m256i face = _mm256_and_si256(_mm256_srlv_epi32(lane_u(s.exit_row), _mm256_mullo_epi32(face_bits, u32(3))), u32(7));
  // §4.2.2: the median signs of the three candidate faces, in leaf_exit's bit order.
  __m256i median = _mm256_or_si256(sign_bit(cross(m[2], d[0], r[0], d[2]), 0), sign_bit(cross(r[0], d[1], m[1], d[0]), 1));
  median = _mm256_or_si256(median, _mm256_or_si256(sign_bit(cross(m[0], d[1], r[1], d[0]), 2), sign_bit(cross(r[1], d[2], m[2], d[1]), 3)));
  median = _mm256_or_si256(median, _mm256_or_si256(sign_bit(cross(m[1], d[2], r[2], d[1]), 4), sign_bit(cross(r[2], d[0], m[0], d[2]), 5)));
  const __m256i face_even = _mm256_andnot_si256(u32(1), face);  // 2a: the exit axis times two
  const __m256i quadrant_bits = _mm256_and_si256(_mm256_srlv_epi32(median, face_even), u32(3));
  const __m256i quadrant_at = _mm256_add_epi32(_mm256_slli_epi32(face_even, 2), _mm256_slli_epi32(quadrant_bits, 1));
  const __m256i quadrant = _mm256_and_si256(_mm256_srlv_epi32(lane_u(s.quadrant_row), quadrant_at), u32(3));
  // The stop test: the nearest hit (or the end) lies before all three exit planes.
  const __m256 tau_stop = _mm256_min_ps(_mm256_mul_ps(_mm256_sub_ps(lane_f(s.best_t), lane_f(s.t_start)), lane_f(s.scale)), lane_f(s.tau_end));
  __m256 before = _mm256_castsi256_ps(active);
  for (int k = 0; k < 3; ++k) {
    const __m256 x = _mm256_mul_ps(_mm256_add_ps(r[k], _mm256_mul_ps(tau_stop, d[k])), lane_f(s.sign[k]));
    before = _mm256_and_ps(before, _mm256_cmp_ps(x, zero_f, _CMP_LT_OQ));
  }

  // next_leaf (§4.2.3): neighbor count n of the exit face, where its addresses start, and
  // (n / 4) * quadrant picks one of four or the only one.
  const __m256i face4 = _mm256_slli_epi32(face, 2);
  const __m256i n = _mm256_and_si256(_mm256_srlv_epi32(counts, face4), u32(0xF));
  __m256i below = _mm256_and_si256(counts, _mm256_sub_epi32(_mm256_sllv_epi32(u32(1), face4), u32(1)));
  below = _mm256_add_epi32(_mm256_and_si256(below, u32(0x0F0F0F)), _mm256_and_si256(_mm256_srli_epi32(below, 4), u32(0x0F0F0F)));
  const __m256i offset = _mm256_and_si256(_mm256_srli_epi32(_mm256_mullo_epi32(below, u32(0x010101)), 16), u32(0xFF));
  const __m256i at = _mm256_add_epi32(_mm256_add_epi32(addr, u32(cell::kHeaderWords)),
                                      _mm256_add_epi32(offset, _mm256_mullo_epi32(_mm256_srli_epi32(n, 2), quadrant)));
  const __m256i steps = _mm256_sub_epi32(lane_u(s.steps), u32(1));
  __m256i go = _mm256_andnot_si256(_mm256_castps_si256(before), active);
  go = _mm256_andnot_si256(_mm256_cmpeq_epi32(n, zero), go);
  go = _mm256_andnot_si256(_mm256_cmpeq_epi32(steps, zero), go);
  const __m256i next = _mm256_mask_i32gather_epi32(zero, cells, at, go, 4);
  _mm256_store_si256(reinterpret_cast<__m256i*>(s.cell), _mm256_blendv_epi8(addr, next, go));
  // The next leaf's triangles, so that the triangle round visits only the lanes that have some.
  _mm256_store_si256(reinterpret_cast<__m256i*>(s.tri_count), _mm256_mask_i32gather_epi32(zero, cells + cell::kTriCount, next, go, 4));
  _mm256_store_si256(reinterpret_cast<__m256i*>(s.tri_offset), _mm256_mask_i32gather_epi32(zero, cells + cell::kTriOffset, next, go, 4));
  _mm256_store_si256(reinterpret_cast<__m256i*>(s.visits), _mm256_sub_epi32(lane_u(s.visits), go));  // + 1 where go
  _mm256_store_si256(reinterpret_cast<__m256i*>(s.steps), steps);
  return _mm256_movemask_ps(_mm256_castsi256_ps(go));
}

inline __m256i lane_mask(int bits) {
  const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  return _mm256_cmpeq_epi32(_mm256_and_si256(u32(static_cast<uint32_t>(bits)), bit), bit);
}

}  // namespace

template <Query Q>
void trace_octree_walk8(const OctreeView& v, const Ray* rays, Hit* hits, RayStats* stats, size_t begin, size_t end) {
  // Groups of eight lanes, stepped one after the other: the steps of a group are one
  // dependent chain of gathers, and the other groups' chains overlap it (measured: two groups
  // 3-4% faster than one, three another 3%, four no more; docs/results.md).
  constexpr int kGroups = 3;
  struct Group {
    Lanes s;
    int active = 0;
  } groups[kGroups];
  // Rays are set up eight at a time (start8.h) and handed to lanes as lanes free up; rays that
  // miss the root are answered at once.
  WalkRay ready[kLanes];
  size_t next = begin, ready_from = begin;
  uint32_t ready_count = 0, taken = 0;
  auto fill = [&](Group& g, int l) {
    for (;;) {
      if (taken == ready_count) {
        if (next == end) return;
        ready_count = static_cast<uint32_t>(end - next < kLanes ? end - next : kLanes);
        start_walk8(v, rays + next, ready_count, ready);
        ready_from = next;
        next += ready_count;
        taken = 0;
      }
      const size_t i = ready_from + taken;
      const WalkRay& w = ready[taken++];
      if (w.cell != kNoCell) {
        g.s.load(l, w, rays[i], i, v);
        g.active |= 1 << l;
        return;
      }
      hits[i] = Hit{};
      if (stats) stats[i] = RayStats{};
    }
  };
  auto finish = [&](Group& g, int l) {
    hits[g.s.ray[l]] = g.s.hit[l];
    if (stats) stats[g.s.ray[l]] = {g.s.visits[l], g.s.stats[l].tris};
    g.active &= ~(1 << l);
    fill(g, l);
  };
  for (Group& g : groups)
    for (int l = 0; l < kLanes; ++l) fill(g, l);
  int walking[kGroups];
  for (;;) {
    bool any = false;
    for (int k = 0; k < kGroups; ++k) {
      // The triangles of each lane's leaf, one lane at a time (the triangle lanes of
      // triangle_simd.h serve one leaf's triangles).
      Lanes& s = groups[k].s;
      int found = 0;  // any-hit lanes done: they skip the step
      const __m256i empty = _mm256_cmpeq_epi32(lane_u(s.tri_count), _mm256_setzero_si256());
      for (int todo = groups[k].active & ~_mm256_movemask_ps(_mm256_castsi256_ps(empty)); todo; todo &= todo - 1) {
        const int l = __builtin_ctz(static_cast<unsigned>(todo));
        if (intersect_leaf<Q>(s.shear[l], triangle_run(v.tri_coords, v.tri_prims, s.tri_offset[l], s.tri_count[l]), rays[s.ray[l]], s.hit[l],
                              s.stats[l]) &&
            Q == Query::Any)
          found |= 1 << l;
        s.best_t[l] = s.hit[l].t;
      }
      walking[k] = groups[k].active & ~found;
      any |= groups[k].active != 0;
    }
    if (!any) break;
    // The groups' steps back to back: branch-free, so their chains overlap.
    int go[kGroups];
    for (int k = 0; k < kGroups; ++k) go[k] = walking[k] ? step(v, groups[k].s, lane_mask(walking[k])) : 0;
    // Refilled lanes start at their first leaf, whose triangles the next round tests.
    for (int k = 0; k < kGroups; ++k)
      for (int done = groups[k].active & ~go[k]; done; done &= done - 1) finish(groups[k], __builtin_ctz(static_cast<unsigned>(done)));
  }
}

template void trace_octree_walk8<Query::Closest>(const OctreeView&, const Ray*, Hit*, RayStats*, size_t, size_t);
template void trace_octree_walk8<Query::Any>(const OctreeView&, const Ray*, Hit*, RayStats*, size_t, size_t);

}  // namespace octrace

#endif
