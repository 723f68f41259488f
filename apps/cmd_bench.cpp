// octrace bench [MESH...]: every backend on the same rays, answers checked ray by ray against
// the octree's before any number is printed, repetitions alternating backends, medians.
#include <fmt/core.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <sstream>
#include <unistd.h>

#include "answer_check.h"
#include "bench_rays.h"
#include "bench_report.h"
#include "embree_search.h"
#include "octrace/file_io.h"
#include "render/image.h"
#include "commands.h"
#include "common.h"
#include "octrace/error.h"
#include "render/camera.h"
#include "render/workloads.h"

namespace octrace::cli {

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

/// The Stanford meshes from shared/meshes beside the checkout, when there.
std::vector<std::string> default_meshes() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  for (const fs::path& dir : {fs::path("../shared/meshes"), exe.parent_path() / "../../shared/meshes"}) {
    std::vector<std::string> found;
    for (const char* f : {"bun_zipper_le.ply", "dragon_vrip_le.ply"})
      if (fs::exists(dir / f, ec)) found.push_back(fs::weakly_canonical(dir / f, ec).string());
    if (!found.empty()) return found;
  }
  return {};
}

struct Args {
  std::vector<std::string> meshes;
  std::string backends = "octree,bvh,embree-best", workloads = "primary,shadow,ao,diffuse", json, plot;
  uint32_t repeat = 5, search_repeat = 3, width = 1024, height = 1024;
  unsigned threads = 0;
  OctreeOptions build;
};

constexpr const char* kEmbreeBest = "embree-best";
constexpr const char* kEmbreeRobustBest = "embree-robust-best";

/// What --backends names: the octree (always, first: the reference), any backend
/// parse_backend() reads (embree and embree8 are two Embree configurations), or embree-best.
struct BackendChoice {
  std::vector<std::string> fixed;  ///< the backends other than the octree, in the order given
  bool best = false;
};

BackendChoice parse_backends(const std::string& list) {
  BackendChoice c;
  for (const auto& name : split_list(list)) {
    if (name == kEmbreeBest) {
      if (!backend_available(Backend::Embree)) throw Error("backend 'embree-best' is not available: octrace was built without Embree (install libembree-dev and rebuild)");
      c.best = true;
    } else if (parse_backend(name) != Backend::Octree) {  // throws on an unknown or missing one
      c.fixed.push_back(name);
    }
  }
  return c;
}

/// A column of the tables: an accelerator, the order it is given the rays in, and for a
/// choice (embree-best) what was chosen.
struct Entry {
  Entry(std::string name_, const Accelerator* a, bool morton_, std::string config_, double build, uint64_t disagree = 0)
      : name(std::move(name_)), accel(a), morton(morton_), config(std::move(config_)), build_ms(build), disagreements(disagree) {}
  std::string name;
  const Accelerator* accel;
  bool morton;
  std::string config;
  double build_ms;
  uint64_t disagreements;
  std::vector<Hit> hits;
};

void run_bench(const Args& args) {
  if (!args.json.empty()) io::check_writable(args.json);
  if (!args.plot.empty()) io::check_image_path(args.plot);
  const BackendChoice choice = parse_backends(args.backends);
  const std::vector<std::string> workload_names = split_list(args.workloads);
  for (const auto& w : workload_names)
    if (!is_workload_name(w)) throw Error("unknown workload '" + w + "' (choose primary, shadow, ao, diffuse or random)");
  std::vector<std::pair<std::string, uint64_t>> inputs;  // path, or kBuiltin with a triangle count
  for (const auto& m : args.meshes.empty() ? default_meshes() : args.meshes) inputs.push_back({m, 0});
  if (args.meshes.empty()) {
    if (inputs.empty()) inputs = {{kBuiltin, 100000}, {kBuiltin, 1000000}};
    inputs.push_back({kBuiltin, 350000});  // the Armadillo's size, which we lack
  }
  const Machine machine = this_machine(args.threads);
  const TraceOptions base{Query::Closest, args.threads};
  std::vector<BenchMesh> meshes;
  std::vector<BenchRecord> records;

  for (const auto& [path, size] : inputs) {
    SceneArgs scene;
    scene.input = path;
    scene.triangles = size ? size : 350000;
    scene.build = args.build;
    scene.build.threads = args.threads;
    const Mesh mesh = load_mesh_or_scene(scene);
    const std::string label = path == kBuiltin ? fmt::format("built-in {}k", (mesh.triangle_count() + 500) / 1000)
                                           : std::filesystem::path(path).filename().string();
    // Builds: the octree, then each fixed backend, then every Embree configuration (one scene
    // per scene flags and build quality) when embree-best is asked for.
    auto timed_build = [&](const std::string& name, auto&& make) {
      note(fmt::format("{}: building {}...", label, name));
      Stopwatch clock;
      auto a = make();
      return std::make_pair(std::move(a), clock.ms());
    };
    std::vector<std::unique_ptr<Accelerator>> owned;
    std::vector<Entry> fixed;
    // The build's own peak (issue 13 weighs it against the structure): the process's earlier
    // peaks (other meshes, other backends' rays) forgotten first.
    const bool peak_known = reset_peak_resident_bytes();
    {
      auto [octree, ms] = timed_build("octree", [&] { return make_accelerator(Backend::Octree, mesh, scene.build); });
      fixed.emplace_back("octree", octree.get(), false, "", ms);  // the reference: rays as generated, as `trace` takes them
      fixed.emplace_back("octree-tiles", octree.get(), true, "", ms);  // the same tree on the rays in tiles, as `render` traces them
      owned.push_back(std::move(octree));
    }
    for (const auto& name : choice.fixed) {
      auto [a, ms] = timed_build(name, [&] { return make_accelerator(name, mesh, scene.build); });
      fixed.emplace_back(name, a.get(), false, "", ms);
      owned.push_back(std::move(a));
    }
    std::vector<std::unique_ptr<Accelerator>> embree_all;
    if (choice.best) embree_all = timed_build("every Embree configuration (4 scenes)", [&] { return make_embree_accelerators(mesh, all_embree_configs()); }).first;
    const Octree& octree = *owned[0]->octree();
    meshes.push_back({label, mesh.triangle_count(), octree.stats().leaves_unbalanced, count_leaves_2to1(mesh, scene.build), octree.leaf_count()});

    Vec3 lo, hi;
    mesh.bounds(lo, hi);
    const Camera cam = frame_box(lo, hi, 40.0f, args.width, args.height);
    const std::vector<Ray> primary = primary_rays(cam);
    std::vector<Hit> primary_hits(primary.size());
    owned[0]->trace(primary.data(), primary_hits.data(), primary.size(), base);

    for (const auto& wname : workload_names) {
      const Workload w = make_workload(wname, mesh, primary, primary_hits, cam.eye);
      const BenchRays rays(w, args.width);
      const TraceOptions options{w.query, args.threads};
      const size_t n = w.rays.size();
      // Answers first, checked against the octree's, before any timing.
      std::vector<Entry> entries = fixed;
      for (Entry& e : entries) {
        e.hits = rays.answers(*e.accel, e.morton, options);
        if (e.name != "octree")
          e.disagreements = check_answers(mesh, w, entries[0].hits, e.hits, e.name, e.name == "bvh" || e.name == "octree-tiles" || e.name.rfind("cuda-", 0) == 0);
      }
      EmbreeBest best;
      if (choice.best) {
        note(fmt::format("{}: {} ({} rays): Embree in {} configurations x 2 ray orders, {} repetitions each...", label, wname, n,
                         embree_all.size(), args.search_repeat));
        best = search_embree(mesh, rays, entries[0].hits, embree_all, args.search_repeat, args.threads);
        auto chosen = [&](const char* name, const EmbreeCandidate& c) {
          Entry e{name, c.accel, c.morton, c.label(), c.accel->build_ms().front().second, c.disagreements};  // its own scene's build
          e.hits = rays.answers(*c.accel, c.morton, options);
          return e;
        };
        entries.insert(entries.begin() + 1, chosen(kEmbreeBest, best.candidates[best.best]));
        if (best.best_robust >= 0) entries.insert(entries.begin() + 2, chosen(kEmbreeRobustBest, best.candidates[best.best_robust]));
      }
      // Repetitions, alternating backends (a different one first each round), medians.
      std::vector<std::vector<double>> times(entries.size()), device_times(entries.size()), round_trips(entries.size());
      std::vector<Hit> scratch(n);
      note(fmt::format("{}: {} ({} rays): timing {} backends x {} repetitions...", label, wname, n, entries.size(), args.repeat));
      for (uint32_t r = 0; r < args.repeat; ++r)
        for (size_t j = 0; j < entries.size(); ++j) {
          const size_t k = (j + r) % entries.size();
          const BenchRays::Timing t = rays.time(*entries[k].accel, entries[k].morton, options, scratch.data());
          times[k].push_back(t.ms);
          device_times[k].push_back(t.device_ms);
          round_trips[k].push_back(t.end_to_end_ms);
        }
      for (size_t k = 0; k < entries.size(); ++k) {
        const Entry& e = entries[k];
        BenchRecord rec;
        rec.mesh = label;
        rec.triangles = mesh.triangle_count();
        rec.backend = e.name;
        rec.config = e.config;
        rec.workload = wname;
        rec.rays = n;
        for (const Hit& h : e.hits) rec.hits += h.hit();
        rec.build_ms = e.build_ms;
        rec.build_stages = e.accel->build_ms();
        if (const Octree* o = e.accel->octree(); o && peak_known) rec.build_peak_bytes = o->stats().own_peak_bytes();
        std::sort(times[k].begin(), times[k].end());
        rec.trace_ms = times[k][times[k].size() / 2];
        rec.trace_ms_min = times[k].front();
        rec.trace_ms_max = times[k].back();
        rec.mrays_per_s = rec.trace_ms > 0 ? n / (rec.trace_ms * 1e3) : 0;
        rec.kernel_ms = median(device_times[k]);
        rec.end_to_end_ms = median(round_trips[k]);
        rec.memory = e.accel->memory();
        rec.disagreements = e.disagreements;
        if (e.name == kEmbreeBest)
          for (const EmbreeCandidate& c : best.candidates)
            rec.searched.push_back({c.label(), c.trace_ms, c.disagreements, c.rejected});
        std::vector<RayStats> stats(n);
        if (e.accel->trace(w.rays.data(), scratch.data(), n, options, stats.data())) {  // untimed, counting
          rec.counted = true;
          for (const RayStats& s : stats) {
            rec.cells_per_ray += s.cells;
            rec.tris_per_ray += s.tris;
            rec.exact_tris_per_ray += s.exact;
          }
          rec.exact_tris_per_ray /= std::max<size_t>(n, 1);
          rec.cells_per_ray /= std::max<size_t>(n, 1);
          rec.tris_per_ray /= std::max<size_t>(n, 1);
        }
        records.push_back(rec);
      }
    }
  }
  fmt::print("{}", markdown_report(meshes, records, machine));
  if (!args.json.empty()) {
    write_json(args.json, records, machine);
    note("wrote " + args.json);
  }
  if (!args.plot.empty()) {
    write_bar_chart(args.plot, records);
    note("wrote " + args.plot);
  }
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("bench", "Measure every backend on the same rays and print the paper's tables\n"
                                              "  (meshes: the Stanford meshes from ../shared/meshes when present, else the built-in scene)");
  cmd->add_option("meshes", args->meshes, "Meshes to measure, 'builtin' for the built-in scene (default: Bunny and Dragon, and the built-in scene at 350k)");
  cmd->add_option("--backends", args->backends,
                  "Comma-separated: octree (always measured, the reference), bvh, embree-best (every Embree configuration tried, the fastest "
                  "whose answers pass the check reported, with the fastest robust one), embree and embree8 (robust, high quality, "
                  "rtcIntersect1 / rtcIntersect8 on rows), or one Embree configuration by name: "
                  "embree-{robust|default}-{high|medium}-{1|4|8|16|1Mx<size>|Npx<size>}[-coherent] (streams of 64, 256, 1024, 4096 or 16384 rays; "
                  "-coherent: streams only), cuda-octree, cuda-bvh and cuda-bvh-persistent (on a CUDA device: the kernel's time, rays "
                  "and hits already on the device)")
      ->capture_default_str();
  cmd->add_option("--workloads", args->workloads, "Comma-separated: primary, shadow, ao, diffuse, random (rays from points uniform in the box, in uniform directions)")
      ->capture_default_str();
  cmd->add_option("--json", args->json, "Write the records as a JSON list");
  cmd->add_option("--plot", args->plot, "Draw Mrays/s per backend and workload as a bar chart (PNG)");
  cmd->add_option("--repeat", args->repeat, "Timed repetitions per backend (median reported)")->capture_default_str()->check(CLI::Range(1u, 1000u));
  cmd->add_option("--search-repeat", args->search_repeat, "embree-best: timed repetitions of each Embree configuration while choosing")
      ->capture_default_str()
      ->check(CLI::Range(1u, 1000u));
  cmd->add_option("--width", args->width, "Primary image width")->capture_default_str()->check(CLI::Range(1u, 16384u));
  cmd->add_option("--height", args->height, "Primary image height")->capture_default_str()->check(CLI::Range(1u, 16384u));
  cmd->add_option("--threads", args->threads, "Worker threads (0 = every core)")->capture_default_str();
  cmd->add_option("--max-depth", args->build.max_depth, "Octree max depth (0 = automatic)")->check(CLI::Range(0u, kMaxDepthLimit));
  cmd->add_option("--leaf-size", args->build.leaf_size, "Octree leaf size (0 = automatic)");
  cmd->callback([args, cmd] {
    // The GPU backends join the default set where there is a device; otherwise bench says why not.
    if (cmd->count("--backends") == 0) {
      std::string why;
      if (backend_available(Backend::CudaOctree, &why)) args->backends += ",cuda-octree,cuda-bvh,cuda-bvh-persistent";
      else note("cuda-octree and cuda-bvh are not measured: " + why);
    }
    run_bench(*args);
  });
}

}  // namespace octrace::cli
