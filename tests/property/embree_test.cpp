// Embree as a backend: its answers must be the brute force's up to Embree's own float
// rounding (a different, float32 watertight test), so this checks our integration -- ray and
// hit conversion, tmin/tmax, packets, occlusion -- not Embree.
#include "helpers.h"

namespace octrace::test {
namespace {

void expect_close_to_brute_force(Backend b, const Mesh& mesh, const std::vector<Ray>& rays) {
  const auto accel = make_accelerator(b, mesh);
  const auto ref = brute_force_answers(triangles_of(mesh), rays);
  for (Query q : {Query::Closest, Query::Any}) {
    std::vector<Hit> hits(rays.size());
    accel->trace(rays.data(), hits.data(), rays.size(), {q, 0});
    size_t differ = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      const bool same_status = hits[i].hit() == ref[i].hit();
      const bool same_t = q == Query::Any || !ref[i].hit() || std::fabs(hits[i].t - ref[i].t) <= 1e-5f * (1.0f + std::fabs(ref[i].t));
      differ += !(same_status && same_t);
    }
    // Embree's float32 test may round the other way on a ray through an edge or vertex.
    EXPECT_LE(differ, rays.size() / 2000) << backend_name(b) << (q == Query::Any ? " any" : " closest") << ": " << differ << " of "
                                          << rays.size() << " rays differ";
  }
}

TEST(PropertyEmbree, AgreesWithBruteForce) {
  if (!backend_available(Backend::Embree)) GTEST_SKIP() << "built without Embree";
  const Mesh blob = make_procedural_scene({20000, 2});
  Mesh soup = random_soup(2000, 3);
  for (Backend b : {Backend::Embree, Backend::Embree8}) {
    expect_close_to_brute_force(b, blob, random_rays(blob, 20000, 4));
    expect_close_to_brute_force(b, soup, random_rays(soup, 20000, 5));
  }
}

}  // namespace
}  // namespace octrace::test
