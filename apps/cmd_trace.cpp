// octrace trace SCENE --rays R.npy --out H.npy (the interface the README documents)
#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>

#include "octrace/file_io.h"
#include "octrace/npy.h"
#include "commands.h"
#include "common.h"
#include "render/shade.h"

namespace octrace::cli {

namespace {

/// Says on stderr how many rays are answered as misses by the contract's rule on invalid rays,
/// or can hardly be what was meant, so that a wrong layout does not pass for a scene missed.
void note_odd_rays(const std::vector<Ray>& rays) {
  size_t nan = 0, infinite = 0, zero_dir = 0, reversed = 0, zero_tmax = 0;
  for (const Ray& r : rays) {
    const float* f = &r.org.x;
    bool has_nan = false, has_inf = false;
    for (int k = 0; k < 8; ++k) {
      has_nan |= f[k] != f[k];
      has_inf |= k != 7 && f[k] == f[k] && f[k] - f[k] != 0.0f;  // tmax, column 8, may be inf
    }
    nan += has_nan;
    infinite += has_inf;
    zero_dir += r.dir.x == 0.0f && r.dir.y == 0.0f && r.dir.z == 0.0f;
    reversed += r.tmin > r.tmax;
    zero_tmax += r.tmax == 0.0f;
  }
  auto say = [&](size_t n, const char* what) {
    if (n) note(fmt::format("  {} of {} rays {}", n, rays.size(), what));
  };
  say(nan, "have NaN components: they miss");
  say(infinite, "have an infinite origin, direction or tmin: they miss");
  say(zero_dir, "have a zero direction: they miss");
  say(reversed, "have tmin > tmax: they miss");
  say(zero_tmax, "have tmax = 0: they can hit only at t = 0 (column 8 is tmax; write inf for rays without an end)");
}

}  // namespace

void add_trace_command(CLI::App& app) {
  struct Args {
    SceneArgs scene;
    std::string rays, out, skip;
    bool any = false, normals = false, faces = false, reorder = false;
    unsigned threads = 0;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("trace", "Trace rays from a .npy file; write the hits as a .npy file\n"
                                              "  rays: float32 (N,8) ox oy oz tmin dx dy dz tmax\n"
                                              "  hits: [('t','<f4'),('prim','<i4'),('u','<f4'),('v','<f4')], t=inf, prim=-1 on a miss\n"
                                              "  Rays with a NaN/inf origin or direction, a zero direction or tmin > tmax miss.\n"
                                              "  With --any, every backend reports occlusion only: prim = 2147483647 and t = tmin where the ray is occluded.");
  add_scene_options(cmd, args->scene);
  cmd->add_option("--rays", args->rays, "Input rays (.npy): float32 or float64, (N, 8) or (N, 6) (tmin 0, tmax inf), C or Fortran order")
      ->required();
  cmd->add_option("--out", args->out, "Output hits (.npy)")->required();
  cmd->add_option("--skip", args->skip,
                  "Per ray, a triangle it ignores (.npy, int32 or int64, shape (N,); -1: none): the surface a secondary ray leaves, "
                  "from the prim of the hit it leaves, so it can start at tmin = 0 without an epsilon");
  cmd->add_flag("--any", args->any, "Any-hit (occlusion) query instead of the nearest hit");
  cmd->add_flag("--reorder", args->reorder,
                "Sort the rays by origin and direction before tracing (the hits stay in the input order): faster for large batches "
                "in no coherent order, slower for rays already in one (a camera's, or secondary rays in pixel order)");
  cmd->add_flag("--normals", args->normals, "Add the hit triangle's unit geometric normal: fields nx ny nz (0 on a miss)");
  cmd->add_flag("--faces", args->faces, "Add the file's face of the hit, where polygons were split into triangles: field face (-1 on a miss)");
  cmd->callback([args, cmd] {
    check_scene_args(cmd, args->scene);
    io::check_writable(args->out);
    refuse_overwrite(args->out, {args->rays, args->scene.input, args->skip});
    std::string converted;
    const std::vector<Ray> rays = io::read_rays_npy(args->rays, &converted);
    if (!converted.empty()) note(fmt::format("{}: {} rays, {}", args->rays, rays.size(), converted));
    note_odd_rays(rays);
    const LoadedScene scene = load_scene(args->scene);
    const std::vector<int32_t> skip = args->skip.empty() ? std::vector<int32_t>{} : io::read_prims_npy(args->skip, rays.size(), scene.mesh.triangle_count());
    std::vector<Hit> hits(rays.size());
    Stopwatch clock;
    // In slices of 2^20 rays, so that a long trace reports its progress (on a terminal).
    TraceOptions options{args->any ? Query::Any : Query::Closest, args->scene.build.threads};
    options.reorder = args->reorder;
    const size_t slice = size_t(1) << 20;
    for (size_t begin = 0; begin < rays.size(); begin += slice) {
      options.skip_prims = skip.empty() ? nullptr : skip.data() + begin;
      scene.accel->trace(rays.data() + begin, hits.data() + begin, std::min(slice, rays.size() - begin), options);
      if (isatty(2) && rays.size() > slice)
        fmt::print(stderr, "\r  traced {} of {} rays ({:.0f} s)   ", std::min(rays.size(), begin + slice), rays.size(), clock.ms() / 1e3);
    }
    if (isatty(2) && rays.size() > slice) fmt::print(stderr, "\n");
    const double ms = clock.ms();
    std::vector<Vec3> normals;
    std::vector<int32_t> faces;
    io::HitFields fields;
    if (args->normals) {
      const std::vector<Vec3> unit = face_normals(scene.mesh);
      normals.resize(hits.size(), Vec3{0, 0, 0});
      for (size_t i = 0; i < hits.size(); ++i)
        if (hits[i].hit() && static_cast<size_t>(hits[i].prim) < unit.size()) normals[i] = unit[hits[i].prim];
      fields.normals = &normals;
    }
    if (args->faces) {
      faces.resize(hits.size(), -1);
      for (size_t i = 0; i < hits.size(); ++i)
        if (hits[i].hit() && static_cast<size_t>(hits[i].prim) < scene.mesh.triangle_count())
          faces[i] = static_cast<int32_t>(scene.mesh.face_of(static_cast<uint32_t>(hits[i].prim)));
      fields.faces = &faces;
    }
    io::write_hits_npy(args->out, hits, fields);
    size_t hit = 0;
    for (const Hit& h : hits) hit += h.hit();
    note(fmt::format("traced {} rays ({} hits) in {:.1f} ms: {:.2f} Mrays/s", rays.size(), hit, ms, rays.size() / (ms * 1e3)));
  });
}

}  // namespace octrace::cli
