// Google Benchmark micro cases of the walk's pieces (they report; they assert nothing): the
// triangle test, the exit-face step, the neighbor step, one leaf visit, one leaf's triangles in
// lanes, and the BVH's full traversal, as this file compiles them: for this machine's CPU alone
// (-march=native, in a namespace of its own: CMakeLists.txt); then, for every set of kernels this
// CPU runs (src/cpu/kernels.h), a lane's worth of rays set up at once and the full walk, in
// lanes and ray by ray. Scene: the Stanford bunny when ../shared/meshes has it, the built-in
// scene (100k triangles) otherwise.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "cpu/host_leaf.h"
#include "cpu/kernels.h"
#include "octrace/bvh.h"
#include "octrace/device/traverse_bvh.h"
#include "octrace/device/traverse_octree.h"
#include "octrace/octree.h"
#include "render/camera.h"

namespace octrace {
namespace {

struct Fixture {
  Mesh mesh;
  std::vector<Triangle> tris;  // the mesh's, for the one-triangle test
  Octree octree;
  Bvh bvh;
  std::vector<Ray> rays;  // primary rays of a 512x512 frame
  Fixture() {
    const std::string bunny = std::string(OCTRACE_MESH_DIR) + "/bun_zipper_le.ply";
    mesh = std::filesystem::exists(bunny) ? load_mesh(bunny) : make_procedural_scene({100000, 1});
    tris = mesh.triangles();
    octree = build_octree(mesh);
    bvh = build_bvh(mesh);
    Vec3 lo, hi;
    mesh.bounds(lo, hi);
    rays = primary_rays(frame_box(lo, hi, 40.0f, 512, 512));
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

void BM_TriangleTest(benchmark::State& state) {
  const Fixture& f = fixture();
  const RayShear shear = make_shear(f.rays[f.rays.size() / 2]);
  size_t i = 0;
  for (auto _ : state) {
    Nearest h;
    benchmark::DoNotOptimize(intersect(shear, f.tris[i], 0.0f, kInf, h));
    benchmark::DoNotOptimize(h);
    i = i + 1 == f.tris.size() ? 0 : i + 1;
  }
  state.SetItemsProcessed(state.iterations());
}

/// (walk ray, leaf) pairs the walk really meets: the first leaf of each primary ray.
struct StepCase {
  WalkRay w;
  uint32_t address;
};
std::vector<StepCase> step_cases(const Fixture& f) {
  std::vector<StepCase> cases;
  const OctreeView v = f.octree.view();
  for (size_t i = 0; i < f.rays.size(); i += 7) {
    const WalkRay w = start_walk(v, f.rays[i]);
    if (w.cell != kNoCell) cases.push_back({w, w.cell});
  }
  return cases;
}

void BM_ExitFaceStep(benchmark::State& state) {
  const Fixture& f = fixture();
  const auto cases = step_cases(f);
  size_t i = 0;
  for (auto _ : state) {
    const StepCase& c = cases[i];
    const uint32_t* rec = f.octree.cells().data() + c.address;
    benchmark::DoNotOptimize(HostLeaf::exit(c.w, record_box(rec), kInf));
    i = i + 1 == cases.size() ? 0 : i + 1;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_NeighborStep(benchmark::State& state) {
  const Fixture& f = fixture();
  const auto cases = step_cases(f);
  std::vector<LeafExit> exits;
  auto box_of = [&](const StepCase& c) { return record_box(f.octree.cells().data() + c.address); };
  for (const auto& c : cases) exits.push_back(HostLeaf::exit(c.w, box_of(c), kInf));
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(next_leaf(f.octree.cells().data() + cases[i].address, exits[i], cases[i].w, box_of(cases[i])));
    i = i + 1 == cases.size() ? 0 : i + 1;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_LeafVisit(benchmark::State& state) {
  const Fixture& f = fixture();
  const auto cases = step_cases(f);
  const OctreeView v = f.octree.view();
  size_t i = 0, tris = 0;
  for (auto _ : state) {
    const StepCase& c = cases[i];
    const Ray& ray = f.rays[0];
    const RayShear shear = make_shear(ray);
    const uint32_t* rec = v.cells + c.address;
    Nearest best;
    NoStats none;
    intersect_each<Query::Closest>(shear, v.leaf_triangles(rec), ray, best, none);
    tris += rec[cell::kTriCount];
    const LeafBox box = record_box(rec);
    const LeafExit e = HostLeaf::exit(c.w, box, kInf);
    benchmark::DoNotOptimize(next_leaf(rec, e, c.w, box));
    benchmark::DoNotOptimize(best);
    i = i + 1 == cases.size() ? 0 : i + 1;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["tris_per_leaf"] = benchmark::Counter(static_cast<double>(tris) / state.iterations());
}

/// The triangles of one non-empty leaf at a time, in triangle lanes (src/cpu/triangle_lanes.h).
void BM_LeafTriangles(benchmark::State& state) {
  const Fixture& f = fixture();
  const OctreeView v = f.octree.view();
  std::vector<uint32_t> leaves;
  for (uint32_t address : f.octree.leaf_cells())
    if (v.cells[address + cell::kTriCount] > 0) leaves.push_back(address);
  const RayShear shear = make_shear(f.rays[f.rays.size() / 2]);
  size_t i = 0, tris = 0;
  NoStats none;
  for (auto _ : state) {
    const uint32_t* rec = v.cells + leaves[i];
    Nearest best;
    benchmark::DoNotOptimize(HostLeaf::triangles<Query::Closest>(shear, v.leaf_triangles(rec), f.rays[0], best, none));
    tris += rec[cell::kTriCount];
    i = i + 1 == leaves.size() ? 0 : i + 1;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["tris_per_leaf"] = benchmark::Counter(static_cast<double>(tris) / state.iterations());
}

/// Rays set up for the walk in one set's lanes at once (start_lanes.h).
void start_lanes(benchmark::State& state, const Kernels* k) {
  const Fixture& f = fixture();
  const OctreeView v = f.octree.view();
  const auto n = static_cast<uint32_t>(k->lanes);
  size_t i = 0;
  for (auto _ : state) {
    WalkRay w[16];
    uint32_t guess = 0;
    k->start_lanes(v, f.rays.data() + i, n, w, guess);
    benchmark::DoNotOptimize(w);
    i = i + 2 * n > f.rays.size() ? 0 : i + n;
  }
  state.SetItemsProcessed(n * state.iterations());
}

/// The whole frame through one set's octree walk, in its lanes or ray by ray, one thread.
void full_walk(benchmark::State& state, const Kernels* k, bool in_lanes) {
  const Fixture& f = fixture();
  const OctreeView v = f.octree.view();
  std::vector<Hit> hits(f.rays.size());
  std::vector<RayStats> stats(f.rays.size());
  for (auto _ : state) k->octree(v, Query::Closest, in_lanes, f.rays.data(), nullptr, hits.data(), stats.data(), 0, f.rays.size());
  uint64_t cells = 0, tris = 0;
  for (const RayStats& s : stats) cells += s.cells, tris += s.tris;
  const double rays = static_cast<double>(f.rays.size());
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * f.rays.size()));
  state.counters["rays/s"] = benchmark::Counter(rays * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["cells_per_ray"] = benchmark::Counter(cells / rays);
  state.counters["tris_per_ray"] = benchmark::Counter(tris / rays);
}

/// The cases of every set of kernels this CPU runs, named after it.
void register_kernel_cases() {
  for (const Kernels* k : runnable_kernels()) {
    const std::string name = k->name;
    if (k->lanes) {
      benchmark::RegisterBenchmark(("BM_StartLanes/" + name).c_str(), start_lanes, k);
      benchmark::RegisterBenchmark(("BM_FullWalkLanes/" + name).c_str(), full_walk, k, true)->Unit(benchmark::kMillisecond);
    }
    benchmark::RegisterBenchmark(("BM_FullWalkOneRay/" + name).c_str(), full_walk, k, false)->Unit(benchmark::kMillisecond);
  }
}

template <class Trace>
void full_trace(benchmark::State& state, Trace trace) {
  const Fixture& f = fixture();
  uint64_t cells = 0, tris = 0, rays = 0;
  size_t i = 0;
  for (auto _ : state) {
    RayStats s;
    benchmark::DoNotOptimize(trace(f.rays[i], s));
    cells += s.cells;
    tris += s.tris;
    ++rays;
    i = i + 1 == f.rays.size() ? 0 : i + 1;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["rays/s"] = benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
  state.counters["cells_per_ray"] = benchmark::Counter(static_cast<double>(cells) / rays);
  state.counters["tris_per_ray"] = benchmark::Counter(static_cast<double>(tris) / rays);
}

/// The one-ray walk as this file compiles it (for this machine: OCTRACE_ISA=isa_micro, CMakeLists.txt).
void BM_FullWalkOctree(benchmark::State& state) {
  const OctreeView v = fixture().octree.view();
  full_trace(state, [&](const Ray& r, RayStats& s) { return trace_octree<Query::Closest, RayStats, HostLeaf>(v, r, s); });
}

void BM_FullTraversalBvh(benchmark::State& state) {
  const BvhView v = fixture().bvh.view();
  full_trace(state, [&](const Ray& r, RayStats& s) { return trace_bvh<Query::Closest>(v, r, s); });
}

BENCHMARK(BM_TriangleTest);
BENCHMARK(BM_ExitFaceStep);
BENCHMARK(BM_NeighborStep);
BENCHMARK(BM_LeafVisit);
BENCHMARK(BM_LeafTriangles);
BENCHMARK(BM_FullWalkOctree);
BENCHMARK(BM_FullTraversalBvh);

}  // namespace
}  // namespace octrace

int main(int argc, char** argv) {
  octrace::register_kernel_cases();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
