// The octree of Portalez & Duguet 2016: build from a mesh (§2.2), balance (4:1, where the paper
// has 2:1) and face links,
// the four serialized arrays (§3), and its file.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "large_array.h"

#include "device/octree_view.h"
#include "mesh.h"

namespace octrace {

/// The leaf size for a mesh of this many triangles: 24, and 32 from 2^18 triangles, where the
/// structure outgrows the caches and fewer, larger leaves win (leaf 32 made the Dragon's octree
/// 42% smaller and its primary rays 25% faster than 16). Small meshes had 16 until the
/// twenty-second session: 24 halves the Bunny's bytes a triangle (151 -> 79 with the derived
/// arrays, under Embree's 85) at the same speed within 2-4% either way, rays from inside 10% faster
/// (docs/results.md).
inline uint32_t automatic_leaf_size(double triangles) { return triangles < 262144.0 ? 24 : 32; }

/// The deepest level a build may be asked for, and the finest cube map (600 MiB at 12).
constexpr uint32_t kMaxDepthLimit = 20;
constexpr uint32_t kMaxMapLevel = 12;

struct OctreeOptions {
  /// Deepest level a leaf may reach (root = 0). 0: chosen from the triangle count, about
  /// 1 + log4(triangles), which gives the paper's depths on the Stanford meshes.
  uint32_t max_depth = 0;
  /// A node holding more triangles than this is split. 0: automatic_leaf_size().
  uint32_t leaf_size = 0;
  /// Cube map resolution 2^map_level texels per root face (no finer than the finest boundary
  /// leaf). 0: automatic, 2^4: the walk starts rays from outside on the scene bounds' map
  /// instead, so the root's map is a fallback no valid ray reaches (build.cpp).
  uint32_t map_level = 0;
  uint32_t threads = 0;   ///< 0: every core
  bool progress = false;  ///< report stages on stderr as they run
  /// The build stops with octrace::Error, instead of being killed, when its estimated memory
  /// would pass this many bytes. 0: three quarters of the machine's physical memory.
  uint64_t max_memory = 0;
};

/// Milliseconds per stage and the numbers the paper's Table 1 compares.
struct BuildStats {
  double subdivide_ms = 0, balance_ms = 0, link_ms = 0, pack_ms = 0;
  uint64_t leaves_unbalanced = 0;   ///< leaves before the balance (Table 1)
  uint64_t skipped_triangles = 0;   ///< triangles with a NaN or infinite vertex: never hit
  uint32_t max_depth = 0, leaf_size = 0;  ///< the values used
  /// The process's peak resident memory (Linux VmHWM) when the build began and after each
  /// stage, in bytes: the step from one to the next is what that stage raised the peak by.
  /// 0 where unknown (an .oct file does not keep them; other systems).
  uint64_t peak_start = 0, peak_subdivide = 0, peak_balance = 0, peak_pack = 0;
  /// The process's resident memory (VmRSS) when the build began: peak_pack minus it is what the
  /// build itself held at its peak, the mesh and the process aside. peak_start can lie above it
  /// (a mesh file's read holds its buffers for a while), and hides the first stages' raise.
  uint64_t resident_start = 0;
  /// peak_pack - resident_start, what issue 13 weighs against the structure; 0 where unknown.
  uint64_t own_peak_bytes() const { return resident_start && peak_pack > resident_start ? peak_pack - resident_start : 0; }
};

/// A build's own peak (BuildStats::own_peak_bytes) over the structure it made; 0 where the peak
/// is unknown, and below 1 MiB of structure, where the resident counts' 4 KiB pages and the
/// allocator's arenas are most of the peak (a two-triangle mesh's build "peaked" at 1690x its
/// 160 bytes).
inline double build_peak_ratio(uint64_t own_peak_bytes, uint64_t structure_bytes) {
  constexpr uint64_t kSmallest = uint64_t{1} << 20;
  return structure_bytes >= kSmallest && own_peak_bytes ? static_cast<double>(own_peak_bytes) / static_cast<double>(structure_bytes) : 0.0;
}

/// The process's peak resident memory so far (VmHWM), in bytes; 0 where unknown.
uint64_t peak_resident_bytes();
/// The process's resident memory now (VmRSS), in bytes; 0 where unknown.
uint64_t resident_bytes();
/// Hands freed heap pages back to the kernel and lowers the process's recorded peak (VmHWM) to
/// its resident memory then (Linux: "5" written to /proc/self/clear_refs), so that the next build's BuildStats see that build's peak and not an
/// earlier one's; false where the system does not allow it (the peaks then stay the process's).
bool reset_peak_resident_bytes();

/// What an octree holds: the four arrays of §3 and the frame they live in, plus arrays derived
/// from them. Only the build and the loader write one (src/octree/octree_access.h); everyone
/// else reads it through Octree.
struct OctreeData {
  LargeArray<uint32_t> cells;     ///< leaf records (eq. 3), in Morton order of the leaves
  /// The paper's array 2, the triangle references in leaf order, as one block per leaf: the
  /// mesh indices and the triangles over the leaf's shared vertices (triangle_run.h).
  LargeArray<uint32_t> triangles;
  uint32_t leaf_count = 0;        ///< leaves (records in `cells`); each holds its box (cell::kBoxCode)
  LargeArray<uint32_t> cube_map;  ///< 6 x (2^map_level)^2 entry addresses
  LargeArray<uint64_t> leaf_keys;   ///< derived: Morton key of each leaf (for inside rays)
  LargeArray<uint32_t> leaf_cells;  ///< derived: record address of each leaf
  LargeArray<uint32_t> locate_table;  ///< derived: first leaf of each coarse cell, see OctreeView
  uint32_t locate_level = 0;
  LargeArray<uint32_t> bounds_map;  ///< derived: the scene bounds' cube map, see OctreeView
  LargeArray<HierarchyNode> hierarchy;  ///< derived: the inner cells over the leaves, see HierarchyNode
  uint32_t hierarchy_root = kNoCell;
  BoundsFace bounds_faces[6] = {};
  uint32_t bounds_level = 0;
  float scene_lo[3] = {0, 0, 0}, scene_hi[3] = {1, 1, 1};  ///< derived: padded bounds of the triangles, local frame
  float dop_lo[kDopDirections] = {}, dop_hi[kDopDirections] = {};  ///< derived: their k-DOP, see OctreeView
  Vec3 root_lo{0, 0, 0};
  float root_size = 1.0f;
  uint32_t map_level = 0;
  uint32_t key_level = 0;          ///< deepest leaf level
  uint32_t source_triangles = 0;   ///< triangles in the mesh it was built from
  uint64_t references = 0;         ///< derived: triangle references of all leaves (their counts' sum)
  /// The mesh's Mesh::geometry_first and Mesh::faces, kept so that a scene loaded from its file
  /// still names the geometry and the file's face of each hit (scene.h).
  LargeArray<uint32_t> geometry_first, faces;
  BuildStats stats;

  /// The build's: recomputes the derived arrays (leaf_keys, leaf_cells, the locate table, the
  /// bounds map), the slab words of the records (cell::kSlabWords) and the scene bounds and
  /// k-DOP from cells and tris.
  void derive_arrays();
  /// The loader's: the same from leaf_keys and leaf_cells already set (its checks find them as
  /// they check the records and the boxes). Returns false, and derives no bounds map, when a
  /// triangle vertex lies outside the root or is not finite (a corrupt file: the loader then
  /// looks for it to name it).
  bool derive_from_index();
};

/// A built or loaded octree, sealed: made only by build_octree() or a load (load_octree,
/// parse_octree), which validate it and derive what the walk reads beside the paper's arrays,
/// so that an Octree is always one the walk can trust. Owns its memory; `view()` is what the
/// traversal (CPU or GPU) reads. The members are OctreeData's, read only.
class Octree {
 public:
  Octree() = default;  ///< empty: no leaves, every ray misses

  const LargeArray<uint32_t>& cells() const { return d_.cells; }
  const LargeArray<uint32_t>& triangles() const { return d_.triangles; }
  /// Leaf k's box, from its record (cell::decode_box).
  LeafBox leaf_box(uint32_t k) const { return record_box(d_.cells.data() + d_.leaf_cells[k]); }
  const LargeArray<uint32_t>& cube_map() const { return d_.cube_map; }
  const LargeArray<uint64_t>& leaf_keys() const { return d_.leaf_keys; }
  const LargeArray<uint32_t>& leaf_cells() const { return d_.leaf_cells; }
  const LargeArray<uint32_t>& locate_table() const { return d_.locate_table; }
  uint32_t locate_level() const { return d_.locate_level; }
  /// Leaf k's slab: its record's (cell::kSlabWords), or none (n = 0, infinite bounds) for a leaf
  /// without triangles.
  LeafSlab leaf_slab(uint32_t k) const {
    const uint32_t* rec = d_.cells.data() + d_.leaf_cells[k];
    return rec[cell::kTriCount] ? record_slab(rec) : kNoSlab;
  }
  const LargeArray<uint32_t>& bounds_map() const { return d_.bounds_map; }
  const LargeArray<HierarchyNode>& hierarchy() const { return d_.hierarchy; }
  const auto& bounds_faces() const { return d_.bounds_faces; }
  uint32_t bounds_level() const { return d_.bounds_level; }
  const auto& scene_lo() const { return d_.scene_lo; }
  const auto& scene_hi() const { return d_.scene_hi; }
  const auto& dop_lo() const { return d_.dop_lo; }
  const auto& dop_hi() const { return d_.dop_hi; }
  Vec3 root_lo() const { return d_.root_lo; }
  float root_size() const { return d_.root_size; }
  uint32_t map_level() const { return d_.map_level; }
  uint32_t key_level() const { return d_.key_level; }
  uint32_t source_triangles() const { return d_.source_triangles; }
  const LargeArray<uint32_t>& geometry_first() const { return d_.geometry_first; }
  const LargeArray<uint32_t>& faces() const { return d_.faces; }
  const BuildStats& stats() const { return d_.stats; }

  uint32_t leaf_count() const { return d_.leaf_count; }
  size_t references() const { return d_.references; }
  OctreeView view() const;

 private:
  friend struct OctreeAccess;
  OctreeData d_;
};

Octree build_octree(const Mesh& mesh, const OctreeOptions& options = {});

/// Three quarters of the physical memory, or OCTRACE_MAX_MEMORY_MIB when set: the default
/// budget of builds and file reads.
uint64_t default_memory_budget();

/// Leaves of the octree subdivided as by build_octree but without the balance, for Table 1
/// (such a tree cannot be walked: a face may have any number of neighbors).
uint64_t count_unbalanced_leaves(const Mesh& mesh, const OctreeOptions& options = {});
/// Leaves of the same octree under the paper's 2:1 constraint instead of octrace's 4:1 (Table 1).
uint64_t count_leaves_2to1(const Mesh& mesh, const OctreeOptions& options = {});

/// `.oct` file: magic, version, sizes, a checksum of each array, then the geometry table;
/// written atomically.
void save_octree(const Octree& octree, const std::string& path);
/// The file's bytes, in memory (what a pickled scene carries).
std::string octree_file_bytes(const Octree& octree);
/// Validates every count, address, neighbor and checksum; throws octrace::Error naming the
/// file and what is wrong.
Octree load_octree(const std::string& path);
/// The same over bytes already in memory; `name` is used in messages.
Octree parse_octree(const std::string& name, const std::string& bytes);

}  // namespace octrace
