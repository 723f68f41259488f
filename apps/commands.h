// One function per subcommand: each adds itself to the app and runs when chosen.
#pragma once
#include <CLI/CLI.hpp>

namespace octrace::cli {

void add_build_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_trace_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_scene_command(CLI::App& app);
void add_bench_command(CLI::App& app);

}  // namespace octrace::cli
