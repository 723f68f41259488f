#include "shade.h"

#include <algorithm>
#include <cmath>

namespace octrace {

std::vector<Vec3> face_normals(const Mesh& mesh) {
  std::vector<Vec3> normals(mesh.triangle_count(), Vec3{0, 0, 0});
  for (uint32_t i = 0; i < normals.size(); ++i) {
    const Triangle t = mesh.triangle(i);
    const Vec3 n = cross(t.v1 - t.v0, t.v2 - t.v0);
    const float len = std::sqrt(dot(n, n));
    if (len > 0.0f && is_finite_f(len)) normals[i] = n * (1.0f / len);
  }
  return normals;
}

io::Image shade_flat(const std::vector<Ray>& rays, const std::vector<Hit>& hits, const std::vector<Vec3>& normals,
                     uint32_t width, uint32_t height) {
  io::Image img(width, height);
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x) {
      const size_t i = static_cast<size_t>(y) * width + x;
      if (!hits[i].hit()) {
        const float g = 0.12f + 0.10f * (1.0f - static_cast<float>(y) / height);  // a quiet backdrop
        img.set(x, y, g, g, g * 1.15f);
        continue;
      }
      // Headlight flat shading: brightness is |cos| between the face normal and the ray.
      const Vec3 d = rays[i].dir;
      const float c = std::fabs(dot(normals[hits[i].prim], d)) / std::sqrt(dot(d, d));
      const float l = 0.15f + 0.85f * c;
      img.set(x, y, 0.92f * l, 0.86f * l, 0.76f * l);
    }
  return img;
}

io::Image shade_cells(const std::vector<RayStats>& stats, float scale, uint32_t width, uint32_t height) {
  static const float ramp[5][3] = {{0.0f, 0.0f, 0.02f}, {0.3f, 0.05f, 0.5f}, {0.75f, 0.15f, 0.4f}, {0.98f, 0.55f, 0.05f}, {1.0f, 1.0f, 0.65f}};
  io::Image img(width, height);
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x) {
      const float v = std::clamp(static_cast<float>(stats[static_cast<size_t>(y) * width + x].cells) / scale, 0.0f, 1.0f) * 4.0f;
      const int k = std::min(3, static_cast<int>(v));
      const float f = v - static_cast<float>(k);
      img.set(x, y, ramp[k][0] + f * (ramp[k + 1][0] - ramp[k][0]), ramp[k][1] + f * (ramp[k + 1][1] - ramp[k][1]),
              ramp[k][2] + f * (ramp[k + 1][2] - ramp[k][2]));
    }
  return img;
}

}  // namespace octrace
