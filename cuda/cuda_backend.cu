// The GPU backends (src/backends/cuda_backend.h): the scene is built on the CPU, uploaded once
// into device buffers that free themselves, and traced by kernels that call the host's own
// trace_octree() and trace_bvh() (their PortableLeaf path: the float filter, then the double
// test, so every answer is the CPU's; the one-ray tables live in constant memory, tables.cu).
// Every CUDA call is checked and a failure is an octrace::Error naming the call.
#include <cuda_runtime.h>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "../src/backends/accelerator_reports.h"
#include "../src/backends/cuda_backend.h"
#include "octrace/bvh.h"
#include "octrace/device/traverse_bvh.h"
#include "octrace/device/traverse_octree.h"
#include "octrace/error.h"

namespace octrace {

namespace {

void check(cudaError_t status, const char* call) {
  if (status != cudaSuccess) throw Error(std::string("CUDA ") + call + ": " + cudaGetErrorName(status) + " (" + cudaGetErrorString(status) + ")");
}

/// n elements of T in device memory, freed with the buffer.
template <class T>
class DeviceBuffer {
 public:
  DeviceBuffer() = default;
  explicit DeviceBuffer(size_t n) : n_(n) {
    if (n) check(cudaMalloc(reinterpret_cast<void**>(&data_), n * sizeof(T)), "cudaMalloc");
  }
  DeviceBuffer(const T* host, size_t n) : DeviceBuffer(n) {
    if (n) check(cudaMemcpy(data_, host, n * sizeof(T), cudaMemcpyHostToDevice), "cudaMemcpy to the device");
  }
  DeviceBuffer(DeviceBuffer&& o) noexcept : data_(std::exchange(o.data_, nullptr)), n_(std::exchange(o.n_, 0)) {}
  DeviceBuffer& operator=(DeviceBuffer&& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(n_, o.n_);
    return *this;
  }
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
  ~DeviceBuffer() {
    if (data_) cudaFree(data_);  // nothing to report from a destructor
  }
  T* get() const { return data_; }
  size_t size() const { return n_; }
  void download(T* host) const {
    if (n_) check(cudaMemcpy(host, data_, n_ * sizeof(T), cudaMemcpyDeviceToHost), "cudaMemcpy to the host");
  }

 private:
  T* data_ = nullptr;
  size_t n_ = 0;
};

template <Query Q>
__global__ void octree_kernel(OctreeView v, const Ray* rays, const int32_t* skip, Hit* hits, uint32_t n) {
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) hits[i] = trace_octree<Q>(v, rays[i], skip_of(skip, i));
}

template <Query Q>
__global__ void bvh_kernel(BvhView v, const Ray* rays, const int32_t* skip, Hit* hits, uint32_t n) {
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) hits[i] = trace_bvh<Q>(v, rays[i], skip_of(skip, i));
}

/// Aila & Laine 2009, §3: persistent threads. Launched with only as many warps as the device
/// holds at once; each warp takes the next 32 rays from a global counter until none are left,
/// so a warp whose rays finish early takes new ones instead of idling.
template <Query Q>
__global__ void bvh_persistent_kernel(BvhView v, const Ray* rays, const int32_t* skip, Hit* hits, uint32_t n, uint32_t* next) {
  const uint32_t lane = threadIdx.x & 31u;
  for (;;) {
    uint32_t base = 0;
    if (lane == 0) base = atomicAdd(next, 32u);
    base = __shfl_sync(0xFFFFFFFFu, base, 0);
    if (base >= n) return;
    const uint32_t i = base + lane;
    if (i < n) hits[i] = trace_bvh<Q>(v, rays[i], skip_of(skip, i));
  }
}

/// The device's copy of each array behind a host view, and the view over them.
struct DeviceOctree {
  DeviceBuffer<uint32_t> cells, triangles, cube_map, leaf_cells, locate_table, bounds_map;
  DeviceBuffer<uint64_t> leaf_keys;
  OctreeView view;

  explicit DeviceOctree(const Octree& o) : view(o.view()) {  // the scalars; each pointer then names the device's copy
    upload(cells, o.cells(), view.cells);
    upload(triangles, o.triangles(), view.triangles);
    upload(cube_map, o.cube_map(), view.cube_map);
    upload(leaf_keys, o.leaf_keys(), view.leaf_keys);
    upload(leaf_cells, o.leaf_cells(), view.leaf_cells);
    upload(locate_table, o.locate_table(), view.locate_table);
    upload(bounds_map, o.bounds_map(), view.bounds_map);
  }

 private:
  template <class T, class Host>
  static void upload(DeviceBuffer<T>& buffer, const Host& host, const T*& pointer) {
    buffer = DeviceBuffer<T>(host.data(), host.size());
    pointer = buffer.get();
  }
};

struct DeviceBvh {
  DeviceBuffer<BvhNode> nodes;
  DeviceBuffer<uint32_t> triangles;
  BvhView view;

  explicit DeviceBvh(const Bvh& b) : nodes(b.nodes.data(), b.nodes.size()), triangles(b.triangles.data(), b.triangles.size()) {
    view = b.view();
    view.nodes = nodes.get();
    view.triangles = triangles.get();
  }
};

/// The rays of one batch, which the kernels index in 32 bits.
const Ray* checked_count(const Ray* rays, size_t n) {
  if (n > 0xFFFFFFFFu) throw Error("CUDA backends: " + std::to_string(n) + " rays in one batch; at most 2^32 - 1 (split the batch)");
  return rays;
}

/// A CUDA event, destroyed with its owner: the kernel's time by the device's clock.
class Event {
 public:
  Event() { check(cudaEventCreate(&event_), "cudaEventCreate"); }
  Event(const Event&) = delete;
  Event& operator=(const Event&) = delete;
  ~Event() { cudaEventDestroy(event_); }
  cudaEvent_t get() const { return event_; }

 private:
  cudaEvent_t event_ = nullptr;
};

/// Rays on the device, ready for a kernel (prepare: the upload is not the kernel's time).
class DeviceTrace final : public PreparedTrace {
 public:
  using Launch = void (*)(const void* scene, const CudaLaunch& launch, Query q, const Ray* rays, const int32_t* skip, Hit* hits, uint32_t n);
  DeviceTrace(const void* scene, const CudaLaunch& launch, Launch run, const TraceOptions& options, const Ray* rays, size_t n)
      : scene_(scene), launch_(launch), run_(run), query_(options.query), host_rays_(rays), rays_(checked_count(rays, n), n),
        skip_(options.skip_prims, options.skip_prims ? n : 0), hits_(n) {}
  /// The kernel alone, waited for: what `bench` times (the upload was prepare's, the download is
  /// hits'), so its figure is the device's; `trace` and trace() time the whole round trip.
  void run() override {
    if (rays_.size() == 0) return;
    check(cudaEventRecord(start_.get()), "cudaEventRecord");
    run_(scene_, launch_, query_, rays_.get(), skip_.size() ? skip_.get() : nullptr, hits_.get(), static_cast<uint32_t>(rays_.size()));
    check(cudaGetLastError(), "kernel launch");
    check(cudaEventRecord(stop_.get()), "cudaEventRecord");
    check(cudaDeviceSynchronize(), "kernel run");
    float ms = 0.0f;
    check(cudaEventElapsedTime(&ms, start_.get(), stop_.get()), "cudaEventElapsedTime");
    device_ms_ = ms;
  }
  double device_ms() const override { return device_ms_; }
  void hits(Hit* out) const override {
    hits_.download(out);
    if (query_ == Query::Any)
      for (size_t i = 0; i < rays_.size(); ++i) out[i] = occlusion_answer(host_rays_[i], out[i].hit());
  }

 private:
  const void* scene_;
  CudaLaunch launch_;
  Launch run_;
  Query query_;
  const Ray* host_rays_;  ///< the caller's, for the any-hit answers
  DeviceBuffer<Ray> rays_;
  DeviceBuffer<int32_t> skip_;  ///< empty when the batch skips nothing
  Event start_, stop_;
  double device_ms_ = 0.0;
  DeviceBuffer<Hit> hits_;
};

uint32_t blocks_for(size_t n, unsigned block) { return static_cast<uint32_t>((n + block - 1) / block); }

void launch_octree(const void* scene, const CudaLaunch& launch, Query q, const Ray* rays, const int32_t* skip, Hit* hits, uint32_t n) {
  const OctreeView& v = static_cast<const DeviceOctree*>(scene)->view;
  if (q == Query::Any) octree_kernel<Query::Any><<<blocks_for(n, launch.block), launch.block>>>(v, rays, skip, hits, n);
  else octree_kernel<Query::Closest><<<blocks_for(n, launch.block), launch.block>>>(v, rays, skip, hits, n);
}

void launch_bvh(const void* scene, const CudaLaunch& launch, Query q, const Ray* rays, const int32_t* skip, Hit* hits, uint32_t n) {
  const BvhView& v = static_cast<const DeviceBvh*>(scene)->view;
  if (!launch.persistent) {
    if (q == Query::Any) bvh_kernel<Query::Any><<<blocks_for(n, launch.block), launch.block>>>(v, rays, skip, hits, n);
    else bvh_kernel<Query::Closest><<<blocks_for(n, launch.block), launch.block>>>(v, rays, skip, hits, n);
    return;
  }
  int device = 0, sms = 0, per_sm = 0;
  check(cudaGetDevice(&device), "cudaGetDevice");
  check(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device), "cudaDeviceGetAttribute");
  const auto kernel = q == Query::Any ? bvh_persistent_kernel<Query::Any> : bvh_persistent_kernel<Query::Closest>;
  check(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, kernel, static_cast<int>(launch.block), 0), "cudaOccupancyMaxActiveBlocksPerMultiprocessor");
  DeviceBuffer<uint32_t> next(1);
  check(cudaMemset(next.get(), 0, sizeof(uint32_t)), "cudaMemset");
  kernel<<<static_cast<uint32_t>(std::max(1, sms * per_sm)), launch.block>>>(v, rays, skip, hits, n, next.get());
  check(cudaGetLastError(), "kernel launch");
  check(cudaDeviceSynchronize(), "kernel run");  // `next` must outlive the kernel
}

template <class Scene>
class CudaAccelerator final : public Accelerator {
 public:
  template <class Host>
  CudaAccelerator(Backend backend, Host host, const CudaLaunch& launch, DeviceTrace::Launch run)
      : backend_(backend), host_memory_(memory_use(host)), build_(build_stages(host)), launch_(launch), run_(run), scene_(host) {}
  Backend backend() const override { return backend_; }
  std::string name() const override { return backend_name(backend_) + (launch_.persistent ? "-persistent" : ""); }
  bool trace_rays(const Ray* rays, Hit* hits, size_t n, const TraceOptions& options, RayStats*) const override {
    DeviceTrace t(&scene_, launch_, run_, options, rays, n);
    t.run();
    t.hits(hits);
    return false;  // no counters on the device
  }
  std::unique_ptr<PreparedTrace> prepare(const Ray* rays, size_t n, const TraceOptions& options) const override {
    return std::make_unique<DeviceTrace>(&scene_, launch_, run_, options, rays, n);
  }
  std::vector<MemoryUse> memory() const override { return host_memory_; }
  std::vector<std::pair<std::string, double>> build_ms() const override { return build_; }

 private:
  Backend backend_;
  std::vector<MemoryUse> host_memory_;
  std::vector<std::pair<std::string, double>> build_;
  CudaLaunch launch_;
  DeviceTrace::Launch run_;
  Scene scene_;
};

}  // namespace

bool cuda_available(std::string* why) {
  int devices = 0;
  const cudaError_t status = cudaGetDeviceCount(&devices);
  if (status == cudaSuccess && devices > 0) return true;
  if (why) *why = std::string("no CUDA device: ") + (status == cudaSuccess ? "none found" : cudaGetErrorString(status));
  return false;
}

std::unique_ptr<Accelerator> make_cuda_accelerator(Backend backend, const Mesh& mesh, const OctreeOptions& options, const CudaLaunch& launch) {
  std::string why;
  if (!cuda_available(&why)) throw Error("backend '" + backend_name(backend) + "' is not available: " + why);
  if (launch.block == 0 || launch.block > 1024 || launch.block % 32 != 0) throw Error("CUDA block size " + std::to_string(launch.block) + ": a multiple of 32 up to 1024");
  if (backend == Backend::CudaOctree) return std::make_unique<CudaAccelerator<DeviceOctree>>(backend, build_octree(mesh, options), launch, launch_octree);
  if (backend == Backend::CudaBvh) {
    BvhOptions b;
    b.threads = options.threads;
    return std::make_unique<CudaAccelerator<DeviceBvh>>(backend, build_bvh(mesh, b), launch, launch_bvh);
  }
  throw Error("make_cuda_accelerator: '" + backend_name(backend) + "' is not a CUDA backend");
}

}  // namespace octrace
