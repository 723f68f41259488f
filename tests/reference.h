// The tests' reference answers: every triangle through the same watertight test and tie rule
// as the structures (device/brute_force.h), but only the triangles whose padded box the ray's
// line meets, looked for in blocks of 256 whose own box it meets. The property suite spent 82%
// of its time in the reference; the cull takes most of that away without changing an answer
// (tests/unit/reference_test.cpp checks it against the plain brute force ray by ray).
//
// Why the cull changes nothing: the test accepts a triangle only where the ray's line passes
// within its edge tolerance, 1e-7 of the triangle's size, plus the double rounding of the
// sheared vertices, about 1e-15 of their distance to the origin. The boxes are padded by 1e-5
// of the origin's and the scene's extent, a hundred times more than both, and the slab test
// runs in double over the whole line (no window), so every triangle the test could accept
// is kept. (A triangle with a NaN vertex may be kept or not: the test rejects it either way.)
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "octrace/device/brute_force.h"

namespace octrace::test {

class Reference {
 public:
  explicit Reference(const std::vector<Triangle>& tris) : tris_(tris) {
    for (int a = 0; a < 3; ++a) lo_[a].resize(tris.size()), hi_[a].resize(tris.size());
    float lo = kInf, hi = -kInf, largest = 0.0f;
    for (size_t i = 0; i < tris.size(); ++i)
      for (int a = 0; a < 3; ++a) {
        const Triangle& t = tris[i];
        lo_[a][i] = std::min({t.v0[a], t.v1[a], t.v2[a]});
        hi_[a][i] = std::max({t.v0[a], t.v1[a], t.v2[a]});
        if (std::isfinite(lo_[a][i]) && std::isfinite(hi_[a][i]))
          lo = std::min(lo, lo_[a][i]), hi = std::max(hi, hi_[a][i]), largest = std::max({largest, std::abs(lo_[a][i]), std::abs(hi_[a][i])});
      }
    reach_ = static_cast<double>(largest) + (hi > lo ? static_cast<double>(hi) - lo : 0.0);
    // Each block's box holds its triangles' boxes: a line that misses the padded block box
    // misses every padded triangle box in it. (Mesh files list nearby triangles together, so
    // most blocks are skipped whole.) A block with a NaN bound is never skipped.
    for (size_t first = 0; first < tris.size(); first += kBlock) {
      const size_t end = std::min(tris.size(), first + kBlock);
      for (int a = 0; a < 3; ++a) {
        float b_lo = kInf, b_hi = -kInf;
        bool finite = true;
        for (size_t i = first; i < end; ++i) {
          b_lo = std::min(b_lo, lo_[a][i]), b_hi = std::max(b_hi, hi_[a][i]);
          finite &= !std::isnan(lo_[a][i]) && !std::isnan(hi_[a][i]);
        }
        block_lo_[a].push_back(finite ? b_lo : -kInf);
        block_hi_[a].push_back(finite ? b_hi : kInf);
      }
    }
  }

  /// trace_brute_force<Q>() over every triangle, bit for bit; over every triangle but the one
  /// named `without`, where given, left out by this loop itself (not through Nearest::skip, which
  /// the structures' own skip relies on).
  template <Query Q = Query::Closest>
  Hit trace(const Ray& ray, int32_t without = kNoSkip) const {
    Nearest best;
    if (!is_valid(ray)) return best.hit;
    const RayShear shear = make_shear(ray);
    double o[3], inv[3];
    bool flat[3];
    double far = 0.0;
    for (int a = 0; a < 3; ++a) {
      o[a] = ray.org[a];
      flat[a] = ray.dir[a] == 0.0f;
      inv[a] = flat[a] ? 0.0 : 1.0 / static_cast<double>(ray.dir[a]);
      far = std::max(far, std::abs(o[a]));
    }
    const Line line{o, inv, flat, 1e-5 * (far + reach_)};
    const size_t n = tris_.size();
    bool keep[kBlock];
    for (size_t first = 0; first < n; first += kBlock) {
      line.meets(block_lo_, block_hi_, first / kBlock, 1, keep);  // the block's own box first
      if (!keep[0]) continue;
      const size_t m = std::min(kBlock, n - first);
      line.meets(lo_, hi_, first, m, keep);
      for (size_t k = 0; k < m; ++k)
        if (keep[k] && static_cast<int32_t>(tris_[first + k].prim) != without && intersect(shear, tris_[first + k], ray.tmin, ray.tmax, best) &&
            Q == Query::Any)
          return best.hit;
    }
    return best.hit;
  }

 private:
  static constexpr double kInfD = __builtin_huge_val();
  static constexpr size_t kBlock = 256;

  /// The ray's line, and the pad of the boxes it is tested against.
  struct Line {
    const double* o;    ///< origin
    const double* inv;  ///< 1 / direction, 0 on a flat axis
    const bool* flat;   ///< the direction has no component on this axis
    double pad;
    /// keep[k] = the line meets box first + k of (lo, hi), padded, for k < m <= kBlock: the
    /// slab test in double, axis by axis over the boxes so that the loops vectorize.
    void meets(const std::vector<float> (&lo)[3], const std::vector<float> (&hi)[3], size_t first, size_t m, bool* keep) const {
      double near[kBlock], end[kBlock];
      for (size_t k = 0; k < m; ++k) near[k] = -kInfD, end[k] = kInfD, keep[k] = true;
      for (int a = 0; a < 3; ++a) {
        const float* l = lo[a].data() + first;
        const float* h = hi[a].data() + first;
        if (flat[a]) {  // the line lies in a plane of this axis: inside the slab or not at all
          for (size_t k = 0; k < m; ++k) keep[k] &= l[k] - pad <= o[a] && o[a] <= h[k] + pad;
          continue;
        }
        for (size_t k = 0; k < m; ++k) {
          const double t0 = (l[k] - pad - o[a]) * inv[a], t1 = (h[k] + pad - o[a]) * inv[a];
          near[k] = std::max(near[k], std::min(t0, t1));
          end[k] = std::min(end[k], std::max(t0, t1));
        }
      }
      for (size_t k = 0; k < m; ++k) keep[k] &= near[k] <= end[k];
    }
  };

  std::vector<Triangle> tris_;
  std::vector<float> lo_[3], hi_[3];  ///< each triangle's box, axis by axis
  std::vector<float> block_lo_[3], block_hi_[3];  ///< the box of each block of kBlock triangles
  double reach_ = 0.0;                ///< the largest finite coordinate plus the scene's extent
};

}  // namespace octrace::test
