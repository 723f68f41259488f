#include "embree_search.h"

#include <fmt/core.h>

#include <algorithm>

#include "answer_check.h"
#include "octrace/error.h"

namespace octrace::cli {

std::string EmbreeCandidate::label() const { return embree_config_name(config) + (morton ? ", tiles" : ", rows"); }

EmbreeBest search_embree(const Mesh& mesh, const BenchRays& rays, const std::vector<Hit>& octree_hits,
                         const std::vector<std::unique_ptr<Accelerator>>& embree, uint32_t repeat, unsigned threads) {
  const Workload& w = rays.workload();
  const TraceOptions options{w.query, threads};
  const std::vector<EmbreeConfig> configs = all_embree_configs();
  EmbreeBest out;
  for (size_t k = 0; k < embree.size(); ++k)
    for (bool morton : {false, true}) {
      EmbreeCandidate c;
      c.accel = embree[k].get();
      c.config = configs[k];
      c.morton = morton;
      try {
        c.disagreements = check_answers(mesh, w, octree_hits, rays.answers(*c.accel, morton, options), c.label(), false);
      } catch (const Error& e) {
        c.rejected = e.what();
      }
      out.candidates.push_back(c);
    }
  // Repetitions in rounds, every candidate once a round, so that a slow moment of the machine
  // is shared instead of falling on one configuration.
  std::vector<std::vector<double>> times(out.candidates.size());
  for (uint32_t r = 0; r < repeat; ++r)
    for (size_t i = 0; i < out.candidates.size(); ++i)
      if (out.candidates[i].rejected.empty()) times[i].push_back(rays.time_ms(*out.candidates[i].accel, out.candidates[i].morton, options));
  bool any_passed = false;
  for (size_t i = 0; i < out.candidates.size(); ++i) {
    EmbreeCandidate& c = out.candidates[i];
    if (!c.rejected.empty()) continue;
    std::sort(times[i].begin(), times[i].end());
    c.trace_ms = times[i][times[i].size() / 2];
    if (!any_passed || c.trace_ms < out.candidates[out.best].trace_ms) out.best = i;
    if (c.config.robust && (out.best_robust < 0 || c.trace_ms < out.candidates[out.best_robust].trace_ms)) out.best_robust = static_cast<int>(i);
    any_passed = true;
  }
  if (!any_passed) throw Error(fmt::format("{} {}: no Embree configuration passed the answer check (first: {})", mesh.name, w.name, out.candidates.front().rejected));
  return out;
}

}  // namespace octrace::cli
