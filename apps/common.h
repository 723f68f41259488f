// What the subcommands share: choosing and loading a scene, and timing.
#pragma once
#include <CLI/CLI.hpp>

#include <chrono>
#include <functional>
#include <string>

#include "octrace/backend.h"
#include "octrace/octree.h"

namespace octrace::cli {

/// The SCENE word that names the built-in procedural scene: it must be asked for, so that a
/// forgotten scene argument is an error and not a trace of a scene nobody meant.
constexpr const char* kBuiltin = "builtin";

struct SceneArgs {
  std::string input;  ///< a mesh, an .oct file, or kBuiltin; empty: not given (an error)
  uint64_t triangles = 350000;
  uint32_t seed = 1;
  OctreeOptions build;
  std::string backend = "octree";
};

/// A scene ready to trace: its triangles and one backend's structure over them.
struct LoadedScene {
  Mesh mesh;
  std::unique_ptr<Accelerator> accel;
};

/// Adds the positional SCENE argument and the options that choose how a mesh is built.
void add_scene_options(CLI::App* cmd, SceneArgs& args, bool build_options = true);
void add_build_options(CLI::App* cmd, OctreeOptions& options);
/// The first thing a command's callback does: a forgotten scene is a command-line error
/// (exit 2), not a trace of the built-in scene; --triangles and --seed go with 'builtin' only.
void check_scene_args(const CLI::App* cmd, const SceneArgs& args);

/// Loads an .oct file, or loads a mesh and builds its octree, or makes the built-in scene;
/// reports each stage on stderr.
Octree load_octree_scene(const SceneArgs& args);
/// The same for any backend (an .oct file gives its triangles to the BVH and Embree).
/// `before_build`, when given, sees the mesh before the (long) build: for checks that need the
/// mesh, such as a camera's, to fail first.
LoadedScene load_scene(const SceneArgs& args, const std::function<void(const Mesh&)>& before_build = {});
Mesh load_mesh_or_scene(const SceneArgs& args);

bool is_octree_file(const std::string& path);
/// Throws when `output` names the same file as one of the inputs.
void refuse_overwrite(const std::string& output, std::initializer_list<std::string> inputs);

class Stopwatch {
 public:
  double ms() const { return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count(); }
 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/// Prints one line to stderr: the progress channel, kept apart from results on stdout.
void note(const std::string& line);

}  // namespace octrace::cli
