// The rays the sign tests find hardest (DIGEST "traps"), shared by the CPU's and the GPU's
// property tests: along axes, through leaf faces, edges and corners, inside leaf faces,
// grazing, and from far away exactly toward a boundary point.
#pragma once
#include <random>
#include <vector>

#include "helpers.h"

namespace octrace::test {

inline Vec3 to_world(const Octree& o, float x, float y, float z) {
  return {o.root_lo().x + x * o.root_size(), o.root_lo().y + y * o.root_size(), o.root_lo().z + z * o.root_size()};
}

/// Points on leaf boundaries: face centers, edge midpoints and corners of random leaves.
inline std::vector<Vec3> boundary_points(const Octree& o, size_t count, std::mt19937& rng) {
  std::vector<Vec3> pts;
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (size_t i = 0; i < count; ++i) {
    const LeafBox b = o.leaf_box(static_cast<uint32_t>(rng() % o.leaf_count()));
    float p[3];
    const int kind = static_cast<int>(i % 3);  // 0: on a face, 1: on an edge, 2: a corner
    for (int a = 0; a < 3; ++a) {
      const bool snap = a <= kind;
      p[a] = b.lo[a] + (snap ? (rng() % 2 ? b.size : 0.0f) : unit(rng) * b.size);
    }
    std::shuffle(p, p + 3, rng);
    pts.push_back(to_world(o, p[0], p[1], p[2]));
  }
  return pts;
}

inline std::vector<Ray> hard_rays(const Mesh& mesh, const Octree& o, size_t count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::normal_distribution<float> normal;
  const std::vector<Vec3> pts = boundary_points(o, count, rng);
  Vec3 lo, hi;
  mesh_bounds(mesh, lo, hi);
  const Vec3 center = (lo + hi) * 0.5f;
  std::vector<Ray> rays;
  for (size_t i = 0; i < pts.size(); ++i) {
    const Vec3 p = pts[i];
    const int a = static_cast<int>(rng() % 3);
    Vec3 d{0, 0, 0};
    switch (i % 6) {
      case 0:  // axis-parallel through p, from outside the root
      case 1: {
        d[a] = (i % 2 ? 1.0f : -1.0f);
        Vec3 org = p;
        org[a] = d[a] > 0 ? o.root_lo()[a] - 0.25f * o.root_size() : o.root_lo()[a] + 1.25f * o.root_size();
        rays.push_back({org, 0.0f, d, kInf});
        break;
      }
      case 2: {  // axis-parallel starting at p, inside the root
        d[a] = rng() % 2 ? 1.0f : -1.0f;
        rays.push_back({p, 0.0f, d, kInf});
        break;
      }
      case 3: {  // inside the face plane through p: no motion along axis a
        d = {normal(rng), normal(rng), normal(rng)};
        d[a] = 0.0f;
        rays.push_back({p, 0.0f, d, kInf});
        break;
      }
      case 4: {  // from far away exactly toward p (through a face, an edge or a corner)
        Vec3 g{normal(rng), normal(rng), normal(rng)};
        const Vec3 org = center + g * (o.root_size() / std::sqrt(dot(g, g)));
        rays.push_back({org, 0.0f, p - org, kInf});
        break;
      }
      default: {  // grazing: almost parallel to a face, with a tiny or a denormal component
        d = {normal(rng), normal(rng), normal(rng)};
        d[a] = (rng() % 2 ? 1e-7f : 1e-40f) * (rng() % 2 ? 1.0f : -1.0f);
        rays.push_back({p - d * (0.5f * o.root_size()), 0.0f, d, kInf});
      }
    }
  }
  return rays;
}

}  // namespace octrace::test
