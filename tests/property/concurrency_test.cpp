// Many threads querying one scene give the answers one thread gives, and tracing never
// changes the scene (its arrays are byte-identical before and after).
#include <thread>

#include "helpers.h"

namespace octrace::test {
namespace {

template <class T>
uint64_t fingerprint(const LargeArray<T>& v) {  // FNV-1a over the bytes
  uint64_t h = 1469598103934665603ull;
  const auto* p = reinterpret_cast<const unsigned char*>(v.data());
  for (size_t i = 0; i < v.size() * sizeof(T); ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

TEST(PropertyConcurrency, ThreadsAgreeAndTheSceneStaysImmutable) {
  const Mesh mesh = make_procedural_scene({20000, 5});
  const auto rays = random_rays(mesh, 20000, 6);
  for (Backend b : available_backends()) {
    const auto accel = make_accelerator(b, mesh);
    const Octree* o = accel->octree();
    const uint64_t before = o ? fingerprint(o->cells()) ^ fingerprint(o->triangles()) ^ fingerprint(o->cube_map()) : 0;
    std::vector<Hit> one(rays.size());
    accel->trace(rays.data(), one.data(), rays.size(), {Query::Closest, 1});
    // Eight callers at once, each over all rays with its own thread pool of three.
    std::vector<std::vector<Hit>> many(8, std::vector<Hit>(rays.size()));
    std::vector<std::thread> callers;
    for (auto& out : many) callers.emplace_back([&] { accel->trace(rays.data(), out.data(), rays.size(), {Query::Closest, 3}); });
    for (auto& t : callers) t.join();
    for (const auto& out : many)
      for (size_t i = 0; i < rays.size(); ++i) {
        ASSERT_EQ(out[i].prim, one[i].prim) << backend_name(b) << " ray " << i;
        ASSERT_EQ(out[i].t, one[i].t) << backend_name(b) << " ray " << i;
      }
    if (o) {
      EXPECT_EQ(before, fingerprint(o->cells()) ^ fingerprint(o->triangles()) ^ fingerprint(o->cube_map()));
    }
  }
}

}  // namespace
}  // namespace octrace::test
