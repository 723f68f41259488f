#include "camera.h"

#include <cmath>

#include "octrace/error.h"

namespace octrace {

Vec3 normalized(Vec3 v) { return v * (1.0f / std::sqrt(dot(v, v))); }

Camera frame_box(Vec3 lo, Vec3 hi, float fov_degrees, uint32_t width, uint32_t height) {
  Camera c;
  c.fov_degrees = fov_degrees;
  c.width = width;
  c.height = height;
  c.target = (lo + hi) * 0.5f;
  const Vec3 diag = hi - lo;
  const float radius = 0.5f * std::sqrt(dot(diag, diag));
  const float half = 0.5f * fov_degrees * 3.14159265f / 180.0f;
  const float aspect_fit = std::min(1.0f, static_cast<float>(width) / static_cast<float>(height));
  const float distance = 0.9f * radius / std::sin(std::atan(std::tan(half) * aspect_fit));
  c.eye = c.target + normalized(Vec3{0.35f, 0.3f, 1.0f}) * distance;
  return c;
}

namespace {
bool parallel(Vec3 forward, Vec3 up) {
  const Vec3 side = cross(forward, up);
  return !(dot(side, side) > 1e-12f * dot(up, up));
}
}  // namespace

Vec3 usable_up(const Camera& c) {
  if (!is_finite(c.eye) || !is_finite(c.target) || !is_finite(c.up)) throw Error("camera: --eye, --target and --up must be finite");
  const Vec3 view = c.target - c.eye;
  if (!(dot(view, view) > 0.0f)) throw Error("camera: --eye and --target are the same point, so there is no view direction");
  const Vec3 forward = normalized(view);
  if (!parallel(forward, c.up)) return c.up;
  Vec3 up{0, 0, 0};
  int least = 0;
  for (int a = 1; a < 3; ++a)
    if (std::fabs(forward[a]) < std::fabs(forward[least])) least = a;
  up[least] = 1.0f;
  return up;
}

std::vector<Ray> primary_rays(const Camera& c) {
  const Vec3 forward = normalized(c.target - c.eye);
  const Vec3 right = normalized(cross(forward, usable_up(c))), up = cross(right, forward);
  const float t = std::tan(0.5f * c.fov_degrees * 3.14159265f / 180.0f);
  const float aspect = static_cast<float>(c.width) / static_cast<float>(c.height);
  std::vector<Ray> rays(static_cast<size_t>(c.width) * c.height);
  for (uint32_t y = 0; y < c.height; ++y)
    for (uint32_t x = 0; x < c.width; ++x) {
      const float px = (2.0f * (x + 0.5f) / c.width - 1.0f) * t * aspect;
      const float py = (1.0f - 2.0f * (y + 0.5f) / c.height) * t;
      rays[static_cast<size_t>(y) * c.width + x] = {c.eye, 0.0f, normalized(forward + right * px + up * py), kInf};
    }
  return rays;
}

}  // namespace octrace
