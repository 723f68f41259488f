// octrace scene -o blob.ply: the built-in scene as a mesh file.
#include <fmt/core.h>

#include "commands.h"
#include "common.h"

namespace octrace::cli {

void add_scene_command(CLI::App& app) {
  struct Args {
    SceneArgs scene;
    std::string output;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("scene", "Write the built-in procedural scene as a mesh file (binary PLY or OBJ)");
  cmd->add_option("--triangles", args->scene.triangles, "Number of triangles (10000 to 10000000; the result is within 1%)")
      ->capture_default_str()->check(CLI::Range(uint64_t(10000), uint64_t(10000000)));
  cmd->add_option("--seed", args->scene.seed, "Seed")->capture_default_str();
  cmd->add_option("-o,--output", args->output, "Output file: .ply (binary) or .obj, as its extension says")->required();
  cmd->callback([args] {
    check_mesh_output(args->output);
    args->scene.input = kBuiltin;
    const Mesh mesh = load_mesh_or_scene(args->scene);
    save_mesh(mesh, args->output);
    fmt::print("wrote {} ({} triangles)\n", args->output, mesh.triangle_count());
  });
}

}  // namespace octrace::cli
