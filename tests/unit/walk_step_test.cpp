// The host's SSE leaf step must decide exactly as the portable one the GPU runs.
#include <gtest/gtest.h>

#include <random>

#include "cpu/host_leaf.h"

namespace octrace {
namespace {

TEST(WalkStep, SseAndPortableAgreeBitForBit) {
#if OCTRACE_WALK_SSE
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::normal_distribution<float> normal;
  OctreeView view;  // only the frame matters to start_walk's direction setup
  view.leaf_count = 1;
  for (int i = 0; i < 200000; ++i) {
    WalkRay w;
    Ray ray{{unit(rng), unit(rng), unit(rng)}, 0.0f, {normal(rng), normal(rng), normal(rng)}, kInf};
    if (i % 5 == 0) ray.dir[i % 3] = 0.0f;  // axis-parallel and in-plane rays
    w.org[3] = w.dir[3] = w.high[3] = w.sign[3] = 0.0f;
    w.corner = 0;
    float big = 0;
    for (int a = 0; a < 3; ++a) big = std::max(big, std::fabs(ray.dir[a]));
    for (int a = 0; a < 3; ++a) {
      const float d = tilted(ray.dir[a] / big);
      w.org[a] = ray.org[a];
      w.dir[a] = d;
      w.high[a] = d > 0 ? 1.0f : 0.0f;
      w.sign[a] = d > 0 ? 1.0f : -1.0f;
      w.corner |= (d > 0) << a;
    }
    // A dyadic box around (or, sometimes, just beside) the point, as the walk meets them.
    const int level = static_cast<int>(rng() % 12);
    const float size = 1.0f / static_cast<float>(1 << level);
    LeafBox box;
    for (int a = 0; a < 3; ++a) box.lo[a] = std::floor(w.org[a] / size) * size - (i % 7 == 0 ? size : 0.0f);
    box.size = size;
    if (i % 11 == 0) w.org[i % 3] = box.lo[i % 3];  // on a face
    const float tau = i % 3 == 0 ? kInf : unit(rng) * 2.0f * size;
    const LeafExit a = leaf_exit(w, box, tau), b = leaf_exit_sse(w, box, tau);
    ASSERT_EQ(a.face, b.face) << i;
    ASSERT_EQ(a.median_bits, b.median_bits) << i;
    ASSERT_EQ(a.stop, b.stop) << i;
  }
#else
  GTEST_SKIP() << "no SSE on this target";
#endif
}

}  // namespace
}  // namespace octrace
