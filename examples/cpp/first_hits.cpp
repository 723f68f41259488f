// Loads a mesh, casts a row of rays across it, prints what each ray hits: octrace as a library.
#include <octrace/error.h>
#include <octrace/scene.h>

#include <cstdio>
#include <vector>

int main(int argc, char** argv) try {
  if (argc < 2) return std::fprintf(stderr, "usage: first_hits MESH\n"), 2;
  octrace::Scene scene = octrace::Scene::load(argv[1]);
  octrace::Vec3 lo, hi;
  scene.mesh().bounds(lo, hi);
  std::vector<octrace::Ray> rays;  // down the z axis, across the mesh's middle
  for (int i = 0; i < 8; ++i)
    rays.push_back({{lo.x + (hi.x - lo.x) * (i + 0.5f) / 8, (lo.y + hi.y) / 2, hi.z + 1}, 0, {0, 0, -1}, octrace::kInf});
  std::vector<float> t(rays.size());
  std::vector<uint32_t> face(rays.size());
  scene.cast_rays({rays.data(), rays.size()}, {t.data(), nullptr, face.data()});
  for (size_t i = 0; i < rays.size(); ++i)
    if (face[i] == octrace::kInvalidId) std::printf("ray %zu: miss\n", i);
    else std::printf("ray %zu: face %u at t = %g\n", i, face[i], t[i]);
  return 0;
} catch (const octrace::Error& e) {
  return std::fprintf(stderr, "%s\n", e.what()), 1;
}
