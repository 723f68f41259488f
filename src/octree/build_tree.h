// The pointer octree the build works on before it is packed into the paper's arrays.
#pragma once
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "cpu/clones.h"
#include "octrace/large_array.h"
#include "octrace/mesh.h"

#include "triangle_box.h"

namespace octrace {

constexpr uint32_t kNoNode = 0xFFFFFFFFu;

/// Six node indices per node (BuildTree::ropes), in 2 MiB pages like the nodes.
using Ropes = LargeArray<std::array<uint32_t, 6>>;

struct BuildNode {
  uint32_t x = 0, y = 0, z = 0;  ///< integer coordinates of the cell at its level
  uint32_t level = 0;
  int64_t first_child = -1;      ///< the 8 children are contiguous, in Morton child order
  uint32_t parent = 0;           ///< the root's is itself
  std::vector<uint32_t> tris;    ///< triangles overlapping a leaf (empty for inner nodes)
  bool leaf() const { return first_child < 0; }
};

/// Padding of every cell in the overlap test, in root units (root = [0,1]^3). A triangle
/// within this distance of a cell belongs to it. This absorbs float rounding in the walk,
/// where a ray near a cell boundary may be taken to the other side of it: its error there is
/// about |origin - root| * 2^-24 in root units, below the pad for origins within about 30
/// root sizes (start_walk also moves the walk's origin to the root's surface).
constexpr double kOverlapPad = 1.0 / (1 << 18);

/// Each triangle's 3 vertices, x y z of each, in one record: a cell's triangles are read one
/// record each instead of an index and three vertices from all over the mesh.
using Corners = LargeArray<std::array<float, 9>>;

/// The corners of every triangle of `mesh`, on `threads`; throws octrace::Error naming the
/// first triangle that names a vertex the mesh does not have.
Corners triangle_corners(const Mesh& mesh, unsigned threads = 0);

class BuildTree {
 public:
  /// The triangles of triangle_corners() in the frame of the root cube (root_lo, root_size);
  /// those with `valid[i] == 0` are left out.
  BuildTree(Corners corners, Vec3 root_lo, float root_size, const std::vector<uint8_t>& valid);

  /// nodes[0] is the root. In 2 MiB pages (large_array.h): the levels fill a reserved range,
  /// and each 4 KiB page's first touch cost about 3 microseconds, 8 ms for the Dragon's level 7.
  LargeArray<BuildNode> nodes;

  /// Triangle i in the local frame (root = [0,1]^3), computed from its float corners when asked
  /// rather than kept: 72 bytes a triangle were 720 MB of a 10M-triangle build's peak.
  TriangleD local(uint32_t i) const;
  /// Triangle i's corners, x y z of each (valid until release_corners()).
  const std::array<float, 9>& corners(uint32_t i) const { return corners_[i]; }
  Vec3 root_lo() const { return root_lo_; }
  float root_size() const { return static_cast<float>(root_size_); }
  /// Appends to lists[c] the triangles of `tris` (some of `parent`'s) that overlap its child c
  /// (Morton order).
  OCTRACE_AVX2_CLONES void child_lists(const BuildNode& parent, std::span<const uint32_t> tris, std::array<std::vector<uint32_t>, 8>& lists) const;
  /// Turns leaf `node` into an inner node with 8 leaf children.
  void split(uint32_t node);
  /// Frees the triangles' corners once the tree's shape is final (no split() after it): 36 bytes
  /// a triangle that the pack's peak need not hold.
  void release_corners() { Corners().swap(corners_); }
  /// Each node's rope on each face (Havran's ropes for kd-trees, here for an octree): the node of
  /// its own level across the face, or the leaf above that cell that covers it (what descend_from
  /// finds); kNoNode on the root's boundary.
  Ropes ropes() const;
  /// The node at `level` with coordinates (x,y,z), or the leaf above it that covers it.
  uint32_t descend(uint32_t level, uint32_t x, uint32_t y, uint32_t z) const { return descend_from(0, level, x, y, z); }
  /// The same, found from node `near` (a face neighbor's cell: the search climbs only to the
  /// first ancestor that holds the cell, usually one or two levels, and descends from there,
  /// instead of from the root through the whole tree, one cache miss a level: at 10^7
  /// triangles the links took 4.4 s that way).
  uint32_t descend_from(uint32_t near, uint32_t level, uint32_t x, uint32_t y, uint32_t z) const;

 private:
  /// Triangle coordinate v on axis a in the local frame, minus `center`, rounded as local() and
  /// child_lists round it.
  double local_offset(int a, float v, double center) const;
  /// The largest float v with local_offset(a, v, center) <= bound, and the smallest with >= bound.
  float last_at_most(int a, double center, double bound) const;
  float first_at_least(int a, double center, double bound) const;

  Vec3 root_lo_;
  double root_size_;
  Corners corners_;
};

/// Makes leaf `node` an inner node whose 8 children, leaves holding `lists`, are
/// nodes[first .. first + 8), already allocated.
void attach_children(BuildTree& tree, uint32_t node, size_t first, std::array<std::vector<uint32_t>, 8>& lists);

/// Levels above which subdivide() sorts the triangles that lie well inside one cell instead of
/// testing them level by level (subdivide.cpp): 8^5 cells of 1/32 of the root, offsets of
/// 128 KiB. Measured on the Dragon at 2 threads (subdivide, ms, 5 runs): none 208-281, 4
/// levels 203-265, 5 levels 205-248, 6 levels 216-303, 7 levels 231-282; at 1 thread none
/// 327-352, 5 levels 290-318 (median 343 -> 307); 2M built-in triangles 479 -> 407.
constexpr uint32_t kSortedLevels = 5;

/// Paper §2.2: splits nodes level by level while shallower than max_depth and holding more
/// than leaf_size triangles, in parallel over the nodes of a level; the first `sorted_levels`
/// levels by a sort for most triangles, with the same result (0: level by level throughout).
/// Stops with octrace::Error when the tree's estimated final memory would pass `budget` bytes.
void subdivide(BuildTree& tree, uint32_t max_depth, uint32_t leaf_size, unsigned threads, bool progress, uint64_t budget,
               uint32_t sorted_levels = kSortedLevels);

/// Bytes a build holds at its peak for this many triangles, references and nodes (the build
/// tree's lists and nodes, and the packed arrays), generously rounded up.
inline uint64_t estimated_build_bytes(uint64_t triangles, uint64_t references, uint64_t nodes) {
  return 40 * triangles + 48 * references + 120 * nodes;
}

/// The regularity constraint (§2.2), with a step: splits leaves until face neighbors differ by
/// at most `max_step` levels. The paper's 2:1 is a step of 1 (a face has 0, 1 or 4 neighbors);
/// octrace builds with cell::kMaxLevelStep = 2, the 4:1 balance (0, 1, 4 or 16 neighbors).
void balance(BuildTree& tree, uint32_t max_step, unsigned threads = 0);

uint64_t count_leaves(const BuildTree& tree);

}  // namespace octrace
