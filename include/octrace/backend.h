// One interface over every accelerator in the binary -- the octree and the baselines it is
// measured against -- so that commands and benchmarks run them on the same rays.
#pragma once
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "octree.h"
#include "device/query.h"
#include "device/ray.h"

namespace octrace {

struct TraceOptions {
  Query query = Query::Closest;
  unsigned threads = 0;  ///< 0: every core
  /// Sort the rays by origin and direction before tracing them (the answers come back in the
  /// caller's order): for large batches in no coherent order, which then run up to 1.9x as
  /// fast, the sort included (docs/results.md). Rays already in a coherent order (a camera's,
  /// or secondary rays in their pixels' order) gain nothing and pay for the sort (20-40 ms a
  /// million rays). Batches under 4096 rays are traced as given. Without being asked, the
  /// octree traces a camera's rays laid out row by row (an image's grid, recognized from the
  /// rays) in 8x8 tiles, and sorts a batch whose rays descend sorted but not as given (shadow
  /// rays toward a light in the rows of their pixels), where that is faster (docs/design.md,
  /// "A camera's rays: the descent").
  bool reorder = false;
  /// Per ray, a triangle it ignores (its mesh index, Hit::prim; kNoSkip = -1: none), or null:
  /// the surface a secondary ray leaves, so that it starts at tmin = 0 on that surface with no
  /// self-intersection epsilon. skip_prims[i] goes with rays[i]; every backend honours it
  /// (Embree through an intersection filter, which Embree's own users write for this).
  const int32_t* skip_prims = nullptr;
};

enum class Backend {
  Octree,   ///< the paper's leaf-linked octree
  Bvh,      ///< our Aila-Laine style BVH
  Embree,   ///< Embree 3, single rays (rtcIntersect1 / rtcOccluded1), robust mode
  Embree8,  ///< Embree 3, 8-wide packets (rtcIntersect8 / rtcOccluded8), robust mode
  CudaOctree,  ///< the octree walk on a CUDA device (paper §5), one thread per ray
  CudaBvh,     ///< the Aila-Laine BVH traversal on a CUDA device ("cuda-bvh-persistent": with persistent threads)
};

/// One way of building and calling Embree, the baseline: a peer is measured at its best, so
/// `octrace bench` times every one of these and compares against the fastest that answers
/// right (`embree-best`). Named "embree-{robust|default}-{high|medium}-{call}[-coherent]",
/// the call being 1, 4, 8, 16 (rtcIntersect1/4/8/16, rtcOccluded for any-hit queries), or a
/// stream: 1Mx{size} or Npx{size} (rtcIntersect1M on an array of rays, rtcIntersectNp on
/// arrays of their fields, `size` rays a call; e.g. embree-default-high-Npx4096-coherent).
struct EmbreeConfig {
  enum class Call { One, Packet4, Packet8, Packet16, Stream, StreamSoa };
  bool robust = true;        ///< RTC_SCENE_FLAG_ROBUST (watertight, slower); else the default flags
  bool high_quality = true;  ///< RTC_BUILD_QUALITY_HIGH; else MEDIUM, Embree's default
  Call call = Call::One;
  bool coherent = false;     ///< RTC_INTERSECT_CONTEXT_FLAG_COHERENT, for streams: Embree's advice for primary rays
  unsigned stream_rays = 0;  ///< rays a stream call takes: one of kEmbreeStreamSizes; 0 for the other calls
};
/// Stream sizes tried: an 8x8 tile of an image in Morton order, up to a 128x128 one (on the
/// Bunny's primary rays, 2 cores: 85, 93, 115, 122 and 124 Mrays/s).
constexpr unsigned kEmbreeStreamSizes[] = {64, 256, 1024, 4096, 16384};

std::string embree_config_name(const EmbreeConfig& c);
/// Parses embree_config_name()'s form; false when `name` is not one.
bool parse_embree_config(const std::string& name, EmbreeConfig& out);
/// Every configuration: both scene flags, both build qualities, every call, streams of every
/// size with and without the coherent flag (96).
std::vector<EmbreeConfig> all_embree_configs();

std::string backend_name(Backend b);
/// Parses "octree", "bvh", "embree", "embree8", "cuda-octree", "cuda-bvh", "cuda-bvh-persistent"
/// or an Embree configuration's name (as Backend::Embree); throws octrace::Error naming the
/// choices, or saying what a backend is missing (Embree, CUDA, a device).
Backend parse_backend(const std::string& name);
/// False for Embree when octrace was built without it, for the CUDA backends without CUDA or a
/// device; then `why`, when given, says what is missing.
bool backend_available(Backend b, std::string* why = nullptr);
std::vector<Backend> available_backends();

/// The instruction set of the kernels the CPU backends run on this machine: "avx512", "avx2" or
/// "x86-64" (elsewhere "portable"; "native" in a build for one machine), the widest this CPU
/// runs, or the one the environment variable OCTRACE_ISA names. Throws octrace::Error when
/// OCTRACE_ISA names one this binary or this CPU lacks.
std::string cpu_kernels();
/// Every set this binary holds and this CPU runs, widest first: what OCTRACE_ISA may name.
std::vector<std::string> runnable_cpu_kernels();

struct MemoryUse {
  std::string array;
  uint64_t bytes;
};

/// A batch of rays made ready for one backend's calls: run() is the traversal alone, as a
/// benchmark times it; hits() gives the answers back. Embree's rays are moved into its own
/// layout (RTCRayHit, its packets or streams) by Accelerator::prepare, as a program calling
/// Embree directly would have written them, so that a timing of Embree is of Embree's calls,
/// not of our conversion.
class PreparedTrace {
 public:
  virtual ~PreparedTrace() = default;
  virtual void run() = 0;
  virtual void hits(Hit* out) const = 0;
  /// The last run()'s kernel time by the device's own clock (CUDA events), in milliseconds; 0
  /// for a backend that runs on the host.
  virtual double device_ms() const { return 0.0; }
};

/// The any-hit (occlusion) answer of every backend: an occluded ray gets prim = kOccludedPrim,
/// t = its tmin and u = v = 0, an unoccluded one a miss. A peer's occlusion call (Embree's
/// rtcOccluded) says only whether something is hit, so no backend says more.
constexpr int32_t kOccludedPrim = 0x7FFFFFFF;
inline Hit occlusion_answer(const Ray& ray, bool occluded) {
  Hit h;
  if (occluded) h.t = ray.tmin, h.prim = kOccludedPrim;
  return h;
}

/// A mesh built for one backend. Immutable once built; trace() may be called from any thread.
class Accelerator {
 public:
  virtual ~Accelerator() = default;
  virtual Backend backend() const = 0;
  /// backend_name(), or the Embree configuration's name.
  virtual std::string name() const { return backend_name(backend()); }
  /// hits[i] answers rays[i]: the nearest hit, or for Query::Any the occlusion_answer(). `stats`
  /// (optional, per ray) is filled by backends that count (octree: leaves, BVH: nodes); others
  /// leave it untouched and return false.
  bool trace(const Ray* rays, Hit* hits, size_t count, const TraceOptions& options, RayStats* stats = nullptr) const;
  /// `rays` (kept by the caller until the batch is done) made ready for run(); the default
  /// calls trace() there.
  virtual std::unique_ptr<PreparedTrace> prepare(const Ray* rays, size_t count, const TraceOptions& options) const;
  virtual std::vector<MemoryUse> memory() const = 0;
  /// Build stages and their milliseconds.
  virtual std::vector<std::pair<std::string, double>> build_ms() const = 0;
  /// The octree behind the octree backend, null for the others.
  virtual const Octree* octree() const { return nullptr; }

 protected:
  /// The backend's traversal; for Query::Any a hit may name any triangle in the window
  /// (trace() turns it into the occlusion answer).
  virtual bool trace_rays(const Ray* rays, Hit* hits, size_t count, const TraceOptions& options, RayStats* stats) const = 0;
};

std::unique_ptr<Accelerator> make_accelerator(Backend backend, const Mesh& mesh, const OctreeOptions& octree_options = {});
std::unique_ptr<Accelerator> make_accelerator(Octree octree);
/// The backend parse_backend() reads in `name`, an Embree configuration in the one it names.
std::unique_ptr<Accelerator> make_accelerator(const std::string& name, const Mesh& mesh, const OctreeOptions& octree_options = {});
/// Embree in each of `configs`, one scene built per pair of scene flags and build quality
/// and shared by the configurations that call it differently. Throws octrace::Error when
/// octrace was built without Embree.
std::vector<std::unique_ptr<Accelerator>> make_embree_accelerators(const Mesh& mesh, const std::vector<EmbreeConfig>& configs);

/// The triangles an octree was built from, in their original order (three vertices each;
/// triangles that were skipped, with NaN or infinite vertices, come back as NaN).
Mesh mesh_from_octree(const Octree& octree);

}  // namespace octrace
