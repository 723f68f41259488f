// The octree as the walk sees it: plain pointers to the paper's four arrays (§3) plus arrays
// derived from them at build or load time: the locator for rays that start inside the root,
// the bounds map and the hierarchy. The leaves' slabs are derived too, into their records.
#pragma once
#include <cstdint>

#include "config.h"
#include "triangle.h"
#include "triangle_run.h"
#include "vec.h"

namespace octrace {

OCTRACE_ISA_BEGIN
/// Words of a leaf record in `cells` (paper eq. 3, with the box and slab): tCount | tOffset | i |
/// nCount | box code (2 words) | N... | slab (5 words, where tCount > 0). nCount packs the
/// neighbor count of face f in bits [4f, 4f+4): 0, 1, 4, or kSixteen for sixteen, and the leaf's
/// level in bits [24, 29); the neighbor addresses follow face by face, four in quadrant order,
/// sixteen in quadrant order within quadrant order (tables.h). The box and slab are in the
/// record, where the paper has a box array by `i`, so that a leaf step reads one record instead
/// of the record and then, one cache miss later, the arrays (docs/design.md, "The leaf record's
/// box").
namespace cell {
constexpr uint32_t kTriCount = 0, kTriOffset = 1, kLeafIndex = 2, kNeighborCounts = 3, kBoxCode = 4;
constexpr uint32_t kHeaderWords = 6;
constexpr uint32_t kLevelShift = 24, kLevelBits = 5;  ///< the leaf's level in nCount (levels 0 to 20)
constexpr uint32_t kLevelMask = (1u << kLevelBits) - 1u;
constexpr uint32_t kCodeHighBits = 28;  ///< the second box word's bits in use: y's high 8, z's 20
constexpr uint32_t kCoordinateMask = (1u << 20) - 1u;  ///< a cell coordinate: below 2^20 at levels up to 20
/// Leaves across a face differ by at most this many levels: the paper's 2:1 balance (§2.2)
/// has one, octrace has two (4:1), so that the walk crosses fewer of the small empty leaves
/// that grade down to the surface (docs/results.md). A face then has 0, 1, 4 or 16 neighbors.
constexpr uint32_t kMaxLevelStep = 2;

constexpr uint32_t kSixteen = 0xF;  ///< the nibble of a face with 16 neighbors
// For one lane (U = uint32_t) or many (the lane walk, src/cpu/lane_types.h).
template <class U, class Face>
OCTRACE_HD inline U neighbor_count(U counts, Face face) {
  const U n = (counts >> (face * 4)) & U(0xFu);
  return n + masked(n == U(kSixteen), U(1u));
}
/// Sum of the counts of the faces before `face`: where that face's addresses start.
/// Branch-free nibble sum (byte sums of nibbles cannot overflow), plus one for each kSixteen.
template <class U, class Face>
OCTRACE_HD inline U neighbor_offset(U counts, Face face) {
  U below = counts & ((U(1u) << (face * 4)) - U(1u));
  U sixteens = below & (below >> 1);  // bit 4f: all four bits of face f's nibble set
  sixteens = sixteens & (sixteens >> 2) & U(0x111111u);
  below = (below & U(0x0F0F0Fu)) + ((below >> 4) & U(0x0F0F0Fu));
  return (((below * U(0x010101u)) >> 16) & U(0xFFu)) + (((sixteens * U(0x111111u)) >> 20) & U(0xFu));
}
OCTRACE_HD inline uint32_t total_neighbors(uint32_t counts) { return neighbor_offset(counts, 6); }
/// A leaf with triangles ends its record with their slab (LeafSlab: n, lo, hi as float words),
/// derived at build and at load like the other derived arrays, and read with the record.
constexpr uint32_t kSlabWords = 5;
/// Where the slab starts in a record: after the neighbors.
template <class U>
OCTRACE_HD inline U slab_offset(U counts) {
  return U(kHeaderWords) + neighbor_offset(counts, 6);
}
/// The words of a record with these counts and this many triangles.
OCTRACE_HD inline uint32_t record_words(uint32_t tri_count, uint32_t counts) {
  return kHeaderWords + total_neighbors(counts) + (tri_count ? kSlabWords : 0u);
}
}  // namespace cell
OCTRACE_ISA_END

/// Axis-aligned box of a leaf in the local frame, where the root is [0,1]^3: corners and
/// sizes are dyadic (k / 2^level) and so exact in float.
struct LeafBox {
  float lo[3];
  float size;
};
static_assert(sizeof(LeafBox) == 16, "serialized box record");

OCTRACE_ISA_BEGIN
namespace cell {
/// The box code of the leaf at (x, y, z) of its level (each below 2^20): x in bits [0, 20) of
/// the first word, y's low 12 bits above it, y's high 8 bits in bits [0, 8) of the second and z
/// in bits [8, 28).
inline void encode_box(uint32_t x, uint32_t y, uint32_t z, uint32_t code[2]) {
  code[0] = x | (y << 20);
  code[1] = (y >> 12) | (z << 8);
}
/// The leaf's integer coordinates at its level, from its box code.
template <class U>
OCTRACE_HD inline void box_coordinates(U code0, U code1, U q[3]) {
  q[0] = code0 & U(kCoordinateMask);
  q[1] = (code0 >> 20) | ((code1 & U(0xFFu)) << 12);
  q[2] = (code1 >> 8) & U(kCoordinateMask);
}
/// The leaf's level, from its nCount word.
template <class U>
OCTRACE_HD inline U level_of(U counts) {
  return (counts >> kLevelShift) & U(kLevelMask);
}
/// The leaf's box (LeafBox) from its record's words, for one lane (F = float, U = uint32_t) or
/// many (src/cpu/lane_types.h): size 2^-level made from its exponent bits, lo = coordinate x
/// size, both exact in float (the cell the subdivision made, exactly).
template <class F, class U>
OCTRACE_HD inline void decode_box(U code0, U code1, U counts, F lo[3], F& size) {
  size = bits_to_float((U(127u) - level_of(counts)) << 23);
  U q[3];
  box_coordinates(code0, code1, q);
  for (int a = 0; a < 3; ++a) lo[a] = to_float(q[a]) * size;
}
}  // namespace cell

/// A leaf's box, from its record (cell::decode_box), read-only on the device.
OCTRACE_HD inline LeafBox record_box(const uint32_t* rec) {
  LeafBox b;
  cell::decode_box(read_only(rec + cell::kBoxCode), read_only(rec + cell::kBoxCode + 1), read_only(rec + cell::kNeighborCounts), b.lo, b.size);
  return b;
}

OCTRACE_ISA_END

/// The slab that holds a leaf's triangles, in the local frame: every vertex of every triangle
/// the leaf references has lo <= n . p <= hi (n of unit length, the bounds padded for the
/// walk's rounding; leaf_misses_slab in traverse_octree.h). A ray whose stretch through the
/// leaf stays on one side of the slab can hit none of them there. The last words of the record
/// of a leaf with triangles (cell::kSlabWords), derived at build and again at load (a file's
/// are not trusted); n = 0 and infinite bounds where the triangles' normals cancel.
struct LeafSlab {
  float n[3];
  float lo, hi;
};
static_assert(sizeof(LeafSlab) == 4 * cell::kSlabWords, "a slab is its record's last words");
/// No slab: a leaf without triangles, or whose triangles' normals cancel (no ray misses it).
constexpr LeafSlab kNoSlab = {{0.0f, 0.0f, 0.0f}, -kInf, kInf};

OCTRACE_ISA_BEGIN
/// The slab of a leaf with triangles, from its record (cell::kSlabWords).
OCTRACE_HD inline LeafSlab record_slab(const uint32_t* rec) {
  const uint32_t* w = rec + cell::slab_offset(read_only(rec + cell::kNeighborCounts));
  return {{bits_to_float(read_only(w)), bits_to_float(read_only(w + 1)), bits_to_float(read_only(w + 2))}, bits_to_float(read_only(w + 3)),
          bits_to_float(read_only(w + 4))};
}
OCTRACE_ISA_END

constexpr uint32_t kNoCell = 0xFFFFFFFFu;

/// One inner cell of the octree's implicit hierarchy (the cubes the subdivision split, §2.1),
/// derived from the leaves' Morton keys for rays that descend it together (src/cpu/tile_descent.h).
/// child[c] is the cube's octant c (bit a of c set: the high half on axis a): kNoCell where no
/// triangle lies below, kLeafRef | address for a leaf with triangles (its record in `cells`),
/// else the index of another inner cell.
struct HierarchyNode {
  uint32_t child[8];
};
constexpr uint32_t kLeafRef = 0x80000000u;

/// The triangles' bounding k-DOP beyond their box (Kay & Kajiya 1986): ten more slab directions,
/// the cube's six face diagonals and four body diagonals, with components -1, 0 and 1 so that
/// n . p is a few additions. In one frame of the Bunny, 23% of the rays that cross the box
/// pass beside the mesh inside it and miss these slabs (docs/results.md).
constexpr int kDopDirections = 10;

OCTRACE_ISA_BEGIN
/// n_k . p for the ten directions (1,1,0) (1,-1,0) (1,0,1) (1,0,-1) (0,1,1) (0,1,-1) (1,1,1)
/// (1,1,-1) (1,-1,1) (-1,1,1), in this order of operations: in float for the walk (one lane or
/// many), in double for the derived bounds.
template <class T>
OCTRACE_HD inline void dop_dots(const T p[3], T out[kDopDirections]) {
  out[0] = p[0] + p[1];
  out[1] = p[0] - p[1];
  out[2] = p[0] + p[2];
  out[3] = p[0] - p[2];
  out[4] = p[1] + p[2];
  out[5] = p[1] - p[2];
  out[6] = out[0] + p[2];
  out[7] = out[0] - p[2];
  out[8] = out[1] + p[2];
  out[9] = out[4] - p[0];
}
OCTRACE_ISA_END

/// One face of the scene-bounds map (OctreeView::bounds_map): the texels of a grid of
/// 2^bounds_level per root side that meet the face, row by row along c, starting from texel
/// (lo[0], lo[1]) of the grid along the face's axes b = a+1 and c = a+2 (mod 3).
struct BoundsFace {
  uint32_t first;  ///< index of its first texel in bounds_map
  uint32_t lo[2];  ///< grid coordinates of its first texel along b and c
  uint32_t n[2];   ///< texels along b and c
};
static_assert(sizeof(BoundsFace) == 20, "five words, gathered by the lanes");

struct OctreeView {
  // Paper §3, its arrays (its box array is in the records: cell::kBoxCode).
  const uint32_t* cells = nullptr;  ///< leaf records, addressed by word offset
  const uint32_t* triangles = nullptr;  ///< each leaf's triangle block (triangle_run.h)
  const uint32_t* cube_map = nullptr;  ///< 6 faces x map_res^2 cell addresses, or kNoCell
  // Derived: leaves in Morton order, for locating the leaf of a point inside the root.
  const uint64_t* leaf_keys = nullptr;    ///< Morton key at `key_level` of each leaf's low corner
  const uint32_t* leaf_cells = nullptr;   ///< address in `cells` of each leaf's record
  /// Derived: for each cell of a coarse 8^locate_level grid (Morton order), the index of the
  /// first leaf whose key is not below the cell's; it narrows the binary search to one cell.
  const uint32_t* locate_table = nullptr;
  uint32_t locate_level = 0;
  /// Derived: §4.1's cube map again, on the six faces of the scene's bounds, where the walk of a
  /// ray that meets them after the root's face begins. A texel holds the leaf whose box holds
  /// the whole texel on the face's plane, or kNoCell where leaves finer than the grid share it
  /// (then the leaf is searched as for a ray from inside). Face 2a + side as for cells.
  const uint32_t* bounds_map = nullptr;
  BoundsFace bounds_faces[6] = {};
  uint32_t bounds_res = 0;  ///< 2^bounds_level; 0 when there is no map (no triangles)
  /// Derived: the triangles' bounds in the local frame, padded: rays that miss them miss
  /// everything, and the walk can stop where it leaves them.
  float scene_lo[3] = {0, 0, 0}, scene_hi[3] = {1, 1, 1};
  /// Derived: the k-DOP's slabs in the local frame, padded like the bounds (both 1e30, which
  /// no ray reaches, when there are no triangles).
  float dop_lo[kDopDirections] = {}, dop_hi[kDopDirections] = {};
  /// Derived: the inner cells, and the root's reference (as a child's: kNoCell, a leaf or node 0).
  const HierarchyNode* nodes = nullptr;
  uint32_t root_ref = kNoCell;
  uint32_t leaf_count = 0;
  uint32_t map_res = 0;    ///< cube map cells per side of a root face (2^map_level)
  uint32_t key_level = 0;  ///< the deepest leaf level: resolution of `leaf_keys`
  // Local frame: p_local = (p_world - root_lo) / root_size.
  Vec3 root_lo{0, 0, 0};
  float root_size = 1.0f;

  /// The triangles of the leaf whose record is `rec`.
  OCTRACE_HD_INLINE TriangleRun leaf_triangles(const uint32_t* rec) const {
    return triangle_run(triangles, read_only(rec + cell::kTriOffset), read_only(rec + cell::kTriCount));
  }
};

OCTRACE_ISA_BEGIN
/// Interleaves the low 21 bits of x, y and z (x in bit 0): the Morton order of the leaves.
OCTRACE_HD inline uint64_t morton3(uint32_t x, uint32_t y, uint32_t z) {
  auto spread = [](uint64_t v) {
    v &= 0x1FFFFFu;
    v = (v | v << 32) & 0x1F00000000FFFFull;
    v = (v | v << 16) & 0x1F0000FF0000FFull;
    v = (v | v << 8) & 0x100F00F00F00F00Full;
    v = (v | v << 4) & 0x10C30C30C30C30C3ull;
    v = (v | v << 2) & 0x1249249249249249ull;
    return v;
  };
  return spread(x) | spread(y) << 1 | spread(z) << 2;
}

/// The Morton key at `key_level` of the low corner of the cell (q, level), level <= key_level:
/// leaf_keys' entries.
OCTRACE_HD inline uint64_t cell_key(const uint32_t q[3], uint32_t level, uint32_t key_level) {
  const uint32_t shift = key_level - level;
  return morton3(q[0] << shift, q[1] << shift, q[2] << shift);
}
/// cell_key() of a leaf, from its record's box code.
OCTRACE_HD inline uint64_t record_key(const uint32_t* rec, uint32_t key_level) {
  uint32_t q[3];
  cell::box_coordinates(read_only(rec + cell::kBoxCode), read_only(rec + cell::kBoxCode + 1), q);
  return cell_key(q, cell::level_of(read_only(rec + cell::kNeighborCounts)), key_level);
}
OCTRACE_ISA_END

}  // namespace octrace
