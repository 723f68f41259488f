// Every entry of the exit-face and quadrant tables checked against geometry in double.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "octrace/device/octree_view.h"
#include "octrace/device/tables.h"

namespace octrace {
namespace {

/// Where a ray from o (inside the unit box) along d leaves it, in double: returns the exit
/// axis and sets t to the exit distance.
int slab_exit(const double o[3], const double d[3], double& t) {
  t = 1e300;
  int axis = -1;
  for (int a = 0; a < 3; ++a) {
    const double ta = ((d[a] > 0 ? 1.0 : 0.0) - o[a]) / d[a];
    if (ta < t) { t = ta; axis = a; }
  }
  return axis;
}

TEST(Tables, ExitFaceMatchesSlabExitForEveryEntry) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::set<std::pair<int, int>> seen;
  for (int iter = 0; iter < 200000; ++iter) {
    double o[3], d[3];
    int corner = 0;
    for (int a = 0; a < 3; ++a) {
      o[a] = unit(rng);
      d[a] = unit(rng) - 0.5;
      corner |= (d[a] > 0) << a;
    }
    double best;
    const int exit_axis = slab_exit(o, d, best);
    // The signs as the walk computes them: r = o - C, bits of r x d.
    double r[3];
    for (int a = 0; a < 3; ++a) r[a] = o[a] - ((corner >> a) & 1);
    const double p[3] = {r[1] * d[2] - r[2] * d[1], r[2] * d[0] - r[0] * d[2], r[0] * d[1] - r[1] * d[0]};
    const int bits = (p[0] > 0) | (p[1] > 0) << 1 | (p[2] > 0) << 2;
    const int face = tables::kExit.face[corner][bits];
    ASSERT_EQ(face, 2 * exit_axis + ((corner >> exit_axis) & 1)) << "corner " << corner << " bits " << bits;
    seen.insert({corner, bits});
  }
  // Each corner has 6 reachable patterns (the 2 cyclic ones need an exact tie).
  EXPECT_EQ(seen.size(), 8u * 6u);
  for (int corner = 0; corner < 8; ++corner)
    for (int bits : {0, 7}) {
      // For each corner, the unreachable patterns are the two in which every comparison
      // t_{c+1} < t_{c+2} has the same truth value: a cycle.
      bool less[3];
      for (int c = 0; c < 3; ++c)
        less[c] = (((bits >> c) & 1) != 0) != ((((corner >> ((c + 1) % 3)) & 1) != 0) != (((corner >> ((c + 2) % 3)) & 1) != 0));
      const bool cyclic = less[0] == less[1] && less[1] == less[2];
      EXPECT_EQ(cyclic, !seen.count({corner, bits})) << "corner " << corner << " bits " << bits;
    }
}

TEST(Tables, QuadrantMatchesCrossingPointForEveryEntry) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::set<std::pair<int, int>> seen;
  for (int iter = 0; iter < 100000; ++iter) {
    double o[3], d[3];
    for (int a = 0; a < 3; ++a) { o[a] = unit(rng); d[a] = unit(rng) - 0.5; }
    double best;
    const int a = slab_exit(o, d, best);
    const int face = 2 * a + (d[a] > 0), b = (a + 1) % 3, c = (a + 2) % 3;
    const double hit_b = o[b] + best * d[b], hit_c = o[c] + best * d[c];
    const int expected = (hit_b > 0.5) + 2 * (hit_c > 0.5);
    double r[3] = {o[0] - 0.5, o[1] - 0.5, o[2] - 0.5};
    r[a] = o[a] - (d[a] > 0 ? 1.0 : 0.0);
    const double pb = r[c] * d[a] - r[a] * d[c], pc = r[a] * d[b] - r[b] * d[a];
    const int bits = (pb > 0) | (pc > 0) << 1;
    ASSERT_EQ(tables::kQuadrant.quadrant[face][bits], expected) << "face " << face << " bits " << bits;
    seen.insert({face, bits});
  }
  EXPECT_EQ(seen.size(), 6u * 4u);
}

TEST(Tables, NeighborOffsetIsThePrefixSumOfCounts) {
  std::mt19937 rng(3);
  const uint32_t choices[3] = {0, 1, 4};
  for (int iter = 0; iter < 10000; ++iter) {
    uint32_t counts = 0, n[6];
    for (int f = 0; f < 6; ++f) {
      n[f] = choices[rng() % 3];
      counts |= n[f] << (4 * f);
    }
    uint32_t sum = 0;
    for (int f = 0; f < 6; ++f) {
      EXPECT_EQ(cell::neighbor_offset(counts, f), sum);
      EXPECT_EQ(cell::neighbor_count(counts, f), n[f]);
      sum += n[f];
    }
    EXPECT_EQ(cell::total_neighbors(counts), sum);
  }
}

TEST(Tables, MortonInterleavesXFirst) {
  std::mt19937 rng(4);
  for (int iter = 0; iter < 1000; ++iter) {
    const uint32_t x = rng() & 0x1FFFFF, y = rng() & 0x1FFFFF, z = rng() & 0x1FFFFF;
    uint64_t expected = 0;
    for (int bit = 0; bit < 21; ++bit)
      expected |= uint64_t((x >> bit) & 1) << (3 * bit) | uint64_t((y >> bit) & 1) << (3 * bit + 1) | uint64_t((z >> bit) & 1) << (3 * bit + 2);
    EXPECT_EQ(morton3(x, y, z), expected);
  }
}

}  // namespace
}  // namespace octrace
