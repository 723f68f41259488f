// build_octree: frame, subdivision, balance, links, arrays -- each stage timed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <unistd.h>

#include "../cpu/clock.h"
#include "../cpu/parallel.h"
#include "bounds_map.h"
#include "build_tree.h"
#include "octrace/error.h"
#include "octrace/octree.h"
#include "pack.h"

namespace octrace {

namespace {

constexpr double kMinExtent = 1e-35, kMaxExtent = 1e35;  // floats hold 1.2e-38 .. 3.4e38  // leaf keys hold 21 bits per axis; cells stay exact

struct Prepared {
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
  p.valid.assign(n, 0);
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (uint32_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k)
      if (mesh.indices[3 * i + k] >= mesh.vertex_count())
        throw Error(mesh.name + ": triangle " + std::to_string(i) + " uses vertex " + std::to_string(mesh.indices[3 * i + k]) +
                    " of " + std::to_string(mesh.vertex_count()));
    const Triangle t = mesh.triangle(i);
    // A triangle with a NaN or infinite vertex cannot be hit; it is left out of the structure
    // (and the brute force never hits it either, since every edge test fails on NaN).
    if (!is_finite(t.v0) || !is_finite(t.v1) || !is_finite(t.v2)) {
      ++p.skipped;
      continue;
    }
    p.valid[i] = 1;
    for (const Vec3& v : {t.v0, t.v1, t.v2})
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], static_cast<double>(v[a]));
        hi[a] = std::max(hi[a], static_cast<double>(v[a]));
      }
  }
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
  if (p.options.map_level == 0) p.options.map_level = 9;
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
  Prepared p = prepare(mesh, options);
  Octree out;
  out.root_lo = p.root_lo;
  out.root_size = p.root_size;
  out.source_triangles = static_cast<uint32_t>(mesh.triangle_count());
  out.stats.skipped_triangles = p.skipped;
  out.stats.max_depth = p.options.max_depth;
  out.stats.leaf_size = p.options.leaf_size;

  // One line a stage on stderr with `progress`, whether or not it is a terminal: a 10M-triangle
  // build takes half a minute.
  auto report = [&](const char* line, auto... values) {
    if (p.options.progress) std::fprintf(stderr, line, values...);
  };
  const double mb = 1.0 / (1 << 20);
  out.stats.peak_start = peak_resident_bytes();
  auto t0 = Clock::now();
  BuildTree tree(mesh, p.root_lo, p.root_size, p.valid);
  subdivide(tree, p.options.max_depth, p.options.leaf_size, p.options.threads, p.options.progress, p.options.max_memory);
  out.stats.subdivide_ms = ms_since(t0);
  out.stats.leaves_unbalanced = count_leaves(tree);
  out.stats.peak_subdivide = peak_resident_bytes();
  report("  subdivide: %llu leaves in %.1f s (peak memory %.0f MiB)\n", static_cast<unsigned long long>(out.stats.leaves_unbalanced),
         out.stats.subdivide_ms / 1e3, out.stats.peak_subdivide * mb);

  t0 = Clock::now();
  balance(tree, cell::kMaxLevelStep);
  out.stats.balance_ms = ms_since(t0);
  out.stats.peak_balance = peak_resident_bytes();
  report("  balance: %llu -> %llu leaves in %.1f s (peak memory %.0f MiB)\n", static_cast<unsigned long long>(out.stats.leaves_unbalanced),
         static_cast<unsigned long long>(count_leaves(tree)), out.stats.balance_ms / 1e3, out.stats.peak_balance * mb);

  link_and_pack(tree, mesh, p.options.map_level, p.options.threads, out, &out.stats.link_ms, &out.stats.pack_ms);
  out.stats.peak_pack = peak_resident_bytes();
  report("  link %.1f s, pack %.1f s (peak memory %.0f MiB)\n", out.stats.link_ms / 1e3, out.stats.pack_ms / 1e3, out.stats.peak_pack * mb);
  return out;
}

namespace {
/// Leaves after build_octree's subdivision, balanced with `max_step` levels (0: not at all).
uint64_t count_subdivided_leaves(const Mesh& mesh, const OctreeOptions& options, uint32_t max_step) {
  Prepared p = prepare(mesh, options);
  BuildTree tree(mesh, p.root_lo, p.root_size, p.valid);
  subdivide(tree, p.options.max_depth, p.options.leaf_size, p.options.threads, p.options.progress, p.options.max_memory);
  if (max_step) balance(tree, max_step);
  return count_leaves(tree);
}
}  // namespace

uint64_t count_unbalanced_leaves(const Mesh& mesh, const OctreeOptions& options) { return count_subdivided_leaves(mesh, options, 0); }

uint64_t count_leaves_2to1(const Mesh& mesh, const OctreeOptions& options) { return count_subdivided_leaves(mesh, options, 1); }

uint64_t peak_resident_bytes() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return 0;
  char line[256];
  unsigned long long kib = 0;
  while (std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "VmHWM: %llu kB", &kib) == 1) break;
  std::fclose(f);
  return static_cast<uint64_t>(kib) << 10;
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

namespace {

/// The slab of a leaf's triangles (LeafSlab): n is their area-weighted mean normal, and the
/// bounds are padded by 2^-16 of the root, like the scene bounds, beyond the walk's rounding
/// (leaf_misses_slab). Computed in double, rounded outwards.
LeafSlab slab_of(const TriangleRun& run, Vec3 root_lo, float root_size) {
  const LeafSlab none = {{0.0f, 0.0f, 0.0f}, -kInf, kInf};
  const double inv_size = 1.0 / root_size;
  auto local = [&](uint32_t i, int vertex, double p[3]) {
    for (int a = 0; a < 3; ++a) p[a] = local_coordinate(run, 3 * vertex + a, i, root_lo, inv_size);
  };
  double sum[3] = {0, 0, 0};
  for (uint32_t i = 0; i < run.n; ++i) {
    double v[3][3];
    for (int k = 0; k < 3; ++k) local(i, k, v[k]);
    const double e[2][3] = {{v[1][0] - v[0][0], v[1][1] - v[0][1], v[1][2] - v[0][2]}, {v[2][0] - v[0][0], v[2][1] - v[0][1], v[2][2] - v[0][2]}};
    sum[0] += e[0][1] * e[1][2] - e[0][2] * e[1][1];
    sum[1] += e[0][2] * e[1][0] - e[0][0] * e[1][2];
    sum[2] += e[0][0] * e[1][1] - e[0][1] * e[1][0];
  }
  const double length = std::sqrt(sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]);
  if (!(length > 0.0) || !std::isfinite(length)) return none;  // no triangles, or their normals cancel
  LeafSlab slab;
  for (int a = 0; a < 3; ++a) slab.n[a] = static_cast<float>(sum[a] / length);
  double lo = kInf, hi = -kInf;
  for (uint32_t i = 0; i < run.n; ++i)
    for (int k = 0; k < 3; ++k) {
      double p[3];
      local(i, k, p);
      const double d = slab.n[0] * p[0] + slab.n[1] * p[1] + slab.n[2] * p[2];
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  constexpr double kPad = 1.0 / (1 << 16);
  slab.lo = std::nextafter(static_cast<float>(lo - kPad), -kInf);  // one float step below: rounded outwards
  slab.hi = std::nextafter(static_cast<float>(hi + kPad), kInf);
  return slab;
}

}  // namespace

OctreeView Octree::view() const {
  OctreeView v;
  v.cells = cells.data();
  v.tri_coords = tri_coords.data();
  v.tri_prims = tri_prims.data();
  v.boxes = boxes.data();
  v.cube_map = cube_map.data();
  v.leaf_keys = leaf_keys.data();
  v.leaf_cells = leaf_cells.data();
  v.locate_table = locate_table.data();
  v.locate_level = locate_level;
  v.slabs = leaf_slabs.data();
  v.bounds_map = bounds_map.data();
  for (int f = 0; f < 6; ++f) v.bounds_faces[f] = bounds_faces[f];
  v.bounds_res = bounds_map.empty() ? 0u : 1u << bounds_level;
  v.leaf_count = leaf_count();
  for (int a = 0; a < 3; ++a) {
    v.scene_lo[a] = scene_lo[a];
    v.scene_hi[a] = scene_hi[a];
  }
  for (int k = 0; k < kDopDirections; ++k) {
    v.dop_lo[k] = dop_lo[k];
    v.dop_hi[k] = dop_hi[k];
  }
  v.map_res = 1u << map_level;
  v.key_level = key_level;
  v.root_lo = root_lo;
  v.root_size = root_size;
  return v;
}

void Octree::derive_arrays() {
  const size_t n = boxes.size();
  leaf_keys.resize(n);
  leaf_cells.resize(n);
  const float res = static_cast<float>(1u << key_level);
  size_t address = 0;
  for (size_t i = 0; i < n; ++i) {
    const LeafBox& b = boxes[i];
    leaf_keys[i] = morton3(static_cast<uint32_t>(b.lo[0] * res), static_cast<uint32_t>(b.lo[1] * res), static_cast<uint32_t>(b.lo[2] * res));
    leaf_cells[i] = static_cast<uint32_t>(address);
    address += cell::kHeaderWords + cell::total_neighbors(cells[address + cell::kNeighborCounts]);
  }
  // The coarse grid of the locator: 8^6 cells (1 MiB) at most, one entry more as a sentinel.
  locate_level = std::min<uint32_t>(key_level, 6);
  const uint64_t cells_coarse = 1ull << (3 * locate_level), shift = 3 * (key_level - locate_level);
  locate_table.assign(cells_coarse + 1, static_cast<uint32_t>(n));
  for (size_t i = n; i-- > 0;) locate_table[leaf_keys[i] >> shift] = static_cast<uint32_t>(i);
  for (uint64_t c = cells_coarse; c-- > 0;) locate_table[c] = std::min(locate_table[c], locate_table[c + 1]);
  // Bounds of the triangles in the local frame, padded like the cells (build_tree.h), and
  // empty (lo > hi) when there are none; the box and the k-DOP's slabs, gathered over the
  // leaves on every core (min and max in any order give the same bounds).
  struct Bounds {
    double lo[3 + kDopDirections], hi[3 + kDopDirections];  ///< the box's axes, then the k-DOP's directions
    Bounds() { std::fill(lo, lo + 3 + kDopDirections, 1e300), std::fill(hi, hi + 3 + kDopDirections, -1e300); }
    void add(const double* x) {
      for (int k = 0; k < 3 + kDopDirections; ++k) lo[k] = std::min(lo[k], x[k]), hi[k] = std::max(hi[k], x[k]);
    }
    void merge(const Bounds& b) {
      for (int k = 0; k < 3 + kDopDirections; ++k) lo[k] = std::min(lo[k], b.lo[k]), hi[k] = std::max(hi[k], b.hi[k]);
    }
  };
  const double inv_size = 1.0 / root_size;
  Bounds all;
  std::mutex merging;
  parallel_for(n, 4096, [&](size_t begin, size_t end) {
    Bounds part;
    for (size_t leaf = begin; leaf < end; ++leaf) {
      const uint32_t address = leaf_cells[leaf];
      const TriangleRun run = triangle_run(tri_coords.data(), tri_prims.data(), cells[address + cell::kTriOffset], cells[address + cell::kTriCount]);
      for (uint32_t i = 0; i < run.n; ++i)
        for (int vertex = 0; vertex < 3; ++vertex) {
          double x[3 + kDopDirections];
          for (int a = 0; a < 3; ++a) x[a] = local_coordinate(run, 3 * vertex + a, i, root_lo, inv_size);
          dop_dots(x, x + 3);
          part.add(x);
        }
    }
    const std::lock_guard<std::mutex> lock(merging);
    all.merge(part);
  });
  constexpr double kPad = 1.0 / (1 << 16);
  for (int a = 0; a < 3; ++a) {
    scene_lo[a] = tri_prims.empty() ? 2.0f : static_cast<float>(all.lo[a] - kPad);
    scene_hi[a] = tri_prims.empty() ? -2.0f : static_cast<float>(all.hi[a] + kPad);
  }
  for (int k = 0; k < kDopDirections; ++k) {
    dop_lo[k] = tri_prims.empty() ? 1e30f : static_cast<float>(all.lo[3 + k] - kPad);
    dop_hi[k] = tri_prims.empty() ? 1e30f : static_cast<float>(all.hi[3 + k] + kPad);
  }
  leaf_slabs.resize(n);
  parallel_for(n, 4096, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const TriangleRun run = triangle_run(tri_coords.data(), tri_prims.data(), cells[leaf_cells[i] + cell::kTriOffset],
                                           cells[leaf_cells[i] + cell::kTriCount]);
      leaf_slabs[i] = slab_of(run, root_lo, root_size);
    }
  });
  derive_bounds_map(*this);
}

}  // namespace octrace
