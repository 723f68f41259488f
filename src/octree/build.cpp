// build_octree: frame, subdivision, balance, links, arrays -- each stage timed.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <unistd.h>

#include "../cpu/clock.h"
#include "../cpu/heap.h"
#include "../cpu/parallel.h"
#include "build_tree.h"
#include "octree_access.h"
#include "octrace/error.h"
#include "octrace/octree.h"
#include "pack.h"

namespace octrace {

namespace {

constexpr uint32_t kAutomaticMapLevel = 4;
constexpr double kMinExtent = 1e-35, kMaxExtent = 1e35;  // floats hold 1.2e-38 .. 3.4e38  // leaf keys hold 21 bits per axis; cells stay exact

struct Prepared {
  Corners corners;  ///< triangle_corners(), handed to the build tree
  std::vector<uint8_t> valid;
  Vec3 root_lo{0, 0, 0};
  float root_size = 1.0f;
  uint64_t skipped = 0;
  OctreeOptions options;
};

/// The root cube (§2.2: the scene's bounding box, made a cube) and which triangles are valid.
Prepared prepare(const Mesh& mesh, const OctreeOptions& options) {
  if (mesh.triangle_count() > 0x7FFFFFFFull) throw Error(mesh.name + ": more than 2^31 triangles");
  Prepared p;
  const auto n = static_cast<uint32_t>(mesh.triangle_count());
  p.corners = triangle_corners(mesh, options.threads);  // one pass over the mesh; it checks the indices
  p.valid.assign(n, 0);
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  // On every core, each chunk with its own bounds, merged after (min and max in any order).
  std::atomic<uint64_t> skipped{0};
  std::mutex merging;
  parallel_for(n, 1 << 16, [&](size_t begin, size_t end) {
    double l[3] = {1e300, 1e300, 1e300}, h[3] = {-1e300, -1e300, -1e300};
    uint64_t left_out = 0;
    for (size_t i = begin; i < end; ++i) {
      const std::array<float, 9>& c = p.corners[i];
      // A triangle with a NaN or infinite vertex cannot be hit; it is left out of the structure
      // (and the brute force never hits it either, since every edge test fails on NaN).
      bool finite = true;
      for (float x : c) finite &= is_finite_f(x);
      if (!finite) {
        ++left_out;
        continue;
      }
      p.valid[i] = 1;
      for (int k = 0; k < 9; ++k) {
        l[k % 3] = std::min(l[k % 3], static_cast<double>(c[k]));
        h[k % 3] = std::max(h[k % 3], static_cast<double>(c[k]));
      }
    }
    skipped += left_out;
    const std::lock_guard<std::mutex> hold(merging);
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], l[a]), hi[a] = std::max(hi[a], h[a]);
  }, options.threads);
  p.skipped = skipped.load();
  if (p.skipped == n) {  // empty scene: a unit root with no triangles; every ray misses
    for (int a = 0; a < 3; ++a) lo[a] = hi[a] = 0.0;
  }
  double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  const double center[3] = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
  if (!(extent > 0.0)) extent = std::max(1.0, std::fabs(center[0]) + std::fabs(center[1]) + std::fabs(center[2]));
  // Near the denormal range floats lose bits, and the walk's rounding outgrows the cells' pad.
  if (extent < kMinExtent)
    throw Error(mesh.name + ": the triangles span only " + std::to_string(extent) + " units, below the float precision the octree needs (" +
                std::to_string(kMinExtent) + "): scale the mesh up");
  if (extent > kMaxExtent)
    throw Error(mesh.name + ": the triangles span " + std::to_string(extent) + " units, too close to the float range (max " +
                std::to_string(kMaxExtent) + "): scale the mesh down");
  // A margin of 2^-6 keeps every triangle strictly inside the root (no hit on its boundary,
  // where a ray could be rounded out of the structure).
  p.root_size = static_cast<float>(extent * (1.0 + 1.0 / 64));
  for (int a = 0; a < 3; ++a) p.root_lo[a] = static_cast<float>(center[a] - 0.5 * p.root_size);

  p.options = options;
  const double tris = std::max<double>(1.0, static_cast<double>(n - p.skipped));
  if (p.options.leaf_size == 0) p.options.leaf_size = automatic_leaf_size(tris);
  if (p.options.max_depth == 0)
    p.options.max_depth = static_cast<uint32_t>(std::clamp(1.0 + std::ceil(0.5 * std::log2(tris)), 4.0, 16.0));
  if (p.options.max_depth > kMaxDepthLimit)
    throw Error("--max-depth " + std::to_string(p.options.max_depth) + " is above the limit of " + std::to_string(kMaxDepthLimit));
  // The cube map (§4.1) starts a ray from outside where it enters the root, but the walk starts
  // such a ray on the triangles' padded box instead (the bounds map, bounds_map.cpp), which lies
  // 2^-7 of the root inside every root face: no valid ray reaches the cube map (0 of 840,885
  // rays from outside on the Bunny, docs/results.md). So it is kept coarse by default, 2^4
  // texels a side (6 KiB instead of 0.4-6 MiB), and as fine as asked with --map-level.
  if (p.options.map_level == 0) p.options.map_level = kAutomaticMapLevel;
  if (p.options.max_memory == 0) p.options.max_memory = default_memory_budget();
  if (estimated_build_bytes(n, n, 1) > p.options.max_memory)
    throw Error(mesh.name + ": " + std::to_string(n) + " triangles need more than " + std::to_string(p.options.max_memory >> 20) +
                " MiB (--max-memory) to build");
  if (p.options.map_level > kMaxMapLevel)
    throw Error("--map-level " + std::to_string(p.options.map_level) + " is above the limit of " + std::to_string(kMaxMapLevel) + " (600 MiB)");
  return p;
}

}  // namespace

Octree build_octree(const Mesh& mesh, const OctreeOptions& options) {
  // Freed pages first handed back, so that the build's own peak counts every page it touches
  // and none that an earlier stage (reading or making the mesh) freed but left resident.
  return_freed_memory();
  const uint64_t resident_start = resident_bytes(), peak_start = peak_resident_bytes();  // before prepare's corners
  Prepared p = prepare(mesh, options);
  Octree built;
  OctreeData& out = OctreeAccess::data(built);
  out.root_lo = p.root_lo;
  out.root_size = p.root_size;
  out.source_triangles = static_cast<uint32_t>(mesh.triangle_count());
  out.geometry_first.assign(mesh.geometry_first.begin(), mesh.geometry_first.end());
  out.faces.assign(mesh.faces.begin(), mesh.faces.end());
  out.stats.skipped_triangles = p.skipped;
  out.stats.max_depth = p.options.max_depth;
  out.stats.leaf_size = p.options.leaf_size;

  // One line a stage on stderr with `progress`, whether or not it is a terminal: a 10M-triangle
  // build takes half a minute.
  auto report = [&](const char* line, auto... values) {
    if (p.options.progress) std::fprintf(stderr, line, values...);
  };
  const double mb = 1.0 / (1 << 20);
  out.stats.peak_start = peak_start;
  out.stats.resident_start = resident_start;
  auto t0 = Clock::now();
  BuildTree tree(std::move(p.corners), p.root_lo, p.root_size, p.valid);
  subdivide(tree, p.options.max_depth, p.options.leaf_size, p.options.threads, p.options.progress, p.options.max_memory);
  out.stats.subdivide_ms = ms_since(t0);
  out.stats.leaves_unbalanced = count_leaves(tree);
  out.stats.peak_subdivide = peak_resident_bytes();
  report("  subdivide: %llu leaves in %.1f s (peak memory %.0f MiB)\n", static_cast<unsigned long long>(out.stats.leaves_unbalanced),
         out.stats.subdivide_ms / 1e3, out.stats.peak_subdivide * mb);

  t0 = Clock::now();
  balance(tree, cell::kMaxLevelStep, p.options.threads);
  tree.release_corners();
  return_freed_memory();  // the corners' 36 bytes a triangle, freed on the heap where large frees raised glibc's mmap threshold
  out.stats.balance_ms = ms_since(t0);
  out.stats.peak_balance = peak_resident_bytes();
  report("  balance: %llu -> %llu leaves in %.1f s (peak memory %.0f MiB)\n", static_cast<unsigned long long>(out.stats.leaves_unbalanced),
         static_cast<unsigned long long>(count_leaves(tree)), out.stats.balance_ms / 1e3, out.stats.peak_balance * mb);

  link_and_pack(tree, mesh, p.options.map_level, p.options.threads, out, &out.stats.link_ms, &out.stats.pack_ms);
  out.stats.peak_pack = peak_resident_bytes();
  report("  link %.1f s, pack %.1f s (peak memory %.0f MiB)\n", out.stats.link_ms / 1e3, out.stats.pack_ms / 1e3, out.stats.peak_pack * mb);
  return built;
}

namespace {
/// Leaves after build_octree's subdivision, balanced with `max_step` levels (0: not at all).
uint64_t count_subdivided_leaves(const Mesh& mesh, const OctreeOptions& options, uint32_t max_step) {
  Prepared p = prepare(mesh, options);
  BuildTree tree(std::move(p.corners), p.root_lo, p.root_size, p.valid);
  subdivide(tree, p.options.max_depth, p.options.leaf_size, p.options.threads, p.options.progress, p.options.max_memory);
  if (max_step) balance(tree, max_step, p.options.threads);
  return count_leaves(tree);
}
}  // namespace

uint64_t count_unbalanced_leaves(const Mesh& mesh, const OctreeOptions& options) { return count_subdivided_leaves(mesh, options, 0); }

uint64_t count_leaves_2to1(const Mesh& mesh, const OctreeOptions& options) { return count_subdivided_leaves(mesh, options, 1); }

namespace {
/// A field of Linux's /proc/self/status given in kB (`format`: "VmHWM: %llu kB"), in bytes; 0
/// where there is none.
uint64_t status_bytes(const char* format) {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return 0;
  char line[256];
  unsigned long long kib = 0;
  while (std::fgets(line, sizeof line, f))
    if (std::sscanf(line, format, &kib) == 1) break;
  std::fclose(f);
  return static_cast<uint64_t>(kib) << 10;
}
}  // namespace

uint64_t peak_resident_bytes() { return status_bytes("VmHWM: %llu kB"); }

uint64_t resident_bytes() { return status_bytes("VmRSS: %llu kB"); }

bool reset_peak_resident_bytes() {
  return_freed_memory();  // else the build would reuse freed pages still resident, unseen by its peak
  std::FILE* f = std::fopen("/proc/self/clear_refs", "w");
  if (!f) return false;
  const bool written = std::fputs("5", f) >= 0;
  return std::fclose(f) == 0 && written;
}

uint64_t default_memory_budget() {
  // OCTRACE_MAX_MEMORY_MIB overrides it for every command (and lets tests shrink it).
  if (const char* env = std::getenv("OCTRACE_MAX_MEMORY_MIB")) {
    char* end = nullptr;
    const double mib = std::strtod(env, &end);
    if (end != env && mib > 0.0) return static_cast<uint64_t>(mib * (1 << 20));
  }
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  const uint64_t physical = pages > 0 && page > 0 ? static_cast<uint64_t>(pages) * static_cast<uint64_t>(page) : (8ull << 30);
  return physical / 4 * 3;
}

OctreeView Octree::view() const {
  const OctreeData& o = d_;
  OctreeView v;
  v.cells = o.cells.data();
  v.triangles = o.triangles.data();
  v.cube_map = o.cube_map.data();
  v.leaf_keys = o.leaf_keys.data();
  v.leaf_cells = o.leaf_cells.data();
  v.locate_table = o.locate_table.data();
  v.locate_level = o.locate_level;
  v.bounds_map = o.bounds_map.data();
  v.nodes = o.hierarchy.data();
  v.root_ref = o.hierarchy_root;
  for (int f = 0; f < 6; ++f) v.bounds_faces[f] = o.bounds_faces[f];
  v.bounds_res = o.bounds_map.empty() ? 0u : 1u << o.bounds_level;
  v.leaf_count = leaf_count();
  for (int a = 0; a < 3; ++a) {
    v.scene_lo[a] = o.scene_lo[a];
    v.scene_hi[a] = o.scene_hi[a];
  }
  for (int k = 0; k < kDopDirections; ++k) {
    v.dop_lo[k] = o.dop_lo[k];
    v.dop_hi[k] = o.dop_hi[k];
  }
  v.map_res = 1u << o.map_level;
  v.key_level = o.key_level;
  v.root_lo = o.root_lo;
  v.root_size = o.root_size;
  return v;
}

}  // namespace octrace
