#include "answer_check.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>

#include "octrace/device/brute_force.h"
#include "octrace/error.h"

namespace octrace::cli {

namespace {

bool same_hit(const Hit& a, const Hit& b) { return a.prim == b.prim && a.t == b.t && a.u == b.u && a.v == b.v; }

/// Embree's float test may round the other way on a ray through an edge: it agrees when the
/// hit status is the same and t is within 1e-5 relative (any-hit: the status alone).
bool close_hit(const Hit& a, const Hit& b, Query q) {
  if (a.hit() != b.hit()) return false;
  return q == Query::Any || !a.hit() || std::fabs(a.t - b.t) <= 1e-5f * (1.0f + std::fabs(b.t));
}

}  // namespace

uint64_t check_answers(const Mesh& mesh, const Workload& w, const std::vector<Hit>& octree, const std::vector<Hit>& other,
                       const std::string& backend, bool exact) {
  // Any-hit answers may name different triangles: only the status must agree.
  std::vector<size_t> differ;
  for (size_t i = 0; i < octree.size(); ++i) {
    const bool agree = w.query == Query::Any ? octree[i].hit() == other[i].hit()
                                             : (exact ? same_hit(octree[i], other[i]) : close_hit(other[i], octree[i], w.query));
    if (!agree) differ.push_back(i);
  }
  if (differ.empty()) return 0;
  const std::vector<Triangle> tris = mesh.triangles();
  const size_t settle = std::min<size_t>(differ.size(), 256);
  for (size_t k = 0; k < settle; ++k) {
    const size_t i = differ[k];
    const Hit ref = trace_brute_force(tris.data(), static_cast<uint32_t>(tris.size()), w.rays[i]);
    const bool octree_right = w.query == Query::Closest ? same_hit(ref, octree[i]) : ref.hit() == octree[i].hit();
    if (!octree_right || exact)
      throw Error(fmt::format("{} {}: ray {} differs: octree prim {} t {}, {} prim {} t {}, brute force prim {} t {}", mesh.name, w.name, i,
                              octree[i].prim, octree[i].t, backend, other[i].prim, other[i].t, ref.prim, ref.t));
  }
  if (differ.size() > settle && differ.size() > octree.size() / 1000)
    throw Error(fmt::format("{} {}: {} differs from the octree on {} of {} rays", mesh.name, w.name, backend, differ.size(), octree.size()));
  return differ.size();
}

}  // namespace octrace::cli
