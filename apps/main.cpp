// octrace: ray casting through a leaf-linked octree walked with Plücker signs.
#include <fmt/core.h>

#include <cstdlib>

#include "commands.h"
#include "octrace/backend.h"
#include "octrace/error.h"

int main(int argc, char** argv) {
  CLI::App app{"octrace: ray casting through a leaf-linked octree walked with Plücker signs\n"
               "(Portalez & Duguet 2016).\n\n"
               "Exit codes: 0 success, 1 bad input or I/O error (the message names the file),\n"
               "2 bad command line."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "octrace 0.1.0");
  octrace::cli::add_build_command(app);
  octrace::cli::add_render_command(app);
  octrace::cli::add_trace_command(app);
  octrace::cli::add_info_command(app);
  octrace::cli::add_scene_command(app);
  octrace::cli::add_bench_command(app);
  try {
    if (std::getenv("OCTRACE_ISA")) octrace::cpu_kernels();  // a set this CPU lacks: said before any work
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const octrace::Error& e) {
    fmt::print(stderr, "octrace: error: {}\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "octrace: error: out of memory\n");
    return 1;
  }
  return 0;
}
