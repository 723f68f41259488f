// octrace build MESH -o scene.oct
#include <fmt/core.h>

#include "commands.h"
#include "octrace/file_io.h"
#include "common.h"
#include "octrace/error.h"

namespace octrace::cli {

void add_build_command(CLI::App& app) {
  struct Args {
    SceneArgs scene;
    std::string output;
    bool no_balance = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("build", "Build the octree of a mesh (or of the built-in scene) and save it as .oct");
  add_scene_options(cmd, args->scene);
  cmd->add_option("-o,--output", args->output, "Output .oct file");
  cmd->add_flag("--no-balance", args->no_balance,
                "Only count the leaves without a balance, with the paper's 2:1 (its Table 1) and with octrace's 4:1; writes nothing");
  cmd->callback([args, cmd] {
    check_scene_args(cmd, args->scene);
    if (args->scene.backend != "octree")
      throw CLI::ValidationError("--backend", "build writes an octree (.oct); the other backends are built where they are used (render, trace, info)");
    if (is_octree_file(args->scene.input)) throw Error(args->scene.input + ": already an octree; build takes a mesh");
    if (args->no_balance) {
      const Mesh mesh = load_mesh_or_scene(args->scene);
      const Octree o = build_octree(mesh, args->scene.build);  // counts before and after its balance
      const uint64_t free_leaves = o.stats().leaves_unbalanced, paper = count_leaves_2to1(mesh, args->scene.build);
      auto ratio = [&](uint64_t n) { return 100.0 * static_cast<double>(n) / static_cast<double>(free_leaves); };
      fmt::print("leaves without balance: {}\nleaves with 2:1 (paper): {} ({:.0f}%)\nleaves with 4:1:         {} ({:.0f}%)\n", free_leaves,
                 paper, ratio(paper), o.leaf_count(), ratio(o.leaf_count()));
      return;
    }
    if (args->output.empty()) throw CLI::RequiredError("--output");
    if (!is_octree_file(args->output)) throw Error(args->output + ": the output file must end in .oct");
    io::check_writable(args->output);
    refuse_overwrite(args->output, {args->scene.input});
    const Octree o = load_octree_scene(args->scene);
    save_octree(o, args->output);
    fmt::print("wrote {} ({} leaves, {:.1f} MB)\n", args->output, o.leaf_count(),
               (o.cells().size() * 4 + o.triangles().size() * 4 + o.cube_map().size() * 4) / 1e6);
  });
}

}  // namespace octrace::cli
