// Seeded scenes and rays for the tests, and the ray-by-ray comparison with brute force.
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "octrace/backend.h"
#include "octrace/device/brute_force.h"
#include "reference.h"
#include "octrace/error.h"
#include "octrace/mesh.h"
#include "octrace/octree.h"
#include "cpu/trace.h"
#include "cpu/parallel.h"

namespace octrace::test {

inline Mesh random_soup(uint32_t count, uint32_t seed, float max_edge = 0.2f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f), edge(-max_edge, max_edge);
  Mesh m;
  m.name = "soup";
  for (uint32_t t = 0; t < count; ++t) {
    const float c[3] = {unit(rng), unit(rng), unit(rng)};
    for (int k = 0; k < 3; ++k) {
      for (int a = 0; a < 3; ++a) m.positions.push_back(c[a] + edge(rng) * (t % 7 == 0 ? 3.0f : 1.0f));
      m.indices.push_back(3 * t + k);
    }
  }
  return m;
}

/// A grid of 2 n^2 triangles over [0, n]^2 whose vertices are shared, jittered in x and y (so no
/// edge lies on the octree's grid lines by accident): flat (z = 0) or, with `wave`, on the
/// surface z = wave sin(0.7 x) cos(0.9 y).
inline Mesh flat_grid(uint32_t n, uint32_t seed, float wave = 0.0f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(-0.3f, 0.3f);
  Mesh m;
  m.name = "flat grid";
  for (uint32_t y = 0; y <= n; ++y)
    for (uint32_t x = 0; x <= n; ++x) {
      const bool border = x == 0 || y == 0 || x == n || y == n;
      m.positions.insert(m.positions.end(), {x + (border ? 0.0f : jitter(rng)), y + (border ? 0.0f : jitter(rng)),
                                             wave * std::sin(0.7f * x) * std::cos(0.9f * y)});
    }
  for (uint32_t y = 0; y < n; ++y)
    for (uint32_t x = 0; x < n; ++x) {
      const uint32_t a = y * (n + 1) + x, b = a + 1, c = a + n + 1, d = c + 1;
      m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
    }
  return m;
}

/// Adds degenerate triangles: zero-area slivers (collinear, repeated vertex), exact duplicates
/// of existing triangles and duplicates with permuted vertices.
inline void add_degenerates(Mesh& m, uint32_t count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const auto n = static_cast<uint32_t>(m.triangle_count());
  for (uint32_t i = 0; i < count; ++i) {
    const uint32_t base = static_cast<uint32_t>(m.vertex_count());
    switch (i % 4) {
      case 0: {  // collinear
        const float p[3] = {unit(rng), unit(rng), unit(rng)}, d[3] = {unit(rng) - 0.5f, unit(rng) - 0.5f, unit(rng) - 0.5f};
        for (float s : {0.0f, 0.5f, 1.0f})
          for (int a = 0; a < 3; ++a) m.positions.push_back(p[a] + s * 0.3f * d[a]);
        m.indices.insert(m.indices.end(), {base, base + 1, base + 2});
        break;
      }
      case 1: {  // repeated vertex
        const uint32_t t = rng() % n;
        m.indices.insert(m.indices.end(), {m.indices[3 * t], m.indices[3 * t], m.indices[3 * t + 1]});
        break;
      }
      case 2: {  // exact duplicate
        const uint32_t t = rng() % n;
        m.indices.insert(m.indices.end(), {m.indices[3 * t], m.indices[3 * t + 1], m.indices[3 * t + 2]});
        break;
      }
      default: {  // duplicate, rotated and flipped
        const uint32_t t = rng() % n;
        m.indices.insert(m.indices.end(), {m.indices[3 * t + 2], m.indices[3 * t + 1], m.indices[3 * t]});
      }
    }
  }
}

inline std::vector<Triangle> triangles_of(const Mesh& m) { return m.triangles(); }

inline void mesh_bounds(const Mesh& m, Vec3& lo, Vec3& hi) { m.bounds(lo, hi); }

/// Rays from a sphere around the mesh toward random points of its box, and rays from random
/// points of the box in random directions (secondary-like, starting inside the root).
inline std::vector<Ray> random_rays(const Mesh& m, size_t count, uint32_t seed) {
  Vec3 lo, hi;
  mesh_bounds(m, lo, hi);
  const Vec3 c = (lo + hi) * 0.5f, ext = hi - lo;
  const float r = std::sqrt(dot(ext, ext));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::normal_distribution<float> normal;
  std::vector<Ray> rays(count);
  for (size_t i = 0; i < count; ++i) {
    const Vec3 inside{lo.x + unit(rng) * ext.x, lo.y + unit(rng) * ext.y, lo.z + unit(rng) * ext.z};
    Vec3 g{normal(rng), normal(rng), normal(rng)};
    g = g * (1.0f / std::sqrt(dot(g, g)));
    if (i % 2 == 0) {
      const Vec3 o = c + g * r;
      rays[i] = {o, 0.0f, inside - o, kInf};
    } else {
      rays[i] = {inside, 0.0f, g * (0.5f + unit(rng)), kInf};
    }
    if (i % 5 == 0) rays[i].tmax = unit(rng) * 2.0f * r;  // short rays: tmax inside the scene
    if (i % 7 == 0) rays[i].tmin = unit(rng) * 0.5f * r;  // rays starting further along
  }
  return rays;
}

/// The reference: every triangle tested for every ray (reference.h: those whose box the line
/// misses are skipped, which changes no answer), in parallel.
inline std::vector<Hit> brute_force_answers(const std::vector<Triangle>& tris, const std::vector<Ray>& rays) {
  const Reference reference(tris);
  std::vector<Hit> ref(rays.size());
  parallel_for(rays.size(), 64, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) ref[i] = reference.trace<Query::Closest>(rays[i]);
  });
  return ref;
}

/// Every ray must give exactly the brute force's answer: the same triangle, bit-identical t,
/// u and v (both run the same watertight test on the same floats; the shared tie rule makes
/// the nearest hit unique). For any-hit, the occlusion answer of the brute force's status and,
/// for the octree, a walk whose own hit is a real one.
inline void expect_same_answers(const Accelerator& accel, const std::vector<Ray>& rays, const std::vector<Hit>& ref,
                                const std::string& label, Query query) {
  std::vector<Hit> hits(rays.size()), walked;
  accel.trace(rays.data(), hits.data(), rays.size(), {query, 0});
  if (query == Query::Any && accel.octree()) {
    walked.resize(rays.size());
    trace(*accel.octree(), rays.data(), walked.data(), rays.size(), {query, 0});
  }
  size_t wrong = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    bool ok;
    if (query == Query::Closest) {
      ok = ref[i].prim == hits[i].prim && (ref[i].t == hits[i].t || (!ref[i].hit() && std::isinf(hits[i].t))) &&
           ref[i].u == hits[i].u && ref[i].v == hits[i].v;
    } else {
      const Hit want = occlusion_answer(rays[i], ref[i].hit());
      ok = std::memcmp(&hits[i], &want, sizeof(Hit)) == 0;
      if (!walked.empty())
        ok &= walked[i].hit() == ref[i].hit() &&
              (!walked[i].hit() || (walked[i].t >= rays[i].tmin && walked[i].t <= rays[i].tmax && walked[i].t >= ref[i].t));
    }
    if (!ok && ++wrong <= 5) {
      const Ray& r = rays[i];
      ADD_FAILURE() << backend_name(accel.backend()) << " " << label << " ray " << i << " o=(" << r.org.x << "," << r.org.y << ","
                    << r.org.z << ") d=(" << r.dir.x << "," << r.dir.y << "," << r.dir.z << ") [" << r.tmin << "," << r.tmax
                    << "]: got prim " << hits[i].prim << " t " << hits[i].t << ", brute force prim " << ref[i].prim << " t " << ref[i].t;
    }
  }
  EXPECT_EQ(wrong, 0u) << backend_name(accel.backend()) << " " << label << ": " << wrong << " of " << rays.size() << " rays differ";
}

inline Mesh mesh_of(const std::vector<Triangle>& tris) {
  Mesh mesh;
  mesh.name = "triangles";
  for (uint32_t i = 0; i < tris.size(); ++i) {
    for (const Vec3& v : {tris[i].v0, tris[i].v1, tris[i].v2}) mesh.positions.insert(mesh.positions.end(), {v.x, v.y, v.z});
    mesh.indices.insert(mesh.indices.end(), {3 * i, 3 * i + 1, 3 * i + 2});
  }
  return mesh;
}

/// The octree's answers and the BVH's on the same triangles must both equal brute force
/// exactly. Returns how many rays hit.
inline size_t expect_same_as_brute_force(const Octree& octree, const std::vector<Triangle>& tris, const std::vector<Ray>& rays,
                                         const std::string& label, Query query = Query::Closest) {
  const std::vector<Hit> ref = brute_force_answers(tris, rays);
  expect_same_answers(*make_accelerator(Octree(octree)), rays, ref, label, query);
  expect_same_answers(*make_accelerator(Backend::Bvh, mesh_of(tris)), rays, ref, label, query);
  size_t hits = 0;
  for (const Hit& h : ref) hits += h.hit();
  return hits;
}

/// A Stanford mesh: from $OCTRACE_MESH_DIR where set (a machine the tests were carried to), else
/// from ../shared/meshes beside the checkout.
inline std::string mesh_path(const std::string& file) {
  const char* dir = std::getenv("OCTRACE_MESH_DIR");
  return std::string(dir ? dir : OCTRACE_MESH_DIR) + "/" + file;
}

}  // namespace octrace::test
