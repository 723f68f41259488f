// `octrace bench` checks every backend's answers against the octree's, ray by ray, before it
// times anything: a speed is only reported for answers that are right.
#pragma once
#include <string>
#include <vector>

#include "octrace/mesh.h"
#include "render/workloads.h"

namespace octrace::cli {

/// Compares a backend's answers (`other`) with the octree's. An exact backend (our BVH) must
/// agree bit for bit; a float one (Embree) may round the other way on a ray through an edge:
/// it agrees when the hit status is the same and t is within 1e-5 relative (any-hit: the
/// status alone). Disagreements are settled by a double-precision brute force, which must side
/// with the octree, and may be 0.1% of the rays at most. Throws octrace::Error naming the
/// first ray that fails; returns the number of rays on which `other` differs.
uint64_t check_answers(const Mesh& mesh, const Workload& w, const std::vector<Hit>& octree, const std::vector<Hit>& other,
                       const std::string& backend, bool exact);

}  // namespace octrace::cli
