// A workload's rays as `octrace bench` hands them over: as generated (image rows, or the
// primary hits' order) or in Morton order of their pixels (tiles: what packet and stream
// tracers are fastest on). The order is prepared before any timing; answers come back in the
// workload's order whichever was used.
#pragma once
#include <vector>

#include "common.h"
#include "octrace/backend.h"
#include "render/ray_order.h"
#include "render/workloads.h"

namespace octrace::cli {

class BenchRays {
 public:
  BenchRays(const Workload& w, uint32_t width) : workload_(w), order_(morton_order(w.pixel, width)), morton_(permuted(w.rays, order_)) {}

  const Workload& workload() const { return workload_; }
  size_t size() const { return workload_.rays.size(); }

  std::vector<Hit> answers(const Accelerator& a, bool morton, const TraceOptions& options) const {
    std::vector<Hit> hits(size());
    a.trace(rays(morton).data(), hits.data(), size(), options);
    return morton ? unpermuted(hits, order_) : hits;
  }
  /// One timed traversal: the rays are put in the backend's own layout first, untimed
  /// (Accelerator::prepare: Embree's RTCRayHit, packets or streams), so that a peer is timed
  /// on its calls alone.
  double time_ms(const Accelerator& a, bool morton, const TraceOptions& options) const {
    const auto batch = a.prepare(rays(morton).data(), size(), options);
    Stopwatch clock;
    batch->run();
    return clock.ms();
  }
  struct Timing {
    double ms;             ///< the traversal alone: run()
    double device_ms;      ///< of it, the kernel by the device's clock (0 on the host)
    double end_to_end_ms;  ///< prepare, run and hits: with the rays' conversion or upload and the answers' download
  };
  /// time_ms(), with the whole round trip timed too and the device's own time of the kernel.
  Timing time(const Accelerator& a, bool morton, const TraceOptions& options, Hit* scratch) const {
    Stopwatch whole;
    const auto batch = a.prepare(rays(morton).data(), size(), options);
    Stopwatch clock;
    batch->run();
    const double ms = clock.ms();
    batch->hits(scratch);
    return {ms, batch->device_ms(), whole.ms()};
  }

 private:
  const std::vector<Ray>& rays(bool morton) const { return morton ? morton_ : workload_.rays; }

  const Workload& workload_;
  std::vector<uint32_t> order_;
  std::vector<Ray> morton_;
};

}  // namespace octrace::cli
