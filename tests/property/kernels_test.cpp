// Every set of kernels this CPU runs (src/cpu/kernels.h: x86-64, AVX2, AVX-512) answers as the
// brute force, ray by ray and bit for bit: the octree in lanes and ray by ray, the BVH, and the
// brute force of each set itself, on random, degenerate and hard rays (along cell faces and
// axes, from inside), for nearest and any hit, and with skipped triangles. trace() runs one of
// these sets; the other property tests check it through the accelerators.
#include "cpu/kernels.h"
#include "hard_rays.h"
#include "helpers.h"
#include "octrace/bvh.h"

namespace octrace::test {
namespace {

struct Case {
  std::string name;
  Mesh mesh;
};

/// Ray i skips triangle skip[i], or none (every third ray).
std::vector<int32_t> some_skips(size_t rays, uint32_t triangles) {
  std::vector<int32_t> skip(rays);
  for (size_t i = 0; i < rays; ++i) skip[i] = i % 3 == 0 ? kNoSkip : static_cast<int32_t>((i * 2654435761u) % triangles);
  return skip;
}

void expect_hits(const std::vector<Hit>& want, const std::vector<Hit>& got, const std::vector<Ray>& rays, Query q,
                 const std::string& label) {
  size_t wrong = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const bool ok = q == Query::Closest ? std::memcmp(&want[i], &got[i], sizeof(Hit)) == 0
                                        : got[i].hit() == want[i].hit() &&
                                              (!got[i].hit() || (got[i].t >= rays[i].tmin && got[i].t <= rays[i].tmax));
    if (!ok && ++wrong <= 5)
      ADD_FAILURE() << label << ", ray " << i << ": got prim " << got[i].prim << " t " << got[i].t << ", want prim " << want[i].prim
                    << " t " << want[i].t;
  }
  EXPECT_EQ(wrong, 0u) << label << ": " << wrong << " of " << rays.size() << " rays";
}

TEST(PropertyKernels, EverySetAnswersAsTheBruteForce) {
  Mesh soup = random_soup(2500, 61);
  add_degenerates(soup, 250, 62);
  std::vector<Case> cases = {{"soup", soup}, {"grid", flat_grid(40, 63, 0.0f)}, {"built-in", make_procedural_scene({10000, 5})}};
  const std::vector<const Kernels*> sets = runnable_kernels();
  ASSERT_FALSE(sets.empty());
  EXPECT_EQ(&kernels(), sets.front()) << "trace() runs the widest set (OCTRACE_ISA unset)";
  for (const Case& c : cases) {
    const Octree octree = build_octree(c.mesh);
    const Bvh bvh = build_bvh(c.mesh);
    const std::vector<Triangle> tris = c.mesh.triangles();
    std::vector<Ray> rays = random_rays(c.mesh, 4000, 64);
    const std::vector<Ray> hard = hard_rays(c.mesh, octree, 2000, 65);
    rays.insert(rays.end(), hard.begin(), hard.end());
    const std::vector<Hit> reference = brute_force_answers(tris, rays);
    const std::vector<int32_t> skip = some_skips(rays.size(), c.mesh.triangle_count());
    const auto n = static_cast<uint32_t>(tris.size());
    for (Query q : {Query::Closest, Query::Any}) {
      // With skips, the baseline's brute force is the reference (skip_test.cpp checks it
      // against a loop that leaves the triangle out itself).
      std::vector<Hit> skipped(rays.size());
      base_kernels().brute_force(tris.data(), n, q, rays.data(), skip.data(), skipped.data(), 0, rays.size());
      for (const Kernels* k : sets) {
        const std::string label = c.name + ", " + k->name + (q == Query::Any ? ", any" : ", closest");
        for (const int32_t* s : {static_cast<const int32_t*>(nullptr), skip.data()}) {
          const std::vector<Hit>& want = s ? skipped : reference;
          const std::string with = s ? ", with skips" : "";
          std::vector<Hit> hits(rays.size());
          for (bool in_lanes : {true, false}) {
            if (in_lanes && !k->lanes) continue;
            k->octree(octree.view(), q, in_lanes, rays.data(), s, hits.data(), nullptr, 0, rays.size());
            expect_hits(want, hits, rays, q, label + (in_lanes ? ", octree lanes" : ", octree one-ray walk") + with);
          }
          k->bvh(bvh.view(), q, rays.data(), s, hits.data(), nullptr, 0, rays.size());
          expect_hits(want, hits, rays, q, label + ", bvh" + with);
          // The sets' brute forces are one loop: checked on the smaller meshes.
          if ((s && k == &base_kernels()) || tris.size() > 4000) continue;
          k->brute_force(tris.data(), n, q, rays.data(), s, hits.data(), 0, rays.size());
          expect_hits(want, hits, rays, q, label + ", brute force" + with);
        }
      }
    }
  }
}

}  // namespace
}  // namespace octrace::test
