// The octree and BVH backends, and the backend registry.
#include <algorithm>
#include <cmath>

#include "../cpu/kernels.h"
#include "../cpu/parallel.h"
#include "../cpu/ray_sort.h"
#include "../cpu/trace.h"
#include "accelerator_reports.h"
#include "cuda_backend.h"
#include "embree_backend.h"
#include "octrace/backend.h"
#include "octrace/bvh.h"
#include "octrace/error.h"
#include "octrace/statistics.h"

namespace octrace {

std::vector<MemoryUse> memory_use(const Octree& octree) {
  const OctreeStatistics s = compute_statistics(octree);
  // "boxes" and "slabs" stay in the bench's records at 0 (their arrays went into the cells in
  // .oct version 7), so that readers of older records find the same keys.
  return {{"cube_map", s.cube_map_bytes}, {"cells", s.cells_bytes}, {"triangles", s.tris_bytes}, {"boxes", 0},
          {"locator", s.locator_bytes},    {"slabs", 0},                {"hierarchy", s.hierarchy_bytes}};
}

std::vector<MemoryUse> memory_use(const Bvh& bvh) {
  return {{"nodes", bvh.nodes.size() * sizeof(BvhNode)}, {"triangles", bvh.triangles.size() * sizeof(uint32_t)}};
}

std::vector<std::pair<std::string, double>> build_stages(const Octree& octree) {
  const BuildStats& s = octree.stats();
  return {{"subdivide", s.subdivide_ms}, {"balance", s.balance_ms}, {"link", s.link_ms}, {"pack", s.pack_ms}};
}

std::vector<std::pair<std::string, double>> build_stages(const Bvh& bvh) { return {{"binned_sah", bvh.build_ms}}; }

namespace {

class OctreeAccelerator final : public Accelerator {
 public:
  explicit OctreeAccelerator(Octree o) : octree_(std::move(o)) {}
  Backend backend() const override { return Backend::Octree; }
  bool trace_rays(const Ray* rays, Hit* hits, size_t n, const TraceOptions& options, RayStats* stats) const override {
    octrace::trace(octree_, rays, hits, n, options, stats);
    return true;
  }
  std::vector<MemoryUse> memory() const override { return memory_use(octree_); }
  std::vector<std::pair<std::string, double>> build_ms() const override { return build_stages(octree_); }
  const Octree* octree() const override { return &octree_; }

 private:
  Octree octree_;
};

class BvhAccelerator final : public Accelerator {
 public:
  explicit BvhAccelerator(Bvh b) : bvh_(std::move(b)) {}
  Backend backend() const override { return Backend::Bvh; }
  bool trace_rays(const Ray* rays, Hit* hits, size_t n, const TraceOptions& options, RayStats* stats) const override {
    if (trace_sorted_if_asked(rays, hits, n, stats, options,
                              [&](const Ray* r, Hit* h, size_t k, RayStats* s, const TraceOptions& o) { trace_rays(r, h, k, o, s); }))
      return true;
    const BvhView v = bvh_.view();
    const Kernels& k = kernels();
    parallel_for(n, 1024, [&](size_t begin, size_t end) {
      k.bvh(v, options.query, rays, options.skip_prims, hits, stats, begin, end);
    }, options.threads);
    return true;
  }
  std::vector<MemoryUse> memory() const override { return memory_use(bvh_); }
  std::vector<std::pair<std::string, double>> build_ms() const override { return build_stages(bvh_); }

 private:
  Bvh bvh_;
};

}  // namespace

namespace {

struct CallName {
  EmbreeConfig::Call call;
  const char* name;
};
constexpr CallName kCalls[] = {{EmbreeConfig::Call::One, "1"},     {EmbreeConfig::Call::Packet4, "4"}, {EmbreeConfig::Call::Packet8, "8"},
                               {EmbreeConfig::Call::Packet16, "16"}, {EmbreeConfig::Call::Stream, "1M"}, {EmbreeConfig::Call::StreamSoa, "Np"}};

bool is_stream(EmbreeConfig::Call c) { return c == EmbreeConfig::Call::Stream || c == EmbreeConfig::Call::StreamSoa; }

/// What prepare() gives a backend that reads rays as they are: trace() into a buffer.
class TraceInPlace final : public PreparedTrace {
 public:
  TraceInPlace(const Accelerator& a, const Ray* rays, size_t n, const TraceOptions& o) : accel_(a), rays_(rays), options_(o), hits_(n) {}
  void run() override { accel_.trace(rays_, hits_.data(), hits_.size(), options_); }
  void hits(Hit* out) const override { std::copy(hits_.begin(), hits_.end(), out); }

 private:
  const Accelerator& accel_;
  const Ray* rays_;
  TraceOptions options_;
  std::vector<Hit> hits_;
};

}  // namespace

bool Accelerator::trace(const Ray* rays, Hit* hits, size_t count, const TraceOptions& options, RayStats* stats) const {
  const bool counted = trace_rays(rays, hits, count, options, stats);
  if (options.query == Query::Any)
    for (size_t i = 0; i < count; ++i) hits[i] = occlusion_answer(rays[i], hits[i].hit());
  return counted;
}

std::unique_ptr<PreparedTrace> Accelerator::prepare(const Ray* rays, size_t count, const TraceOptions& options) const {
  return std::make_unique<TraceInPlace>(*this, rays, count, options);
}

std::string embree_config_name(const EmbreeConfig& c) {
  std::string call;
  for (const CallName& k : kCalls)
    if (k.call == c.call) call = k.name;
  std::string name = "embree-";  // appended a piece at a time: GCC 12 warns falsely on a + chain here (-Wrestrict)
  name += c.robust ? "robust" : "default";
  name += c.high_quality ? "-high-" : "-medium-";
  name += call;
  if (is_stream(c.call)) {
    name += 'x';
    name += std::to_string(c.stream_rays);
  }
  if (c.coherent) name += "-coherent";
  return name;
}

bool parse_embree_config(const std::string& name, EmbreeConfig& out) {
  for (const EmbreeConfig& c : all_embree_configs())
    if (embree_config_name(c) == name) {
      out = c;
      return true;
    }
  return false;
}

std::vector<EmbreeConfig> all_embree_configs() {
  std::vector<EmbreeConfig> out;
  for (bool robust : {true, false})
    for (bool high : {true, false})
      for (const CallName& k : kCalls) {
        if (!is_stream(k.call)) {
          out.push_back({robust, high, k.call, false, 0});
          continue;
        }
        for (unsigned size : kEmbreeStreamSizes)
          for (bool coherent : {false, true}) out.push_back({robust, high, k.call, coherent, size});
      }
  return out;
}

std::string backend_name(Backend b) {
  switch (b) {
    case Backend::Octree: return "octree";
    case Backend::Bvh: return "bvh";
    case Backend::Embree: return "embree";
    case Backend::Embree8: return "embree8";
    case Backend::CudaOctree: return "cuda-octree";
    case Backend::CudaBvh: return "cuda-bvh";
  }
  return "?";
}

namespace {
constexpr Backend kBackends[] = {Backend::Octree, Backend::Bvh, Backend::Embree, Backend::Embree8, Backend::CudaOctree, Backend::CudaBvh};
constexpr const char* kPersistent = "cuda-bvh-persistent";
bool is_cuda(Backend b) { return b == Backend::CudaOctree || b == Backend::CudaBvh; }
}  // namespace

Backend parse_backend(const std::string& name) {
  EmbreeConfig unused;
  const bool configured = parse_embree_config(name, unused);
  for (Backend b : kBackends)
    if (name == backend_name(b) || (configured && b == Backend::Embree) || (name == kPersistent && b == Backend::CudaBvh)) {
      std::string why;
      if (backend_available(b, &why)) return b;
      throw Error("backend '" + name + "' is not available: " + why);
    }
  throw Error("unknown backend '" + name +
              "' (choose octree, bvh, embree, embree8, cuda-octree, cuda-bvh, cuda-bvh-persistent, or an Embree configuration such as "
              "embree-default-high-Npx4096-coherent)");
}

bool backend_available(Backend b, std::string* why) {
  if (b == Backend::Embree || b == Backend::Embree8) {
    if (embree_available()) return true;
    if (why) *why = "octrace was built without Embree (install libembree-dev and rebuild)";
    return false;
  }
  if (is_cuda(b)) return cuda_available(why);
  return true;
}

std::vector<Backend> available_backends() {
  std::vector<Backend> out;
  for (Backend b : kBackends)
    if (backend_available(b)) out.push_back(b);
  return out;
}

std::unique_ptr<Accelerator> make_accelerator(Octree octree) { return std::make_unique<OctreeAccelerator>(std::move(octree)); }

std::unique_ptr<Accelerator> make_accelerator(Backend backend, const Mesh& mesh, const OctreeOptions& options) {
  switch (backend) {
    case Backend::Octree: return make_accelerator(build_octree(mesh, options));
    case Backend::Bvh: {
      BvhOptions b;
      b.threads = options.threads;
      return std::make_unique<BvhAccelerator>(build_bvh(mesh, b));
    }
    case Backend::Embree:
    case Backend::Embree8: {
      EmbreeConfig c;  // robust, high quality: what `embree` and `embree8` always meant
      c.call = backend == Backend::Embree8 ? EmbreeConfig::Call::Packet8 : EmbreeConfig::Call::One;
      return std::move(make_embree_accelerators(mesh, {c}).front());
    }
    case Backend::CudaOctree:
    case Backend::CudaBvh: return make_cuda_accelerator(backend, mesh, options);
  }
  throw Error("unknown backend");
}

std::unique_ptr<Accelerator> make_accelerator(const std::string& name, const Mesh& mesh, const OctreeOptions& options) {
  EmbreeConfig config;
  const Backend backend = parse_backend(name);  // checks that it is available
  if (parse_embree_config(name, config)) return std::move(make_embree_accelerators(mesh, {config}).front());
  if (is_cuda(backend)) {
    CudaLaunch launch;
    launch.persistent = name == kPersistent;
    return make_cuda_accelerator(backend, mesh, options, launch);
  }
  return make_accelerator(backend, mesh, options);
}

Mesh mesh_from_octree(const Octree& o) {
  Mesh m;
  m.name = "octree";
  m.positions.assign(static_cast<size_t>(o.source_triangles()) * 9, std::nanf(""));
  m.indices.resize(static_cast<size_t>(o.source_triangles()) * 3);
  for (uint32_t i = 0; i < m.indices.size(); ++i) m.indices[i] = i;
  m.geometry_first.assign(o.geometry_first().begin(), o.geometry_first().end());
  m.faces.assign(o.faces().begin(), o.faces().end());
  const OctreeView v = o.view();
  for (uint32_t address : o.leaf_cells()) {
    const TriangleRun run = v.leaf_triangles(v.cells + address);
    for (uint32_t i = 0; i < run.n; ++i)
      for (int c = 0; c < 9; ++c) m.positions[static_cast<size_t>(run.prim(i)) * 9 + c] = run.coordinate(c, i);
  }
  return m;
}

}  // namespace octrace
