// Embree as a backend: its answers must be the brute force's up to Embree's own float
// rounding (a different, float32 watertight test), so this checks our integration -- ray and
// hit conversion, tmin/tmax, packets, streams, occlusion -- not Embree -- in every
// configuration `octrace bench` may pick (embree-best).
#include <set>

#include "helpers.h"

namespace octrace::test {
namespace {

void expect_close_to_brute_force(const Accelerator& accel, const std::vector<Ray>& rays, const std::vector<Hit>& ref) {
  for (Query q : {Query::Closest, Query::Any}) {
    std::vector<Hit> hits(rays.size());
    accel.trace(rays.data(), hits.data(), rays.size(), {q, 0});
    size_t differ = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      const bool same_status = hits[i].hit() == ref[i].hit();
      const bool same_t = q == Query::Any || !ref[i].hit() || std::fabs(hits[i].t - ref[i].t) <= 1e-5f * (1.0f + std::fabs(ref[i].t));
      differ += !(same_status && same_t);
    }
    // Embree's float32 test may round the other way on a ray through an edge or vertex.
    EXPECT_LE(differ, rays.size() / 2000) << accel.name() << (q == Query::Any ? " any" : " closest") << ": " << differ << " of "
                                          << rays.size() << " rays differ";
  }
}

TEST(PropertyEmbree, AgreesWithBruteForce) {
  if (!backend_available(Backend::Embree)) GTEST_SKIP() << "built without Embree";
  const Mesh blob = make_procedural_scene({20000, 2});
  const Mesh soup = random_soup(2000, 3);
  for (const Mesh* mesh : {&blob, &soup}) {
    // 20001 rays: the last packet and stream are partial.
    const auto rays = random_rays(*mesh, 20001, mesh == &blob ? 4 : 5);
    const auto ref = brute_force_answers(triangles_of(*mesh), rays);
    for (Backend b : {Backend::Embree, Backend::Embree8}) expect_close_to_brute_force(*make_accelerator(b, *mesh), rays, ref);
    for (const auto& accel : make_embree_accelerators(*mesh, all_embree_configs())) expect_close_to_brute_force(*accel, rays, ref);
  }
}

TEST(PropertyEmbree, ConfigurationsAreNamedOnce) {
  const auto configs = all_embree_configs();
  EXPECT_EQ(configs.size(), 96u);  // 2 scene flags x 2 qualities x (4 ray and packet calls + 2 streams x 5 sizes x 2 flags)
  std::set<std::string> names;
  for (const EmbreeConfig& c : configs) {
    const std::string name = embree_config_name(c);
    EXPECT_TRUE(names.insert(name).second) << name;
    EmbreeConfig back;
    ASSERT_TRUE(parse_embree_config(name, back)) << name;
    EXPECT_EQ(embree_config_name(back), name);
  }
  EXPECT_TRUE(names.count("embree-default-medium-1Mx64-coherent"));
  EXPECT_TRUE(names.count("embree-robust-high-Npx16384"));
  EXPECT_TRUE(names.count("embree-robust-high-8"));
  EmbreeConfig unused;
  EXPECT_FALSE(parse_embree_config("embree-robust-high-8-coherent", unused));  // the flag is for streams
  EXPECT_FALSE(parse_embree_config("embree-fast", unused));
  EXPECT_FALSE(parse_embree_config("embree-robust-high-1M", unused));  // a stream names its size
}

}  // namespace
}  // namespace octrace::test
