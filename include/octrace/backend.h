// One interface over every accelerator in the binary -- the octree and the baselines it is
// measured against -- so that commands and benchmarks run them on the same rays.
#pragma once
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "octree.h"
#include "trace.h"

namespace octrace {

enum class Backend {
  Octree,   ///< the paper's leaf-linked octree
  Bvh,      ///< our Aila-Laine style BVH
  Embree,   ///< Embree 3, single rays (rtcIntersect1 / rtcOccluded1), robust mode
  Embree8,  ///< Embree 3, 8-wide packets (rtcIntersect8 / rtcOccluded8), robust mode
};

std::string backend_name(Backend b);
/// Parses "octree", "bvh", "embree" or "embree8"; throws octrace::Error naming the choices.
Backend parse_backend(const std::string& name);
/// False for Embree when octrace was built without it.
bool backend_available(Backend b);
std::vector<Backend> available_backends();

struct MemoryUse {
  std::string array;
  uint64_t bytes;
};

/// A mesh built for one backend. Immutable once built; trace() may be called from any thread.
class Accelerator {
 public:
  virtual ~Accelerator() = default;
  virtual Backend backend() const = 0;
  /// hits[i] answers rays[i]. `stats` (optional, per ray) is filled by backends that count
  /// (octree: leaves, BVH: nodes); others leave it untouched and return false.
  virtual bool trace(const Ray* rays, Hit* hits, size_t count, const TraceOptions& options, RayStats* stats = nullptr) const = 0;
  virtual std::vector<MemoryUse> memory() const = 0;
  /// Build stages and their milliseconds.
  virtual std::vector<std::pair<std::string, double>> build_ms() const = 0;
  /// The octree behind the octree backend, null for the others.
  virtual const Octree* octree() const { return nullptr; }
};

std::unique_ptr<Accelerator> make_accelerator(Backend backend, const Mesh& mesh, const OctreeOptions& octree_options = {});
std::unique_ptr<Accelerator> make_accelerator(Octree octree);

/// The triangles an octree was built from, in their original order (three vertices each;
/// triangles that were skipped, with NaN or infinite vertices, come back as NaN).
Mesh mesh_from_octree(const Octree& octree);

}  // namespace octrace
