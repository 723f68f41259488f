#include "common.h"

#include <fmt/core.h>

#include <filesystem>

#include "octrace/error.h"

namespace octrace::cli {

void note(const std::string& line) { fmt::print(stderr, "{}\n", line); }

void add_build_options(CLI::App* cmd, OctreeOptions& o) {
  cmd->add_option("--max-depth", o.max_depth, "Deepest octree level (0 = automatic: 1 + log4(triangles))")
      ->capture_default_str()->check(CLI::Range(0u, kMaxDepthLimit));
  cmd->add_option("--leaf-size", o.leaf_size, "Split nodes holding more triangles than this (0 = automatic: 24, or 32 from 262144 triangles)")->capture_default_str();
  cmd->add_option("--map-level", o.map_level, "Cube map resolution 2^L per root face (0 = automatic: 4; rays from outside start on the scene bounds' own map)")
      ->capture_default_str()->check(CLI::Range(0u, kMaxMapLevel));
  cmd->add_option("--threads", o.threads, "Worker threads (0 = every core)")->capture_default_str();
  cmd->add_option_function<double>("--max-memory", [&o](double gib) { o.max_memory = static_cast<uint64_t>(gib * (1ull << 30)); },
                                   "Stop the build with an error past this many GiB (default: 3/4 of the physical memory)")
      ->check(CLI::PositiveNumber);
}

void add_scene_options(CLI::App* cmd, SceneArgs& args, bool build_options) {
  cmd->add_option("scene", args.input, "Mesh (.ply, .obj, .stl, .off, each optionally .gz; .gltf, .glb), octree (.oct), or 'builtin': the built-in procedural scene");
  cmd->add_option("--triangles", args.triangles, "Size of the built-in scene (10000 to 10000000 triangles; the result is within 1%)")
      ->capture_default_str()->check(CLI::Range(uint64_t(10000), uint64_t(10000000)));
  cmd->add_option("--seed", args.seed, "Seed of the built-in scene")->capture_default_str();
  if (build_options) add_build_options(cmd, args.build);
  cmd->add_option("--backend", args.backend, "Accelerator: octree, bvh (our Aila-Laine BVH), embree or embree8 (Embree 3, robust: single rays or 8-wide packets), "
                  "or an Embree configuration by name, embree-{robust|default}-{high|medium}-{1|4|8|16|1Mx<size>|Npx<size>}[-coherent] "
                  "(see bench --help), or on a CUDA device cuda-octree, cuda-bvh or cuda-bvh-persistent")
      ->capture_default_str();
}

void check_scene_args(const CLI::App* cmd, const SceneArgs& args) {
  if (args.input.empty())
    throw CLI::ValidationError("SCENE", cmd->get_name() + " needs a scene: a mesh (.ply, .obj, .stl, .off, .gltf, .glb), an octree (.oct), or 'builtin' for the built-in scene");
  if (args.input != kBuiltin && (cmd->count("--triangles") || cmd->count("--seed")))
    throw CLI::ValidationError("--triangles/--seed", "they size the built-in scene; the scene given is " + args.input);
}

bool is_octree_file(const std::string& path) {
  return path.size() > 4 && path.compare(path.size() - 4, 4, ".oct") == 0;
}

Mesh load_mesh_or_scene(const SceneArgs& args) {
  Stopwatch clock;
  Mesh mesh;
  if (args.input == kBuiltin) {
    note(fmt::format("making the built-in scene ({} triangles, seed {})...", args.triangles, args.seed));
    mesh = make_procedural_scene({args.triangles, args.seed});
  } else {
    note(fmt::format("reading {}...", args.input));
    mesh = load_mesh(args.input);
  }
  note(fmt::format("  {} vertices, {} triangles in {:.0f} ms", mesh.vertex_count(), mesh.triangle_count(), clock.ms()));
  return mesh;
}

Octree build_octree_noted(const Mesh& mesh, OctreeOptions options) {
  Stopwatch clock;
  note("building the octree...");
  options.progress = true;
  Octree o = build_octree(mesh, options);
  note(fmt::format("  {} leaves (depth {}, leaf size {}) in {:.0f} ms", o.leaf_count(), o.stats().max_depth, o.stats().leaf_size, clock.ms()));
  return o;
}

Octree load_octree_scene(const SceneArgs& args) {
  if (is_octree_file(args.input)) {
    Stopwatch clock;
    note(fmt::format("loading {}...", args.input));
    Octree o = load_octree(args.input);
    note(fmt::format("  {} leaves, {} triangles in {:.0f} ms", o.leaf_count(), o.source_triangles(), clock.ms()));
    return o;
  }
  return build_octree_noted(load_mesh_or_scene(args), args.build);
}

LoadedScene load_scene(const SceneArgs& args, const std::function<void(const Mesh&)>& before_build) {
  const Backend backend = parse_backend(args.backend);  // first: a wrong name is said before any work
  LoadedScene scene;
  if (is_octree_file(args.input)) {
    Octree o = load_octree_scene(args);
    scene.mesh = mesh_from_octree(o);
    scene.mesh.name = args.input;
    if (before_build) before_build(scene.mesh);
    if (backend == Backend::Octree) {
      scene.accel = make_accelerator(std::move(o));
      return scene;
    }
  } else {
    scene.mesh = load_mesh_or_scene(args);
    if (before_build) before_build(scene.mesh);
  }
  if (backend == Backend::Octree) {
    scene.accel = make_accelerator(build_octree_noted(scene.mesh, args.build));
    return scene;
  }
  Stopwatch clock;
  note(fmt::format("building the {} structure...", args.backend));
  scene.accel = make_accelerator(args.backend, scene.mesh, args.build);
  note(fmt::format("  built in {:.0f} ms", clock.ms()));
  return scene;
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
