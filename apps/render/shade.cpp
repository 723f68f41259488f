#include "shade.h"

#include <algorithm>
#include <cmath>

#include "text.h"

namespace octrace {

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

namespace {

/// The heat map's ramp at v in [0, 1]: black, purple, red, orange, pale yellow.
void heat_color(float v, float rgb[3]) {
  static const float ramp[5][3] = {{0.0f, 0.0f, 0.02f}, {0.3f, 0.05f, 0.5f}, {0.75f, 0.15f, 0.4f}, {0.98f, 0.55f, 0.05f}, {1.0f, 1.0f, 0.65f}};
  const float x = std::clamp(v, 0.0f, 1.0f) * 4.0f;
  const int k = std::min(3, static_cast<int>(x));
  const float f = x - static_cast<float>(k);
  for (int c = 0; c < 3; ++c) rgb[c] = ramp[k][c] + f * (ramp[k + 1][c] - ramp[k][c]);
}

/// The ramp from 0 to `scale` along the bottom of the image, labeled, on a dark band.
void draw_legend(io::Image& img, float scale, const std::string& what) {
  const int w = static_cast<int>(img.width), h = static_cast<int>(img.height);
  const int s = w >= 600 ? 2 : 1, band = 20 * s, x0 = 10 * s, x1 = w - 10 * s, y0 = h - band;
  if (w < 160 || h < 4 * band) return;  // too small to label legibly
  fill_rect(img, 0, y0, w, h, 0.05f, 0.05f, 0.07f);
  const std::string lo = "0", hi = std::to_string(static_cast<int>(scale + 0.5f)) + "+";
  const int bar0 = x0 + text_width(lo, s) + 6 * s, bar1 = x1 - text_width(hi, s) - 6 * s;
  for (int x = bar0; x < bar1; ++x) {
    float rgb[3];
    heat_color(static_cast<float>(x - bar0) / static_cast<float>(std::max(1, bar1 - bar0 - 1)), rgb);
    fill_rect(img, x, y0 + 4 * s, x + 1, y0 + 10 * s, rgb[0], rgb[1], rgb[2]);
  }
  draw_text(img, x0, y0 + 4 * s, lo, s, 0.9f, 0.9f, 0.9f);
  draw_text(img, bar1 + 6 * s, y0 + 4 * s, hi, s, 0.9f, 0.9f, 0.9f);
  draw_text(img, (w - text_width(what, s)) / 2, y0 + 12 * s, what, s, 0.9f, 0.9f, 0.9f);
}

}  // namespace

io::Image shade_cells(const std::vector<RayStats>& stats, float scale, uint32_t width, uint32_t height, const std::string& what) {
  io::Image img(width, height);
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x) {
      float rgb[3];
      heat_color(static_cast<float>(stats[static_cast<size_t>(y) * width + x].cells) / scale, rgb);
      img.set(x, y, rgb[0], rgb[1], rgb[2]);
    }
  draw_legend(img, scale, what);
  return img;
}

io::Image shade_depth(const std::vector<Ray>& rays, const std::vector<Hit>& hits, uint32_t width, uint32_t height, float range[2]) {
  std::vector<float> distance(hits.size(), -1.0f), sorted;
  for (size_t i = 0; i < hits.size(); ++i)
    if (hits[i].hit()) sorted.push_back(distance[i] = hits[i].t * std::sqrt(dot(rays[i].dir, rays[i].dir)));
  std::sort(sorted.begin(), sorted.end());
  const float near = sorted.empty() ? 0.0f : sorted[sorted.size() / 100], far = sorted.empty() ? 1.0f : sorted[sorted.size() * 99 / 100];
  if (range) range[0] = near, range[1] = far;
  io::Image img(width, height);
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x) {
      const float d = distance[static_cast<size_t>(y) * width + x];
      if (d < 0.0f) continue;  // a miss stays black
      const float g = 1.0f - 0.85f * std::clamp((d - near) / std::max(far - near, 1e-30f), 0.0f, 1.0f);
      img.set(x, y, g, g, g);
    }
  return img;
}

io::Image shade_normal(const std::vector<Hit>& hits, const std::vector<Vec3>& normals, uint32_t width, uint32_t height) {
  io::Image img(width, height);
  for (uint32_t y = 0; y < height; ++y)
    for (uint32_t x = 0; x < width; ++x) {
      const Hit& h = hits[static_cast<size_t>(y) * width + x];
      if (!h.hit()) continue;
      const Vec3 n = normals[h.prim];
      img.set(x, y, 0.5f * (n.x + 1.0f), 0.5f * (n.y + 1.0f), 0.5f * (n.z + 1.0f));
    }
  return img;
}

}  // namespace octrace
