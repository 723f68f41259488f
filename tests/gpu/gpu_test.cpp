// The GPU backends against the CPU, ray by ray (ctest label `gpu`): the same nearest hit, bit
// for bit, and for any-hit a hit on exactly the same rays (which hit may differ: the CPU's lanes
// take eight triangles at a time), for the octree kernel, the BVH kernel and its persistent-
// threads form, on random, hard (axis-parallel, through leaf faces, edges and corners, grazing,
// from inside) and Stanford-mesh rays. Without a CUDA device the whole program reports itself
// skipped (exit code 77, ctest's SKIP_RETURN_CODE), never passed.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "backends/cuda_backend.h"
#include "hard_rays.h"
#include "helpers.h"
#include "render/camera.h"

namespace octrace::test {
namespace {

const char* const kGpuBackends[] = {"cuda-octree", "cuda-bvh", "cuda-bvh-persistent"};

void expect_gpu_matches_cpu(const Mesh& mesh, const std::vector<Ray>& rays, const std::string& label, const int32_t* skip = nullptr) {
  const auto cpu = make_accelerator(Backend::Octree, mesh);
  for (const char* name : kGpuBackends) {
    const auto gpu = make_accelerator(name, mesh);
    for (const Query q : {Query::Closest, Query::Any}) {
      TraceOptions options{q, 0};
      options.skip_prims = skip;
      std::vector<Hit> want(rays.size()), got(rays.size());
      cpu->trace(rays.data(), want.data(), rays.size(), options);
      gpu->trace(rays.data(), got.data(), rays.size(), options);
      size_t wrong = 0, hits = 0;
      for (size_t i = 0; i < rays.size(); ++i) {
        hits += want[i].hit();
        const bool same = q == Query::Closest ? std::memcmp(&want[i], &got[i], sizeof(Hit)) == 0
                                              : want[i].hit() == got[i].hit() && (!got[i].hit() || (got[i].t >= rays[i].tmin && got[i].t <= rays[i].tmax));
        if (!same && ++wrong <= 5)
          ADD_FAILURE() << label << ", " << name << (q == Query::Any ? " any" : " closest") << ", ray " << i << ": cpu prim " << want[i].prim
                        << " t " << want[i].t << ", gpu prim " << got[i].prim << " t " << got[i].t;
      }
      EXPECT_EQ(wrong, 0u) << label << ", " << name;
      EXPECT_GT(hits, rays.size() / 20) << label << ": too few hits to exercise the kernels";
    }
  }
}

TEST(Gpu, RandomSoupWithDegenerates) {
  Mesh mesh = random_soup(4000, 71);
  add_degenerates(mesh, 300, 72);
  expect_gpu_matches_cpu(mesh, random_rays(mesh, 50000, 73), "soup, random rays");
  const Octree o = build_octree(mesh);
  expect_gpu_matches_cpu(mesh, hard_rays(mesh, o, 30000, 74), "soup, hard rays");
}

// Rays from points of the triangles at tmin = 0, each skipping its own (TraceOptions::skip_prims).
TEST(Gpu, RaysThatSkipTheirSurface) {
  const Mesh mesh = make_procedural_scene({50000, 2});
  std::vector<Ray> rays;
  std::vector<int32_t> skip;
  for (uint32_t i = 0; i < 40000; ++i) {
    const uint32_t p = (i * 2654435761u) % static_cast<uint32_t>(mesh.triangle_count());
    const Triangle t = mesh.triangle(p);
    rays.push_back({(t.v0 + t.v1 + t.v2) * (1.0f / 3.0f), 0.0f, {std::sin(1.0f * i), std::cos(1.3f * i), std::sin(0.7f * i + 2.0f)}, kInf});
    skip.push_back(i % 9 == 0 ? kNoSkip : static_cast<int32_t>(p));
  }
  expect_gpu_matches_cpu(mesh, rays, "rays leaving the surface, skipping it", skip.data());
}

TEST(Gpu, BuiltInScene) {
  const Mesh mesh = make_procedural_scene({50000, 1});
  expect_gpu_matches_cpu(mesh, random_rays(mesh, 50000, 75), "built-in scene");
}

TEST(Gpu, StanfordMeshes) {
  for (const char* file : {"bun_zipper_le.ply", "dragon_vrip_le.ply"}) {
    const std::string path = mesh_path(file);
    if (!std::filesystem::exists(path)) {
      std::printf("%s not found: skipped\n", path.c_str());
      continue;
    }
    const Mesh mesh = load_mesh(path);
    Vec3 lo, hi;
    mesh.bounds(lo, hi);
    const std::vector<Ray> primary = primary_rays(frame_box(lo, hi, 40.0f, 256, 256));
    expect_gpu_matches_cpu(mesh, primary, std::string(file) + ", primary rays");
    expect_gpu_matches_cpu(mesh, random_rays(mesh, 30000, 76), std::string(file) + ", random rays");
  }
}

TEST(Gpu, EmptyBatchAndBadLaunch) {
  const Mesh mesh = random_soup(100, 77);
  const auto gpu = make_accelerator("cuda-octree", mesh);
  std::vector<Hit> none;
  gpu->trace(nullptr, none.data(), 0, {});
  CudaLaunch bad;
  bad.block = 48;  // not a multiple of the warp
  EXPECT_THROW(make_cuda_accelerator(Backend::CudaOctree, mesh, {}, bad), Error);
}

}  // namespace
}  // namespace octrace::test

int main(int argc, char** argv) {
  std::string why;
  if (!octrace::cuda_available(&why)) {
    std::printf("GPU tests skipped: %s\n", why.c_str());
    return 77;
  }
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
