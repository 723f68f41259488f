// octrace render [SCENE] -o image.png: primary rays through a pinhole camera, flat shading or
// the heat map of leaves visited; prints rays/s.
#include <fmt/core.h>

#include <algorithm>
#include <numeric>
#include <thread>

#include "commands.h"
#include "common.h"
#include "render/image.h"
#include "render/camera.h"
#include "render/ray_order.h"
#include "render/shade.h"

namespace octrace::cli {


void add_render_command(CLI::App& app) {
  struct Args {
    SceneArgs scene;
    std::string output = "octrace.png", shade = "flat";
    uint32_t width = 1024, height = 1024, repeat = 3;
    std::vector<float> eye, target, up;
    float fov = 40.0f;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("render", "Render a mesh, an .oct file or the built-in scene to an image and print rays/s");
  add_scene_options(cmd, args->scene);
  cmd->add_option("-o,--output", args->output, "Output image: .png, .jpg, .bmp, .tga or .hdr, as its extension says")->capture_default_str();
  cmd->add_option("--width", args->width, "Image width")->capture_default_str()->check(CLI::Range(1u, 16384u));
  cmd->add_option("--height", args->height, "Image height")->capture_default_str()->check(CLI::Range(1u, 16384u));
  cmd->add_option("--eye", args->eye, "Camera position x y z (default: framing the object)")->expected(3);
  cmd->add_option("--target", args->target, "Point looked at x y z (default: the object's center)")->expected(3);
  cmd->add_option("--up", args->up, "Up vector x y z")->expected(3);
  cmd->add_option("--fov", args->fov, "Vertical field of view, degrees")->capture_default_str()->check(CLI::Range(1.0f, 170.0f));
  cmd->add_option("--shade", args->shade,
                  "flat: shaded surface (Figure 5); cells: leaves visited per ray, with a legend (Figure 6); depth: distance to the hit; "
                  "normal: the hit triangle's normal as a color")
      ->check(CLI::IsMember({"flat", "cells", "depth", "normal"}))->capture_default_str();
  cmd->add_option("--repeat", args->repeat, "Times the frame is traced; the median time is reported")->capture_default_str()->check(CLI::Range(1u, 1000u));
  cmd->callback([args, cmd] {
    check_scene_args(cmd, args->scene);
    io::check_image_path(args->output);
    if (args->shade == "cells" && args->scene.backend != "octree" && args->scene.backend != "bvh")
      throw CLI::ValidationError("--shade cells", "needs a backend that counts visits: octree or bvh");
    refuse_overwrite(args->output, {args->scene.input});
    auto vec = [](const std::vector<float>& v) { return Vec3{v[0], v[1], v[2]}; };
    if (!args->eye.empty() && !args->target.empty() && vec(args->eye) == vec(args->target))
      throw CLI::ValidationError("--eye/--target", "the same point: there is no view direction");
    // The camera is set before the structure is built, so that its errors come first.
    std::vector<Ray> rays;
    const LoadedScene scene = load_scene(args->scene, [&](const Mesh& mesh) {
      Vec3 lo, hi;
      mesh.bounds(lo, hi);
      Camera cam = frame_box(lo, hi, args->fov, args->width, args->height);
      if (!args->target.empty()) cam.target = vec(args->target);
      if (!args->eye.empty()) cam.eye = vec(args->eye);
      if (!args->up.empty()) cam.up = vec(args->up);
      const Vec3 up = usable_up(cam);
      if (!(up == cam.up)) note(fmt::format("the up vector is parallel to the view direction; using ({}, {}, {})", up.x, up.y, up.z));
      cam.up = up;
      rays = primary_rays(cam);
    });
    // The rays are traced in tiles (Morton order of the pixels: any 64 consecutive rays an 8x8
    // tile), as a packet or stream tracer wants them and as the octree's lanes also walk faster
    // (5-11% on primary rays, docs/results.md), and the answers put back in image order.
    std::vector<uint32_t> pixel(rays.size());
    std::iota(pixel.begin(), pixel.end(), 0u);
    const std::vector<uint32_t> order = morton_order(pixel, args->width);
    const std::vector<Ray> tiled = permuted(rays, order);
    std::vector<Hit> hits(rays.size());
    const bool heat = args->shade == "cells";
    std::vector<RayStats> stats(heat ? rays.size() : 0);
    const TraceOptions options{Query::Closest, args->scene.build.threads};
    std::vector<double> times;
    for (uint32_t r = 0; r < args->repeat; ++r) {
      Stopwatch clock;
      scene.accel->trace(tiled.data(), hits.data(), rays.size(), options, heat ? stats.data() : nullptr);  // --shade cells: octree or bvh, checked above
      times.push_back(clock.ms());
    }
    hits = unpermuted(hits, order);
    if (heat) stats = unpermuted(stats, order);
    std::sort(times.begin(), times.end());
    const double ms = times[times.size() / 2];
    size_t hit = 0;
    for (const Hit& h : hits) hit += h.hit();
    if (heat) {
      std::vector<uint32_t> cells(stats.size());
      for (size_t i = 0; i < stats.size(); ++i) cells[i] = stats[i].cells;
      std::sort(cells.begin(), cells.end());
      const float scale = std::max(1u, cells[cells.size() * 99 / 100]);
      double mean = 0, tris = 0;
      for (uint32_t c : cells) mean += c;
      for (const RayStats& st : stats) tris += st.tris;
      const bool leaves = args->scene.backend == "octree";
      io::write_image(args->output, shade_cells(stats, scale, args->width, args->height, leaves ? "leaves per ray" : "bvh nodes per ray"));
      fmt::print("{} visited per ray: mean {:.1f}, median {}, 99th percentile {} (full color), max {}; triangles tested per ray: {:.1f}\n",
                 leaves ? "leaves" : "nodes", mean / cells.size(), cells[cells.size() / 2],
                 cells[cells.size() * 99 / 100], cells.back(), tris / cells.size());
    } else if (args->shade == "depth") {
      float range[2];
      io::write_image(args->output, shade_depth(rays, hits, args->width, args->height, range));
      fmt::print("depth: {:.4g} (bright) to {:.4g} (dark), the 1st and 99th percentiles of the distances hit\n", range[0], range[1]);
    } else if (args->shade == "normal") {
      io::write_image(args->output, shade_normal(hits, face_normals(scene.mesh), args->width, args->height));
    } else {
      io::write_image(args->output, shade_flat(rays, hits, face_normals(scene.mesh), args->width, args->height));
    }
    const unsigned threads = options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
    fmt::print("{}x{}: {} rays, {} hits, {:.1f} ms per frame (median of {}), {:.2f} Mrays/s on {} thread{}, backend {}{}\n", args->width,
               args->height, rays.size(), hit, ms, times.size(), rays.size() / (ms * 1e3), threads, threads == 1 ? "" : "s", args->scene.backend, heat ? " (with counters)" : "");
    fmt::print("wrote {}\n", args->output);
  });
}

}  // namespace octrace::cli
