// The built-in scene: deterministic, the size asked for, closed.
#include <gtest/gtest.h>

#include <map>

#include "octrace/error.h"
#include "octrace/mesh.h"

namespace octrace {
namespace {

TEST(Procedural, DeterministicSizedAndClosed) {
  const Mesh a = make_procedural_scene({50000, 4}), b = make_procedural_scene({50000, 4}), c = make_procedural_scene({50000, 5});
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_NE(a.positions, c.positions);
  EXPECT_NEAR(static_cast<double>(a.triangle_count()), 50000.0, 2500.0);
  // Closed and consistently oriented: every directed edge appears once, its reverse once.
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (size_t t = 0; t < a.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) ++edges[{a.indices[3 * t + k], a.indices[3 * t + (k + 1) % 3]}];
  for (const auto& [e, n] : edges) {
    ASSERT_EQ(n, 1);
    ASSERT_EQ(edges.count({e.second, e.first}), 1u);
  }
}

TEST(Procedural, RefusesSizesOutOfRange) {
  EXPECT_THROW(make_procedural_scene({100, 1}), Error);
  EXPECT_THROW(make_procedural_scene({20000000, 1}), Error);
}

}  // namespace
}  // namespace octrace
