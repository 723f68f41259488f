// The built-in scene: a closed blob that looks like a scan. A cube's surface lattice is pushed
// onto a sphere and displaced along the radius by a sum of waves, so the surface is star-shaped
// about the origin (closed, no self-intersection) for any size.
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "octrace/error.h"
#include "octrace/mesh.h"

namespace octrace {

namespace {

/// SplitMix64: a tiny, well-mixed deterministic generator (Steele, Lea, Flood 2014).
struct SplitMix {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

struct Wave {
  double k[3], freq, amp, phase;
};

}  // namespace

Mesh make_procedural_scene(const ProceduralOptions& options) {
  if (options.triangles < 10000 || options.triangles > 10000000)
    throw ArgumentError("procedural scene: the triangle count (--triangles) must be between 10000 and 10000000, got " + std::to_string(options.triangles));
  const uint32_t n = static_cast<uint32_t>(std::lround(std::sqrt(static_cast<double>(options.triangles) / 12.0)));

  // Waves from broad lobes to fine ridges; amplitudes fall as 1/freq and sum below 0.45, so the
  // radius stays within [0.55, 1.45].
  SplitMix rng{options.seed * 0x2545F4914F6CDD1Dull + 1};
  std::vector<Wave> waves(48);
  double total = 0.0;
  for (size_t i = 0; i < waves.size(); ++i) {
    Wave& w = waves[i];
    double len = 0.0;
    for (double& c : w.k) { c = rng.uniform() * 2.0 - 1.0; len += c * c; }
    len = std::sqrt(len) + 1e-12;
    for (double& c : w.k) c /= len;
    w.freq = 1.5 * std::pow(1.09, static_cast<double>(i)) + rng.uniform();
    w.amp = 1.0 / w.freq;
    w.phase = rng.uniform() * 6.283185307179586;
    total += w.amp;
  }
  for (Wave& w : waves) w.amp *= 0.45 / total;

  Mesh mesh;
  mesh.name = "procedural scene (" + std::to_string(12ull * n * n) + " triangles, seed " + std::to_string(options.seed) + ")";
  std::unordered_map<uint64_t, uint32_t> ids;
  ids.reserve(static_cast<size_t>(6) * (n + 1) * (n + 1));
  auto vertex = [&](uint32_t p[3]) -> uint32_t {
    const uint64_t key = (static_cast<uint64_t>(p[0]) * (n + 1) + p[1]) * (n + 1) + p[2];
    auto [it, fresh] = ids.emplace(key, static_cast<uint32_t>(mesh.vertex_count()));
    if (fresh) {
      double u[3], len = 0.0;
      for (int a = 0; a < 3; ++a) { u[a] = 2.0 * p[a] / n - 1.0; len += u[a] * u[a]; }
      len = std::sqrt(len);
      for (double& c : u) c /= len;
      double r = 1.0;
      for (const Wave& w : waves) r += w.amp * std::sin(w.freq * (w.k[0] * u[0] + w.k[1] * u[1] + w.k[2] * u[2]) * 3.0 + w.phase);
      for (int a = 0; a < 3; ++a) mesh.positions.push_back(static_cast<float>(u[a] * r));
    }
    return it->second;
  };
  mesh.indices.reserve(static_cast<size_t>(36) * n * n);
  for (int a = 0; a < 3; ++a) {
    for (int side = 0; side < 2; ++side) {
      // The grid's (i, j) axes are (b, c) on the high face and (c, b) on the low one, so every
      // triangle winds counter-clockwise seen from outside.
      const int b = (a + 1) % 3, c = (a + 2) % 3;
      const int ai = side ? b : c, aj = side ? c : b;
      for (uint32_t i = 0; i < n; ++i) {
        for (uint32_t j = 0; j < n; ++j) {
          uint32_t corner[4];
          for (int q = 0; q < 4; ++q) {
            uint32_t p[3];
            p[a] = side ? n : 0;
            p[ai] = i + (q == 1 || q == 2);
            p[aj] = j + (q >= 2);
            corner[q] = vertex(p);
          }
          for (uint32_t k : {corner[0], corner[1], corner[2], corner[0], corner[2], corner[3]}) mesh.indices.push_back(k);
        }
      }
    }
  }
  return mesh;
}

}  // namespace octrace
