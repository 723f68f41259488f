#include "embree_search.h"

#include <fmt/core.h>

#include <algorithm>

#include "answer_check.h"
#include "octrace/error.h"

namespace octrace::cli {

namespace {
constexpr size_t kFinalists = 4;
}  // namespace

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
  // is shared instead of falling on one configuration; medians.
  auto time_in_rounds = [&](const std::vector<size_t>& which, uint32_t rounds) {
    std::vector<std::vector<double>> times(which.size());
    for (uint32_t r = 0; r < rounds; ++r)
      for (size_t k = 0; k < which.size(); ++k) times[k].push_back(rays.time_ms(*out.candidates[which[k]].accel, out.candidates[which[k]].morton, options));
    for (size_t k = 0; k < which.size(); ++k) {
      std::sort(times[k].begin(), times[k].end());
      out.candidates[which[k]].trace_ms = times[k][times[k].size() / 2];
    }
  };
  std::vector<size_t> passed;
  for (size_t i = 0; i < out.candidates.size(); ++i)
    if (out.candidates[i].rejected.empty()) passed.push_back(i);
  if (passed.empty()) throw Error(fmt::format("{} {}: no Embree configuration passed the answer check (first: {})", mesh.name, w.name, out.candidates.front().rejected));
  time_in_rounds(passed, repeat);
  // The fastest few are close (streams of 4096 and 16384 rays differ by 2%), so the choice is
  // made on a second, longer timing of the four fastest and of the four fastest robust ones.
  std::vector<size_t> by_time = passed;
  std::sort(by_time.begin(), by_time.end(), [&](size_t a, size_t b) { return out.candidates[a].trace_ms < out.candidates[b].trace_ms; });
  std::vector<size_t> finalists;
  size_t fast = 0, robust = 0;
  for (size_t i : by_time) {
    const bool is_robust = out.candidates[i].config.robust;
    if (fast < kFinalists || (is_robust && robust < kFinalists)) finalists.push_back(i);
    ++fast;
    robust += is_robust;
  }
  time_in_rounds(finalists, 2 * repeat + 1);
  bool any_passed = false;
  for (size_t i : finalists) {
    const EmbreeCandidate& c = out.candidates[i];
    if (!any_passed || c.trace_ms < out.candidates[out.best].trace_ms) out.best = i;
    if (c.config.robust && (out.best_robust < 0 || c.trace_ms < out.candidates[out.best_robust].trace_ms)) out.best_robust = static_cast<int>(i);
    any_passed = true;
  }
  return out;
}

}  // namespace octrace::cli
