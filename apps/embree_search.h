// Embree at its best (issue 12): every configuration (EmbreeConfig) on both ray orders, each
// one's answers checked against the octree's, the fastest that passes picked per workload, and
// the fastest robust one beside it (robust is the like-for-like comparison for exactness; the
// best is what a user would pick).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "bench_rays.h"

namespace octrace::cli {

struct EmbreeCandidate {
  const Accelerator* accel = nullptr;
  EmbreeConfig config;
  bool morton = false;
  double trace_ms = 0;         ///< median of the search's repetitions (of the final round's, for a finalist); 0 when rejected
  uint64_t disagreements = 0;  ///< rays settled by brute force in the octree's favour
  std::string rejected;        ///< why its answers failed the check, or empty

  /// "embree-default-medium-1M-coherent, tiles": the configuration and the ray order.
  std::string label() const;
};

struct EmbreeBest {
  std::vector<EmbreeCandidate> candidates;  ///< every configuration on both orders, as measured
  size_t best = 0;         ///< the index of the fastest that passes the check
  int best_robust = -1;    ///< the fastest robust one's, -1 when none passes
};

/// Times each accelerator of `embree` (one per configuration) `repeat` times on each order of
/// `rays`, after checking its answers against `octree_hits`; then the four fastest, and the
/// four fastest robust ones, 2 repeat + 1 times more, and chooses among those on that timing.
EmbreeBest search_embree(const Mesh& mesh, const BenchRays& rays, const std::vector<Hit>& octree_hits,
                         const std::vector<std::unique_ptr<Accelerator>>& embree, uint32_t repeat, unsigned threads);

}  // namespace octrace::cli
