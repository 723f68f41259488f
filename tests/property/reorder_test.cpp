// TraceOptions::reorder (src/cpu/ray_sort.h): the rays traced sorted by origin and direction
// give every ray the answer and the counts it gets traced as given, for both queries and both
// of our traversals, with invalid rays and rays from non-finite origins mixed in; the order
// itself is a stable permutation sorted by its key.
#include <algorithm>
#include <random>

#include "cpu/ray_sort.h"
#include "helpers.h"
#include "octrace/device/octree_view.h"

namespace octrace::test {
namespace {

std::vector<Ray> shuffled_rays_with_odd_ones(const Mesh& mesh, size_t count, uint32_t seed) {
  std::vector<Ray> rays = random_rays(mesh, count, seed);
  std::mt19937 rng(seed);
  std::shuffle(rays.begin(), rays.end(), rng);
  for (size_t i = 0; i < rays.size(); i += 97) rays[i].org.x = i % 2 ? NAN : INFINITY;  // invalid: a documented miss
  for (size_t i = 13; i < rays.size(); i += 101) rays[i].dir = {0, 0, 0};
  return rays;
}

TEST(PropertyReorder, SameAnswersAndCountsAsGiven) {
  Mesh mesh = random_soup(3000, 21);
  add_degenerates(mesh, 200, 22);
  const std::vector<Ray> rays = shuffled_rays_with_odd_ones(mesh, 20000, 23);
  for (const Backend backend : {Backend::Octree, Backend::Bvh}) {
    const auto accel = make_accelerator(backend, mesh);
    for (const Query q : {Query::Closest, Query::Any}) {
      TraceOptions given{q, 2};
      TraceOptions sorted = given;
      sorted.reorder = true;
      std::vector<Hit> a(rays.size()), b(rays.size());
      std::vector<RayStats> sa(rays.size()), sb(rays.size());
      accel->trace(rays.data(), a.data(), rays.size(), given, sa.data());
      accel->trace(rays.data(), b.data(), rays.size(), sorted, sb.data());
      size_t wrong = 0, hits = 0;
      for (size_t i = 0; i < rays.size(); ++i) {
        hits += a[i].hit();
        const bool same = std::memcmp(&a[i], &b[i], sizeof(Hit)) == 0 && sa[i].cells == sb[i].cells && sa[i].tris == sb[i].tris;
        if (!same && ++wrong <= 5) ADD_FAILURE() << backend_name(backend) << " ray " << i << ": prim " << a[i].prim << " vs " << b[i].prim;
      }
      EXPECT_EQ(wrong, 0u) << backend_name(backend) << (q == Query::Any ? " any" : " closest");
      EXPECT_GT(hits, rays.size() / 10);
    }
  }
}

TEST(Reorder, OrderIsAStablePermutationByOriginAndOctant) {
  const Mesh mesh = random_soup(100, 24);
  const std::vector<Ray> rays = shuffled_rays_with_odd_ones(mesh, 5000, 25);
  const std::vector<uint32_t> order = coherent_order(rays.data(), rays.size());
  std::vector<uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (uint32_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], i);
  // Non-finite origins first, and neighbors in the order are near: the mean distance between
  // consecutive finite origins is far below that of the shuffled input.
  size_t non_finite = 0;
  while (non_finite < order.size() && !is_finite(rays[order[non_finite]].org)) ++non_finite;
  for (size_t j = non_finite; j < order.size(); ++j) ASSERT_TRUE(is_finite(rays[order[j]].org)) << j;
  auto mean_step = [&](auto index) {
    double sum = 0;
    size_t n = 0;
    for (size_t j = non_finite + 1; j < order.size(); ++j) {
      const Ray &p = rays[index(j - 1)], &r = rays[index(j)];
      if (!is_finite(p.org) || !is_finite(r.org)) continue;
      sum += std::sqrt(dot(r.org - p.org, r.org - p.org));
      ++n;
    }
    return sum / std::max<size_t>(n, 1);
  };
  const double as_sorted = mean_step([&](size_t j) { return order[j]; }), as_given = mean_step([](size_t j) { return j; });
  EXPECT_LT(as_sorted, as_given / 4) << as_sorted << " vs " << as_given;
  // Stable: rays with one origin and one octant keep their order.
  std::vector<Ray> same(5000, rays[1]);
  const std::vector<uint32_t> kept = coherent_order(same.data(), same.size());
  for (uint32_t j = 0; j < kept.size(); ++j) ASSERT_EQ(kept[j], j);
}

}  // namespace
}  // namespace octrace::test
