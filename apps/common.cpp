#include "common.h"

#include <fmt/core.h>

#include <filesystem>

#include "octrace/error.h"

namespace octrace::cli {

void note(const std::string& line) { fmt::print(stderr, "{}\n", line); }

void add_build_options(CLI::App* cmd, OctreeOptions& o) {
  cmd->add_option("--max-depth", o.max_depth, "Deepest octree level (0 = automatic: 1 + log4(triangles))")->capture_default_str();
  cmd->add_option("--leaf-size", o.leaf_size, "Split nodes holding more triangles than this (0 = automatic: 16)")->capture_default_str();
  cmd->add_option("--map-level", o.map_level, "Cube map resolution 2^L per root face (0 = automatic, at most 9)")->capture_default_str();
  cmd->add_option("--threads", o.threads, "Worker threads (0 = every core)")->capture_default_str();
}

void add_scene_options(CLI::App* cmd, SceneArgs& args, bool build_options) {
  cmd->add_option("scene", args.input, "Mesh (.ply, .ply.gz, .obj) or octree (.oct); none: the built-in scene");
  cmd->add_option("--triangles", args.triangles, "Size of the built-in scene (10k to 10M triangles)")->capture_default_str();
  cmd->add_option("--seed", args.seed, "Seed of the built-in scene")->capture_default_str();
  if (build_options) add_build_options(cmd, args.build);
}

bool is_octree_file(const std::string& path) {
  return path.size() > 4 && path.compare(path.size() - 4, 4, ".oct") == 0;
}

Mesh load_mesh_or_scene(const SceneArgs& args) {
  Stopwatch clock;
  Mesh mesh;
  if (args.input.empty()) {
    note(fmt::format("making the built-in scene ({} triangles, seed {})...", args.triangles, args.seed));
    mesh = make_procedural_scene({args.triangles, args.seed});
  } else {
    note(fmt::format("reading {}...", args.input));
    mesh = load_mesh(args.input);
  }
  note(fmt::format("  {} vertices, {} triangles in {:.0f} ms", mesh.vertex_count(), mesh.triangle_count(), clock.ms()));
  return mesh;
}

Octree load_scene(const SceneArgs& args) {
  if (is_octree_file(args.input)) {
    Stopwatch clock;
    note(fmt::format("loading {}...", args.input));
    Octree o = load_octree(args.input);
    note(fmt::format("  {} leaves, {} triangles in {:.0f} ms", o.leaf_count(), o.source_triangles, clock.ms()));
    return o;
  }
  const Mesh mesh = load_mesh_or_scene(args);
  Stopwatch clock;
  note("building the octree...");
  OctreeOptions options = args.build;
  options.progress = true;
  Octree o = build_octree(mesh, options);
  note(fmt::format("  {} leaves (depth {}, leaf size {}) in {:.0f} ms", o.leaf_count(), o.stats.max_depth, o.stats.leaf_size, clock.ms()));
  return o;
}

void refuse_overwrite(const std::string& output, std::initializer_list<std::string> inputs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  for (const auto& in : inputs) {
    if (in.empty() || !fs::exists(in, ec) || !fs::exists(output, ec)) continue;
    if (fs::equivalent(in, output, ec)) throw Error(output + ": refusing to overwrite an input file");
  }
}

}  // namespace octrace::cli
