// octrace info SCENE: the structure's statistics (paper Tables 1 and 4) and build times.
#include <fmt/core.h>

#include "commands.h"
#include "common.h"
#include "octrace/statistics.h"

namespace octrace::cli {

namespace {
/// Which kernels a trace here runs, and what else OCTRACE_ISA may pick.
void print_cpu_kernels() {
  std::string others;
  for (const std::string& k : runnable_cpu_kernels()) others += (others.empty() ? "" : ", ") + k;
  fmt::print("CPU kernels:          {} (this CPU runs: {}; OCTRACE_ISA picks one)\n", cpu_kernels(), others);
}
}  // namespace

void add_info_command(CLI::App& app) {
  auto args = std::make_shared<SceneArgs>();
  CLI::App* cmd = app.add_subcommand("info", "Print the octree's statistics: leaves, depths, triangles and neighbors per leaf, memory");
  add_scene_options(cmd, *args);
  cmd->callback([args, cmd] {
    check_scene_args(cmd, *args);
    if (args->backend != "octree") {  // a baseline: what it costs
      const LoadedScene scene = load_scene(*args);
      fmt::print("backend:              {}\ntriangles:            {}\nmemory (MB):         ", args->backend, scene.mesh.triangle_count());
      uint64_t total = 0;
      for (const MemoryUse& m : scene.accel->memory()) {
        fmt::print(" {} {:.2f},", m.array, m.bytes / 1e6);
        total += m.bytes;
      }
      fmt::print(" total {:.2f}\nbuild time (ms):     ", total / 1e6);
      for (const auto& [stage, ms] : scene.accel->build_ms()) fmt::print(" {} {:.0f}", stage, ms);
      fmt::print("\n");
      print_cpu_kernels();
      return;
    }
    const Octree o = load_octree_scene(*args);
    const OctreeStatistics s = compute_statistics(o);
    const auto mb = [](uint64_t b) { return b / 1e6; };
    fmt::print("triangles:            {} ({} skipped: NaN/inf vertices)\n", o.source_triangles(), o.stats().skipped_triangles);
    fmt::print("options:              max depth {}, leaf size {}, cube map 2^{} per face\n", o.stats().max_depth, o.stats().leaf_size, o.map_level());
    if (!o.bounds_map().empty()) fmt::print("bounds map (derived):  2^{} per root side, {} texels\n", o.bounds_level(), o.bounds_map().size());
    fmt::print("root cube:            lo ({:g}, {:g}, {:g}), size {:g}\n", o.root_lo().x, o.root_lo().y, o.root_lo().z, o.root_size());
    fmt::print("leaves:               {} ({} empty, {} with triangles)\n", s.leaves, s.empty_leaves, s.leaves - s.empty_leaves);
    fmt::print("leaves without 4:1:   {} (the 4:1 balance adds {:.0f}%)\n", o.stats().leaves_unbalanced,
               o.stats().leaves_unbalanced ? 100.0 * (static_cast<double>(s.leaves) / o.stats().leaves_unbalanced - 1.0) : 0.0);
    fmt::print("leaves per depth:    ");
    for (size_t d = 0; d < s.leaves_per_depth.size(); ++d)
      if (s.leaves_per_depth[d]) fmt::print(" {}:{}", d, s.leaves_per_depth[d]);
    fmt::print("\ntriangles per leaf:   mean {:.2f} (over non-empty leaves {:.2f}), max {}\n", s.tris_per_leaf, s.tris_per_full_leaf, s.max_tris_per_leaf);
    fmt::print("  histogram:         ");
    for (size_t k = 0; k < s.tris_per_leaf_histogram.size(); ++k)
      if (s.tris_per_leaf_histogram[k]) fmt::print(" {}{}:{}", k, k + 1 == s.tris_per_leaf_histogram.size() ? "+" : "", s.tris_per_leaf_histogram[k]);
    fmt::print("\nneighbors per leaf:   mean {:.2f}, {} faces with 16\n  histogram:         ", s.neighbors_per_leaf, s.sixteen_faces);
    for (size_t k = 0; k < s.neighbors_histogram.size(); ++k)
      if (s.neighbors_histogram[k]) fmt::print(" {}:{}", k, s.neighbors_histogram[k]);
    fmt::print("\nreferences/triangle:  {:.2f} ({} references)\n", s.references_per_triangle, s.references);
    fmt::print("triangle blocks:      {:.2f} vertices per reference kept (3 without sharing), {} of {} leaves wide\n",
               s.references ? static_cast<double>(s.block_vertices) / s.references : 0.0, s.wide_leaves, s.leaves - s.empty_leaves);
    fmt::print("memory (MB):          cube map {:.2f}, cells {:.2f} (with the boxes and slabs), triangles {:.2f}, total {:.2f} "
               "(+ {:.2f} derived locator, {:.2f} derived hierarchy), {:.1f} bytes/triangle\n",
               mb(s.cube_map_bytes), mb(s.cells_bytes), mb(s.tris_bytes),
               mb(s.cube_map_bytes + s.cells_bytes + s.tris_bytes), mb(s.locator_bytes), mb(s.hierarchy_bytes),
               o.source_triangles() ? static_cast<double>(s.total_bytes()) / o.source_triangles() : 0.0);
    const BuildStats& b = o.stats();
    fmt::print("build time (ms):      subdivide {:.0f}, balance {:.0f}, link {:.0f}, pack {:.0f}\n", b.subdivide_ms, b.balance_ms,
               b.link_ms, b.pack_ms);
    const auto mib = [](uint64_t bytes) { return bytes / double(1 << 20); };
    if (b.peak_pack) {
      fmt::print("peak memory (MiB):    {:.0f} resident when the build began (peak {:.0f} before it: reading or making the mesh), after subdivide "
                 "{:.0f}, balance {:.0f}, link and pack {:.0f}\n",
                 mib(b.resident_start), mib(b.peak_start), mib(b.peak_subdivide), mib(b.peak_balance), mib(b.peak_pack));
      // What issue 13's target weighs: the build's own peak against the structure it makes.
      const uint64_t own = b.own_peak_bytes();
      if (const double ratio = build_peak_ratio(own, s.total_bytes()))
        fmt::print("                      the build's own peak {:.0f}, {:.2f}x the structure with its derived arrays\n", mib(own), ratio);
      else if (own)
        fmt::print("                      the build's own peak {:.1f} (no ratio: the structure is under 1 MiB, below the counts' grain)\n", mib(own));
    } else
      fmt::print("peak memory (MiB):    not recorded (an .oct file keeps no build memory)\n");
    print_cpu_kernels();
  });
}

}  // namespace octrace::cli
