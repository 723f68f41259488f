// OctreeData::derive_arrays: what the walk reads beside the paper's four arrays, computed from them
// at build and at load (an .oct file does not store it): each leaf's Morton key and record, the
// reference count, the locator, the triangles' box and k-DOP, each leaf's slab and the bounds map.
//
// One pass over the triangles gives the bounds and the slabs: each leaf's vertices are moved to
// the local frame once, in double, padded to whole groups of kLanes vertices by repeating the
// last one (a repeated vertex changes no minimum or maximum), and every bound is kept per lane,
// so the loops are elementwise and vectorize. This was half of an .oct's load time.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <vector>

#include "../cpu/clones.h"
#include "../cpu/parallel.h"
#include "bounds_map.h"
#include "hierarchy.h"
#include "octrace/error.h"
#include "octrace/octree.h"

namespace octrace {

namespace {

constexpr int kLanes = 8;
constexpr int kBounds = 3 + kDopDirections;  ///< the box's axes, then the k-DOP's directions
constexpr double kPad = 1.0 / (1 << 16);     ///< like the cells' (build_tree.h), beyond the walk's rounding

/// A leaf's vertices in the local frame (root = [0,1]^3): coordinate a of vertex j at
/// x[a * stride + j], for j below `stride`, a whole number of lanes. A block's vertices are
/// exactly its triangles' distinct corners (triangle_run.h), so every bound over the corners is
/// one over these: a third of the work of taking each reference's three corners.
struct LocalRun {
  std::vector<double> x;
  const TriangleRun* run = nullptr;
  uint32_t vertices = 0, stride = 0;

  /// local_coordinate() of every vertex; false if one is outside [0, 1], that is if its offset
  /// from the root's corner (exact in double) is not in [0, size]: NaN and inf are not.
  OCTRACE_CLONE_INLINE bool assign(const TriangleRun& r, Vec3 root_lo, float root_size, double inv_size) {
    run = &r;
    vertices = r.n == 0 ? 0 : r.prims[-1] & ~leaf_block::kWideLeaf;  // the block's header
    stride = (vertices + kLanes - 1) / kLanes * kLanes;
    x.resize(3 * static_cast<size_t>(stride));
    int inside = 1;
    for (int a = 0; a < 3; ++a) {
      double* out = x.data() + a * static_cast<size_t>(stride);
      const double lo = root_lo[a];
      for (uint32_t j = 0; j < vertices; ++j) {  // local_coordinate(), with the test beside it
        const double offset = static_cast<double>(r.vertices[3 * j + a]) - lo;
        inside &= (offset >= 0.0) & (offset <= root_size);
        out[j] = offset * inv_size;
      }
      for (uint32_t j = vertices; j < stride; ++j) out[j] = out[vertices - 1];  // a repeat changes no bound
    }
    return inside;
  }
  const double* coordinate(int a) const { return x.data() + a * static_cast<size_t>(stride); }
  /// Coordinate a of corner k of reference i.
  double corner(uint32_t i, int k, int a) const {
    return coordinate(a)[run->vertex_number(i, k)];
  }
};

/// Minimum and maximum of kBounds values, per lane: merged into one only at the end.
struct LaneBounds {
  double lo[kBounds][kLanes], hi[kBounds][kLanes];
  LaneBounds() {
    for (int k = 0; k < kBounds; ++k) std::fill(lo[k], lo[k] + kLanes, 1e300), std::fill(hi[k], hi[k] + kLanes, -1e300);
  }
  OCTRACE_CLONE_INLINE void add(const LocalRun& r) {
    const double *px = r.coordinate(0), *py = r.coordinate(1), *pz = r.coordinate(2);
    for (uint32_t i0 = 0; i0 < r.stride; i0 += kLanes)
      for (int j = 0; j < kLanes; ++j) {
        double v[kBounds] = {px[i0 + j], py[i0 + j], pz[i0 + j]};
        dop_dots(v, v + 3);
        for (int k = 0; k < kBounds; ++k) lo[k][j] = v[k] < lo[k][j] ? v[k] : lo[k][j], hi[k][j] = v[k] > hi[k][j] ? v[k] : hi[k][j];
      }
  }
  void merge(const LaneBounds& b) {
    for (int k = 0; k < kBounds; ++k)
      for (int j = 0; j < kLanes; ++j) lo[k][j] = std::min(lo[k][j], b.lo[k][j]), hi[k][j] = std::max(hi[k][j], b.hi[k][j]);
  }
  double min(int k) const { return *std::min_element(lo[k], lo[k] + kLanes); }
  double max(int k) const { return *std::max_element(hi[k], hi[k] + kLanes); }
};

/// The slab of a leaf's triangles (LeafSlab): n is their area-weighted mean normal, and the
/// bounds are padded by 2^-16 of the root, like the scene bounds, beyond the walk's rounding
/// (leaf_misses_slab). Computed in double, rounded outwards.
OCTRACE_CLONE_INLINE LeafSlab slab_of(const LocalRun& r) {
  double sum[3] = {0, 0, 0};
  for (uint32_t i = 0; i < r.run->n; ++i) {  // in order: the same normal for the same run, always
    double e[2][3];
    for (int k = 0; k < 2; ++k)
      for (int a = 0; a < 3; ++a) e[k][a] = r.corner(i, k + 1, a) - r.corner(i, 0, a);
    sum[0] += e[0][1] * e[1][2] - e[0][2] * e[1][1];
    sum[1] += e[0][2] * e[1][0] - e[0][0] * e[1][2];
    sum[2] += e[0][0] * e[1][1] - e[0][1] * e[1][0];
  }
  const double length = std::sqrt(sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]);
  if (!(length > 0.0) || !std::isfinite(length)) return kNoSlab;  // no triangles, or their normals cancel
  LeafSlab slab;
  for (int a = 0; a < 3; ++a) slab.n[a] = static_cast<float>(sum[a] / length);
  const double n[3] = {slab.n[0], slab.n[1], slab.n[2]};
  double lo[kLanes], hi[kLanes];
  std::fill(lo, lo + kLanes, kInf), std::fill(hi, hi + kLanes, -kInf);
  const double *px = r.coordinate(0), *py = r.coordinate(1), *pz = r.coordinate(2);
  for (uint32_t i0 = 0; i0 < r.stride; i0 += kLanes)
    for (int j = 0; j < kLanes; ++j) {
      const double d = n[0] * px[i0 + j] + n[1] * py[i0 + j] + n[2] * pz[i0 + j];
      lo[j] = d < lo[j] ? d : lo[j], hi[j] = d > hi[j] ? d : hi[j];
    }
  slab.lo = std::nextafter(static_cast<float>(*std::min_element(lo, lo + kLanes) - kPad), -kInf);  // one float step below: rounded outwards
  slab.hi = std::nextafter(static_cast<float>(*std::max_element(hi, hi + kLanes) + kPad), kInf);
  return slab;
}

/// The slabs of leaves [begin, end) into their records, and their vertices' bounds into `part`:
/// false when a vertex lies outside the root.
OCTRACE_AVX2_CLONES bool derive_leaves(OctreeData& o, size_t begin, size_t end, double inv_size, LaneBounds& part) {
  LocalRun local;
  bool inside = true;
  for (size_t leaf = begin; leaf < end; ++leaf) {
    const uint32_t at = o.leaf_cells[leaf];
    const TriangleRun run = triangle_run(o.triangles.data(), o.cells[at + cell::kTriOffset], o.cells[at + cell::kTriCount]);
    inside &= local.assign(run, o.root_lo, o.root_size, inv_size);
    if (run.n == 0) continue;
    part.add(local);
    const LeafSlab slab = slab_of(local);  // the record's last words (cell::kSlabWords)
    std::memcpy(o.cells.data() + at + cell::slab_offset(o.cells[at + cell::kNeighborCounts]), &slab, sizeof slab);
  }
  return inside;
}

}  // namespace

void OctreeData::derive_arrays() {
  const size_t n = leaf_count;
  leaf_keys.resize(n);
  leaf_cells.resize(n);
  size_t address = 0;
  for (size_t i = 0; i < n; ++i) {  // a record's address is the sum of the sizes before it
    leaf_cells[i] = static_cast<uint32_t>(address);
    address += cell::record_words(cells[address + cell::kTriCount], cells[address + cell::kNeighborCounts]);
  }
  parallel_for(n, 4096, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) leaf_keys[i] = record_key(cells.data() + leaf_cells[i], key_level);
  });
  if (!derive_from_index()) throw Error("octree: a triangle vertex lies outside the root (an internal error)");
}

bool OctreeData::derive_from_index() {
  const size_t n = leaf_count;
  references = 0;
  for (uint32_t address : leaf_cells) references += cells[address + cell::kTriCount];
  // The coarse grid of the locator, one entry more as a sentinel: 8^6 cells (1 MiB) at most, and
  // no more than twice as many cells as leaves. A table larger than that brackets the search no
  // tighter and misses the cache more: at level 5 instead of 6 (a 128 KiB table instead of 1 MiB,
  // 13 bytes a triangle less on the Bunny) the Bunny's 57k leaves trace rays from inside and
  // bounces, and the built-in scene's 101k rays from inside, no slower (0.98-1.06x, twentieth
  // session in docs/results.md); the Dragon's 256k were 1-6% slower, and keep level 6.
  locate_level = std::min<uint32_t>(key_level, 6);
  while (locate_level > 0 && (1ull << (3 * locate_level)) > 2ull * n) --locate_level;
  const uint64_t cells_coarse = 1ull << (3 * locate_level), shift = 3 * (key_level - locate_level);
  locate_table.assign(cells_coarse + 1, static_cast<uint32_t>(n));
  for (size_t i = n; i-- > 0;) locate_table[leaf_keys[i] >> shift] = static_cast<uint32_t>(i);
  for (uint64_t c = cells_coarse; c-- > 0;) locate_table[c] = std::min(locate_table[c], locate_table[c + 1]);

  // The triangles' box and k-DOP (empty, lo > hi, when there are none) and each leaf's slab,
  // on every core: min and max in any order give the same bounds.
  const double inv_size = 1.0 / root_size;
  LaneBounds all;
  bool inside = true;
  std::mutex merging;
  parallel_for(n, 4096, [&](size_t begin, size_t end) {
    LaneBounds part;
    const bool part_inside = derive_leaves(*this, begin, end, inv_size, part);
    const std::lock_guard<std::mutex> lock(merging);
    all.merge(part);
    inside &= part_inside;
  });
  if (!inside) return false;  // the bounds map would be made of NaN or of bounds beyond the root
  const bool none = references == 0;
  for (int a = 0; a < 3; ++a) {
    scene_lo[a] = none ? 2.0f : static_cast<float>(all.min(a) - kPad);
    scene_hi[a] = none ? -2.0f : static_cast<float>(all.max(a) + kPad);
  }
  for (int k = 0; k < kDopDirections; ++k) {
    dop_lo[k] = none ? 1e30f : static_cast<float>(all.min(3 + k) - kPad);
    dop_hi[k] = none ? 1e30f : static_cast<float>(all.max(3 + k) + kPad);
  }
  derive_bounds_map(*this);
  derive_hierarchy(*this);
  return true;
}

}  // namespace octrace
