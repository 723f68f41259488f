// octrace bench [MESH...]: every backend on the same rays, answers checked ray by ray against
// the octree's before any number is printed, repetitions alternating backends, medians.
#include <fmt/core.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <sstream>
#include <unistd.h>

#include "bench_report.h"
#include "io/file_bytes.h"
#include "io/image.h"
#include "commands.h"
#include "common.h"
#include "octrace/device/brute_force.h"
#include "octrace/error.h"
#include "render/camera.h"
#include "render/workloads.h"

namespace octrace::cli {

namespace {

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

bool same_hit(const Hit& a, const Hit& b) { return a.prim == b.prim && a.t == b.t && a.u == b.u && a.v == b.v; }

/// Embree's float test may round the other way on a ray through an edge: it agrees when the
/// hit status is the same and t is within 1e-5 relative (any-hit: the status alone).
bool close_hit(const Hit& a, const Hit& b, Query q) {
  if (a.hit() != b.hit()) return false;
  return q == Query::Any || !a.hit() || std::fabs(a.t - b.t) <= 1e-5f * (1.0f + std::fabs(b.t));
}

/// Compares a backend's answers with the octree's. Exact backends must agree bit for bit; a
/// disagreement with Embree is settled by brute force, and the octree must be the one right.
/// Returns the number of rays on which the backend differs from the (verified) octree.
uint64_t verify(const Mesh& mesh, const Workload& w, const std::vector<Hit>& octree, const std::vector<Hit>& other, Backend b) {
  // Any-hit answers may name different triangles: only the status must agree.
  const bool exact = b == Backend::Bvh;
  std::vector<size_t> differ;
  for (size_t i = 0; i < octree.size(); ++i) {
    const bool agree = w.query == Query::Any ? octree[i].hit() == other[i].hit()
                                             : (exact ? same_hit(octree[i], other[i]) : close_hit(other[i], octree[i], w.query));
    if (!agree) differ.push_back(i);
  }
  if (differ.empty()) return 0;
  const std::vector<Triangle> tris = mesh.triangles();
  const size_t settle = std::min<size_t>(differ.size(), 256);
  for (size_t k = 0; k < settle; ++k) {
    const size_t i = differ[k];
    const Hit ref = trace_brute_force(tris.data(), static_cast<uint32_t>(tris.size()), w.rays[i]);
    const bool octree_right = w.query == Query::Closest ? same_hit(ref, octree[i]) : ref.hit() == octree[i].hit();
    if (!octree_right || exact)
      throw Error(fmt::format("{} {}: ray {} differs: octree prim {} t {}, {} prim {} t {}, brute force prim {} t {}", mesh.name, w.name, i,
                              octree[i].prim, octree[i].t, backend_name(b), other[i].prim, other[i].t, ref.prim, ref.t));
  }
  if (differ.size() > settle && differ.size() > octree.size() / 1000)
    throw Error(fmt::format("{} {}: {} differs from the octree on {} of {} rays", mesh.name, w.name, backend_name(b), differ.size(), octree.size()));
  return differ.size();
}

struct Args {
  std::vector<std::string> meshes;
  std::string backends = "octree,bvh,embree,embree8", workloads = "primary,shadow,ao,diffuse", json, plot;
  uint32_t repeat = 5, width = 1024, height = 1024;
  unsigned threads = 0;
  OctreeOptions build;
};

void run_bench(const Args& args) {
  if (!args.json.empty()) io::check_writable(args.json);
  if (!args.plot.empty()) io::check_image_path(args.plot);
  std::vector<Backend> backends;
  for (const auto& name : split_list(args.backends)) {
    const Backend b = parse_backend(name);
    if (b != Backend::Octree) backends.push_back(b);
  }
  backends.insert(backends.begin(), Backend::Octree);  // the reference, always measured first
  const std::vector<std::string> workload_names = split_list(args.workloads);
  for (const auto& w : workload_names)
    if (!is_workload_name(w)) throw Error("unknown workload '" + w + "' (choose primary, shadow, ao or diffuse)");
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
    std::vector<std::unique_ptr<Accelerator>> accels;
    std::vector<double> build_ms;
    for (Backend b : backends) {
      note(fmt::format("{}: building {}...", label, backend_name(b)));
      Stopwatch clock;
      accels.push_back(make_accelerator(b, mesh, scene.build));
      build_ms.push_back(clock.ms());
    }
    const Octree& octree = *accels[0]->octree();
    meshes.push_back({label, mesh.triangle_count(), octree.stats.leaves_unbalanced, count_leaves_2to1(mesh, scene.build), octree.leaf_count()});

    Vec3 lo, hi;
    mesh.bounds(lo, hi);
    const Camera cam = frame_box(lo, hi, 40.0f, args.width, args.height);
    const std::vector<Ray> primary = primary_rays(cam);
    std::vector<Hit> primary_hits(primary.size());
    accels[0]->trace(primary.data(), primary_hits.data(), primary.size(), base);

    for (const auto& wname : workload_names) {
      const Workload w = make_workload(wname, mesh, primary, primary_hits, cam.eye);
      const TraceOptions options{w.query, args.threads};
      const size_t n = w.rays.size();
      // Answers first, checked against the octree's, before any timing.
      std::vector<std::vector<Hit>> hits(backends.size(), std::vector<Hit>(n));
      std::vector<uint64_t> disagree(backends.size(), 0);
      for (size_t k = 0; k < backends.size(); ++k) {
        accels[k]->trace(w.rays.data(), hits[k].data(), n, options);
        if (k > 0) disagree[k] = verify(mesh, w, hits[0], hits[k], backends[k]);
      }
      // Repetitions, alternating backends (a different one first each round), medians.
      std::vector<std::vector<double>> times(backends.size());
      std::vector<Hit> scratch(n);
      note(fmt::format("{}: {} ({} rays): timing {} backends x {} repetitions...", label, wname, n, backends.size(), args.repeat));
      for (uint32_t r = 0; r < args.repeat; ++r)
        for (size_t j = 0; j < backends.size(); ++j) {
          const size_t k = (j + r) % backends.size();
          Stopwatch clock;
          accels[k]->trace(w.rays.data(), scratch.data(), n, options);
          times[k].push_back(clock.ms());
        }
      for (size_t k = 0; k < backends.size(); ++k) {
        BenchRecord rec;
        rec.mesh = label;
        rec.triangles = mesh.triangle_count();
        rec.backend = backend_name(backends[k]);
        rec.workload = wname;
        rec.rays = n;
        for (const Hit& h : hits[k]) rec.hits += h.hit();
        rec.build_ms = build_ms[k];
        rec.build_stages = accels[k]->build_ms();
        std::sort(times[k].begin(), times[k].end());
        rec.trace_ms = times[k][times[k].size() / 2];
        rec.trace_ms_min = times[k].front();
        rec.trace_ms_max = times[k].back();
        rec.mrays_per_s = rec.trace_ms > 0 ? n / (rec.trace_ms * 1e3) : 0;
        rec.memory = accels[k]->memory();
        rec.disagreements = disagree[k];
        std::vector<RayStats> stats(n);
        if (accels[k]->trace(w.rays.data(), scratch.data(), n, options, stats.data())) {  // untimed, counting
          rec.counted = true;
          for (const RayStats& s : stats) {
            rec.cells_per_ray += s.cells;
            rec.tris_per_ray += s.tris;
          }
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
  cmd->add_option("--backends", args->backends, "Comma-separated: octree,bvh,embree,embree8")->capture_default_str();
  cmd->add_option("--workloads", args->workloads, "Comma-separated: primary,shadow,ao,diffuse")->capture_default_str();
  cmd->add_option("--json", args->json, "Write the records as a JSON list");
  cmd->add_option("--plot", args->plot, "Draw Mrays/s per backend and workload as a bar chart (PNG)");
  cmd->add_option("--repeat", args->repeat, "Timed repetitions per backend (median reported)")->capture_default_str()->check(CLI::Range(1u, 1000u));
  cmd->add_option("--width", args->width, "Primary image width")->capture_default_str()->check(CLI::Range(1u, 16384u));
  cmd->add_option("--height", args->height, "Primary image height")->capture_default_str()->check(CLI::Range(1u, 16384u));
  cmd->add_option("--threads", args->threads, "Worker threads (0 = every core)")->capture_default_str();
  cmd->add_option("--max-depth", args->build.max_depth, "Octree max depth (0 = automatic)")->check(CLI::Range(0u, kMaxDepthLimit));
  cmd->add_option("--leaf-size", args->build.leaf_size, "Octree leaf size (0 = automatic)");
  cmd->callback([args] { run_bench(*args); });
}

}  // namespace octrace::cli
