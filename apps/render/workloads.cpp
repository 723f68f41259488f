#include "workloads.h"

#include <cmath>
#include <random>

#include "camera.h"
#include "octrace/error.h"
#include "shade.h"

namespace octrace {

namespace {

float scene_size(const Mesh& mesh) {
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  const float s = std::sqrt(dot(hi - lo, hi - lo));
  return s > 0.0f && is_finite_f(s) ? s : 1.0f;
}

/// Cosine-weighted direction about n (Malley's method: a uniform disk point lifted to the
/// hemisphere).
Vec3 cosine_direction(Vec3 n, float u1, float u2) {
  const Vec3 helper = std::fabs(n.x) > 0.5f ? Vec3{0, 1, 0} : Vec3{1, 0, 0};
  const Vec3 t = normalized(cross(helper, n)), b = cross(n, t);
  const float r = std::sqrt(u1), phi = 6.2831853f * u2;
  const float x = r * std::cos(phi), y = r * std::sin(phi), z = std::sqrt(std::max(0.0f, 1.0f - u1));
  return t * x + b * y + n * z;
}

}  // namespace

bool is_workload_name(const std::string& name) {
  return name == "primary" || name == "shadow" || name == "ao" || name == "diffuse" || name == "random";
}

Workload make_workload(const std::string& name, const Mesh& mesh, const std::vector<Ray>& primary, const std::vector<Hit>& hits,
                       Vec3 eye, uint32_t seed) {
  if (!is_workload_name(name)) throw Error("unknown workload '" + name + "' (choose primary, shadow, ao, diffuse or random)");
  if (name == "primary") {
    Workload w{name, Query::Closest, primary, std::vector<uint32_t>(primary.size())};
    for (size_t i = 0; i < primary.size(); ++i) w.pixel[i] = static_cast<uint32_t>(i);
    return w;
  }
  if (name == "random") {
    // As many rays as pixels, from points uniform in the triangles' box, in uniform directions:
    // no two alike, the hardest case for any structure. Pixel i is only a label here.
    Workload w{name, Query::Closest, {}, std::vector<uint32_t>(primary.size())};
    Vec3 lo, hi;
    mesh.bounds(lo, hi);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::normal_distribution<float> normal;
    w.rays.reserve(primary.size());
    for (size_t i = 0; i < primary.size(); ++i) {
      const Vec3 o{lo.x + unit(rng) * (hi.x - lo.x), lo.y + unit(rng) * (hi.y - lo.y), lo.z + unit(rng) * (hi.z - lo.z)};
      Vec3 d{normal(rng), normal(rng), normal(rng)};
      if (!(dot(d, d) > 0.0f)) d = {0, 0, 1};
      w.rays.push_back({o, 0.0f, normalized(d), kInf});
      w.pixel[i] = static_cast<uint32_t>(i);
    }
    return w;
  }
  const float size = scene_size(mesh), eps = 1e-4f * size;
  const std::vector<Vec3> normals = face_normals(mesh);
  Workload w{name, name == "diffuse" ? Query::Closest : Query::Any, {}, {}};
  // A light up and to the right of the camera, a scene size away from it.
  const Vec3 light = eye + Vec3{0.6f, 0.8f, 0.0f} * size;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (size_t i = 0; i < primary.size(); ++i) {
    if (!hits[i].hit()) continue;
    const Ray& r = primary[i];
    const Vec3 p = r.org + r.dir * hits[i].t;
    w.pixel.push_back(static_cast<uint32_t>(i));
    if (name == "shadow") {
      const Vec3 to_light = light - p;
      const float dist = std::sqrt(dot(to_light, to_light));
      w.rays.push_back({p, eps, to_light * (1.0f / dist), dist});
      continue;
    }
    Vec3 n = normals[hits[i].prim];
    if (dot(n, r.dir) > 0.0f) n = n * -1.0f;  // the side the viewer sees
    w.rays.push_back({p, eps, cosine_direction(n, unit(rng), unit(rng)), name == "ao" ? 0.1f * size : kInf});
  }
  return w;
}

}  // namespace octrace
