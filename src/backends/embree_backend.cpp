// Embree 3 (Debian's libembree-dev) as the baseline, in every configuration it offers
// (EmbreeConfig): both scene flags and build qualities, single rays, packets of 4, 8 and 16,
// and streams of rays with and without the coherent flag. A scene is built once per flags and
// quality and shared by the configurations that only call it differently.
#include "embree_backend.h"

#include "octrace/error.h"

#if defined(OCTRACE_HAVE_EMBREE)
#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include "../cpu/parallel.h"

namespace octrace {

namespace {

/// Embree reports its allocations through this callback: the only honest measure of its memory.
bool count_bytes(void* user, ssize_t bytes, bool /*post*/) {
  static_cast<std::atomic<int64_t>*>(user)->fetch_add(bytes);
  return true;
}

/// A ray as Embree takes it. Embree asserts tnear >= 0 and a direction whose square it can
/// form (|d| >= 1e19 aborted the process, as did tmin < 0), so a ray outside that domain is
/// moved into it: the direction scaled by a power of two into [1, 2) (exact: t scales back
/// exactly), and a window that begins behind the origin begun at tmin, the origin moved there
/// (rounded to float, as Embree's answers are anyway). Rays inside it, every ray of the
/// benchmarks, are handed over as they are. A ray the contract answers as a miss (is_valid)
/// goes to Embree as an inactive one (tnear > tfar), which it skips.
struct EmbreeRay {
  float org[3] = {0, 0, 0}, dir[3] = {1, 0, 0}, tnear = 1.0f, tfar = 0.0f;
  double scale = 1.0;   ///< t = offset + scale * Embree's t
  double offset = 0.0;
  bool active = false;

  EmbreeRay() = default;
  explicit EmbreeRay(const Ray& r) {
    if (!is_valid(r)) return;
    active = true;
    const float big = std::max({std::fabs(r.dir.x), std::fabs(r.dir.y), std::fabs(r.dir.z)});
    const bool scaled = !(big >= 0x1p-32f && big <= 0x1p32f), shifted = r.tmin < 0.0f;
    for (int a = 0; a < 3; ++a) org[a] = r.org[a], dir[a] = r.dir[a];
    tnear = r.tmin;
    tfar = r.tmax;
    if (!scaled && !shifted) return;
    if (scaled) scale = std::ldexp(1.0, std::ilogb(big));  // |dir| / scale in [1, 2)
    if (shifted) {
      offset = r.tmin;
      for (int a = 0; a < 3; ++a) org[a] = static_cast<float>(static_cast<double>(r.org[a]) + offset * r.dir[a]);
    }
    for (int a = 0; a < 3; ++a) dir[a] = static_cast<float>(r.dir[a] / scale);
    tnear = static_cast<float>((static_cast<double>(r.tmin) - offset) * scale);
    tfar = static_cast<float>((static_cast<double>(r.tmax) - offset) * scale);  // inf stays inf
  }
  /// Embree's closest-hit answer as the contract's: t back in the ray's units, inside the
  /// window, a float.
  Hit closest(const Ray& r, unsigned geom, float t, uint32_t prim, float u, float v) const {
    if (!active || geom == RTC_INVALID_GEOMETRY_ID) return {};
    const double back = offset + static_cast<double>(t) / scale;
    if (!in_window(back, r.tmin, r.tmax)) return {};
    return {static_cast<float>(back), static_cast<int32_t>(prim), u, v};
  }
  /// Embree's any-hit answer: it sets tfar to -inf when something is hit.
  Hit occluded(const Ray& r, float tfar_after) const { return occlusion_answer(r, active && tfar_after < 0.0f); }
};

/// Embree's handles, released when their owner goes, an exception in the build included.
template <class Handle, void (*Release)(Handle)>
struct Releaser {
  void operator()(Handle h) const { Release(h); }
};
using DeviceHandle = std::unique_ptr<RTCDeviceTy, Releaser<RTCDevice, rtcReleaseDevice>>;
using SceneHandle = std::unique_ptr<RTCSceneTy, Releaser<RTCScene, rtcReleaseScene>>;
using GeometryHandle = std::unique_ptr<RTCGeometryTy, Releaser<RTCGeometry, rtcReleaseGeometry>>;

/// A device and a committed scene: one per scene flags and build quality.
struct EmbreeScene {
  DeviceHandle device;  // declared first: released last
  SceneHandle handle;
  RTCScene scene = nullptr;  ///< handle's, for the calls
  std::atomic<int64_t> bytes{0};
  double build_ms = 0;
  bool robust = true, high_quality = true;

  /// The same geometry in a scene that takes a filter from the call's context
  /// (RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION): for rays that skip a triangle
  /// (TraceOptions::skip_prims), built on their first call. The scene the benchmarks time keeps
  /// Embree's flags as configured; a filter is what an Embree user would write for this.
  RTCScene filtered() const {
    std::call_once(filtered_once_, [&] {
      filtered_.reset(rtcNewScene(device.get()));
      rtcSetSceneFlags(filtered_.get(), (robust ? RTC_SCENE_FLAG_ROBUST : RTC_SCENE_FLAG_NONE) | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
      rtcSetSceneBuildQuality(filtered_.get(), high_quality ? RTC_BUILD_QUALITY_HIGH : RTC_BUILD_QUALITY_MEDIUM);
      rtcAttachGeometry(filtered_.get(), rtcGetGeometry(scene, 0));  // a geometry may belong to several scenes
      rtcCommitScene(filtered_.get());
    });
    if (rtcGetDeviceError(device.get()) != RTC_ERROR_NONE) throw Error("Embree: the filtered scene's build failed");
    return filtered_.get();
  }

  EmbreeScene(const Mesh& mesh, bool robust_flag, bool high) : device(rtcNewDevice(nullptr)), robust(robust_flag), high_quality(high) {
    if (!device) throw Error("Embree: cannot create a device");
    const auto t0 = std::chrono::steady_clock::now();  // the build, not the device's start
    rtcSetDeviceMemoryMonitorFunction(device.get(), count_bytes, &bytes);
    handle.reset(rtcNewScene(device.get()));
    scene = handle.get();
    rtcSetSceneFlags(scene, robust ? RTC_SCENE_FLAG_ROBUST : RTC_SCENE_FLAG_NONE);
    rtcSetSceneBuildQuality(scene, high_quality ? RTC_BUILD_QUALITY_HIGH : RTC_BUILD_QUALITY_MEDIUM);
    const GeometryHandle geom(rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE));
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertex_count()));
    auto* i = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), mesh.triangle_count()));
    if (!v || !i) throw Error("Embree: cannot allocate geometry buffers");
    std::copy(mesh.positions.begin(), mesh.positions.end(), v);
    std::copy(mesh.indices.begin(), mesh.indices.end(), i);
    rtcCommitGeometry(geom.get());
    rtcAttachGeometry(scene, geom.get());
    rtcCommitScene(scene);
    if (rtcGetDeviceError(device.get()) != RTC_ERROR_NONE) throw Error("Embree: scene build failed");
    build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }

 private:
  mutable std::once_flag filtered_once_;
  mutable SceneHandle filtered_;
};

/// A call's context with the rays' triangles to skip (Embree's documented way to give a filter
/// per-call data: a larger struct that begins with the context). Rays carry their batch index
/// in `id`.
struct SkipContext {
  RTCIntersectContext context;
  const int32_t* skip;
};

void skip_filter(const RTCFilterFunctionNArguments* args) {
  const int32_t* skip = reinterpret_cast<const SkipContext*>(args->context)->skip;
  for (unsigned i = 0; i < args->N; ++i)
    if (args->valid[i] && static_cast<int32_t>(RTCHitN_primID(args->hit, args->N, i)) == skip[RTCRayN_id(args->ray, args->N, i)])
      args->valid[i] = 0;
}

/// The layouts Embree's calls take rays in. Each holds a batch's rays, sets ray i, traces the
/// rays [begin, end) (begin a multiple of `group`, the rays of one call) and reads ray i's
/// answer back.
struct SingleRays {  // rtcIntersect1 / rtcOccluded1, and rtcIntersect1M streams of them
  size_t group = 1;
  std::vector<RTCRayHit> r;
  void resize(size_t n) { r.resize(n); }
  void set(size_t i, const EmbreeRay& e) {
    RTCRayHit& h = r[i];
    h = RTCRayHit{};
    h.ray.id = static_cast<unsigned>(i);
    h.ray.org_x = e.org[0], h.ray.org_y = e.org[1], h.ray.org_z = e.org[2];
    h.ray.dir_x = e.dir[0], h.ray.dir_y = e.dir[1], h.ray.dir_z = e.dir[2];
    h.ray.tnear = e.tnear, h.ray.tfar = e.tfar;
    h.ray.mask = UINT_MAX;
    h.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  }
  void call(RTCScene s, RTCIntersectContext* c, bool any, size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) any ? rtcOccluded1(s, c, &r[i].ray) : rtcIntersect1(s, c, &r[i]);
  }
  float tfar(size_t i) const { return r[i].ray.tfar; }
  unsigned geom(size_t i) const { return r[i].hit.geomID; }
  unsigned prim(size_t i) const { return r[i].hit.primID; }
  float u(size_t i) const { return r[i].hit.u; }
  float v(size_t i) const { return r[i].hit.v; }
};

struct StreamRays : SingleRays {  // rtcIntersect1M / rtcOccluded1M, `group` rays a call
  explicit StreamRays(size_t stream_rays) { group = stream_rays; }
  void call(RTCScene s, RTCIntersectContext* c, bool any, size_t begin, size_t end) {
    for (size_t b = begin; b < end; b += group) {
      const auto m = static_cast<unsigned>(std::min(group, end - b));
      any ? rtcOccluded1M(s, c, &r[b].ray, m, sizeof(RTCRayHit)) : rtcIntersect1M(s, c, &r[b], m, sizeof(RTCRayHit));
    }
  }
};

/// Embree's packet types and calls by width.
template <int K>
struct PacketCall;
template <>
struct PacketCall<4> {
  using RayHit = RTCRayHit4;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcIntersect4(valid, s, c, r); }
  static void occluded(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcOccluded4(valid, s, c, &r->ray); }
};
template <>
struct PacketCall<8> {
  using RayHit = RTCRayHit8;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcIntersect8(valid, s, c, r); }
  static void occluded(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcOccluded8(valid, s, c, &r->ray); }
};
template <>
struct PacketCall<16> {
  using RayHit = RTCRayHit16;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcIntersect16(valid, s, c, r); }
  static void occluded(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcOccluded16(valid, s, c, &r->ray); }
};

template <int K>
struct PacketRays {  // rtcIntersect4/8/16 / rtcOccluded4/8/16: K consecutive rays a packet
  size_t group = K;
  struct alignas(64) Packet {
    int valid[K];
    typename PacketCall<K>::RayHit rh;
  };
  std::vector<Packet> p;
  void resize(size_t n) {
    p.resize((n + K - 1) / K);
    for (Packet& q : p) std::fill(q.valid, q.valid + K, 0);  // the last packet's unused lanes
  }
  void set(size_t i, const EmbreeRay& e) {
    Packet& q = p[i / K];
    const size_t k = i % K;
    auto& r = q.rh.ray;
    q.valid[k] = e.active ? -1 : 0;
    r.org_x[k] = e.org[0], r.org_y[k] = e.org[1], r.org_z[k] = e.org[2];
    r.dir_x[k] = e.dir[0], r.dir_y[k] = e.dir[1], r.dir_z[k] = e.dir[2];
    r.tnear[k] = e.tnear, r.tfar[k] = e.tfar, r.time[k] = 0.0f;
    r.mask[k] = UINT_MAX, r.id[k] = static_cast<unsigned>(i), r.flags[k] = 0;
    q.rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
  }
  void call(RTCScene s, RTCIntersectContext* c, bool any, size_t begin, size_t end) {
    for (size_t b = begin; b < end; b += K)
      any ? PacketCall<K>::occluded(p[b / K].valid, s, c, &p[b / K].rh) : PacketCall<K>::intersect(p[b / K].valid, s, c, &p[b / K].rh);
  }
  float tfar(size_t i) const { return p[i / K].rh.ray.tfar[i % K]; }
  unsigned geom(size_t i) const { return p[i / K].rh.hit.geomID[i % K]; }
  unsigned prim(size_t i) const { return p[i / K].rh.hit.primID[i % K]; }
  float u(size_t i) const { return p[i / K].rh.hit.u[i % K]; }
  float v(size_t i) const { return p[i / K].rh.hit.v[i % K]; }
};

struct FieldStreamRays {  // rtcIntersectNp / rtcOccludedNp: `group` rays a call, a field per array
  explicit FieldStreamRays(size_t stream_rays) : group(stream_rays) {}
  size_t group;
  std::vector<float> org_x, org_y, org_z, tnear, dir_x, dir_y, dir_z, time, tfar_, ng_x, ng_y, ng_z, u_, v_;
  std::vector<unsigned> mask, id, flags, prim_, geom_, inst;
  void resize(size_t n) {
    for (auto* f : {&org_x, &org_y, &org_z, &tnear, &dir_x, &dir_y, &dir_z, &time, &tfar_, &ng_x, &ng_y, &ng_z, &u_, &v_}) f->resize(n);
    for (auto* f : {&mask, &id, &flags, &prim_, &geom_, &inst}) f->resize(n);
  }
  void set(size_t i, const EmbreeRay& e) {
    org_x[i] = e.org[0], org_y[i] = e.org[1], org_z[i] = e.org[2];
    dir_x[i] = e.dir[0], dir_y[i] = e.dir[1], dir_z[i] = e.dir[2];
    tnear[i] = e.tnear, tfar_[i] = e.tfar, time[i] = 0.0f;
    mask[i] = UINT_MAX, id[i] = static_cast<unsigned>(i), flags[i] = 0;
    geom_[i] = RTC_INVALID_GEOMETRY_ID, inst[i] = RTC_INVALID_GEOMETRY_ID;
  }
  void call(RTCScene scene, RTCIntersectContext* c, bool any, size_t begin, size_t end) {
    for (size_t b = begin; b < end; b += group) {
      RTCRayHitNp p;
      p.ray = {&org_x[b], &org_y[b], &org_z[b], &tnear[b], &dir_x[b], &dir_y[b], &dir_z[b], &time[b], &tfar_[b], &mask[b], &id[b], &flags[b]};
      p.hit.Ng_x = &ng_x[b], p.hit.Ng_y = &ng_y[b], p.hit.Ng_z = &ng_z[b], p.hit.u = &u_[b], p.hit.v = &v_[b];
      p.hit.primID = &prim_[b], p.hit.geomID = &geom_[b];
      for (auto& i : p.hit.instID) i = &inst[b];
      const auto m = static_cast<unsigned>(std::min(group, end - b));
      any ? rtcOccludedNp(scene, c, &p.ray, m) : rtcIntersectNp(scene, c, &p, m);
    }
  }
  float tfar(size_t i) const { return tfar_[i]; }
  unsigned geom(size_t i) const { return geom_[i]; }
  unsigned prim(size_t i) const { return prim_[i]; }
  float u(size_t i) const { return u_[i]; }
  float v(size_t i) const { return v_[i]; }
};

/// A batch of rays in one of Embree's layouts: prepared (converted) on every core, traced by
/// run() on every core, answered by the contract in hits().
template <class Layout>
class EmbreeBatch final : public PreparedTrace {
 public:
  EmbreeBatch(std::shared_ptr<const EmbreeScene> scene, Layout layout, const Ray* rays, size_t n, const TraceOptions& options, bool coherent)
      : scene_(std::move(scene)), rays_(rays), n_(n), options_(options), coherent_(coherent), embree_(n), layout_(std::move(layout)),
        task_(std::max<size_t>(1024, layout_.group)) {
    layout_.resize(n);
    parallel_for(n, task_, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) layout_.set(i, embree_[i] = EmbreeRay(rays[i]));
    }, options.threads);
  }
  void run() override {
    const bool any = options_.query == Query::Any;
    const RTCScene scene = options_.skip_prims ? scene_->filtered() : scene_->scene;
    parallel_for(n_, task_, [&](size_t begin, size_t end) {
      SkipContext ctx;
      rtcInitIntersectContext(&ctx.context);
      if (coherent_) ctx.context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      ctx.skip = options_.skip_prims;
      if (ctx.skip) ctx.context.filter = skip_filter;
      layout_.call(scene, &ctx.context, any, begin, end);
    }, options_.threads);
  }
  void hits(Hit* out) const override {
    const bool any = options_.query == Query::Any;
    parallel_for(n_, task_, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i)
        out[i] = any ? embree_[i].occluded(rays_[i], layout_.tfar(i))
                     : embree_[i].closest(rays_[i], layout_.geom(i), layout_.tfar(i), layout_.prim(i), layout_.u(i), layout_.v(i));
    }, options_.threads);
  }

 private:
  std::shared_ptr<const EmbreeScene> scene_;
  const Ray* rays_;
  size_t n_;
  TraceOptions options_;
  bool coherent_;
  std::vector<EmbreeRay> embree_;
  Layout layout_;
  size_t task_;  ///< rays a task: a whole number of packets or streams (sizes are powers of two)
};

class EmbreeAccelerator final : public Accelerator {
 public:
  EmbreeAccelerator(std::shared_ptr<const EmbreeScene> scene, const EmbreeConfig& config) : scene_(std::move(scene)), config_(config) {}
  Backend backend() const override { return config_.call == EmbreeConfig::Call::Packet8 ? Backend::Embree8 : Backend::Embree; }
  std::string name() const override { return embree_config_name(config_); }

  bool trace_rays(const Ray* rays, Hit* hits, size_t n, const TraceOptions& options, RayStats*) const override {
    const auto batch = prepare(rays, n, options);
    batch->run();
    batch->hits(hits);
    return false;
  }
  std::unique_ptr<PreparedTrace> prepare(const Ray* rays, size_t n, const TraceOptions& options) const override {
    using Call = EmbreeConfig::Call;
    switch (config_.call) {
      case Call::One: return batch(SingleRays{}, rays, n, options);
      case Call::Packet4: return batch(PacketRays<4>{}, rays, n, options);
      case Call::Packet8: return batch(PacketRays<8>{}, rays, n, options);
      case Call::Packet16: return batch(PacketRays<16>{}, rays, n, options);
      case Call::Stream: return batch(StreamRays(config_.stream_rays), rays, n, options);
      case Call::StreamSoa: return batch(FieldStreamRays(config_.stream_rays), rays, n, options);
    }
    throw Error("Embree: unknown call");
  }

  std::vector<MemoryUse> memory() const override { return {{"embree", static_cast<uint64_t>(scene_->bytes.load())}}; }
  std::vector<std::pair<std::string, double>> build_ms() const override { return {{"embree_build", scene_->build_ms}}; }

 private:
  template <class Layout>
  std::unique_ptr<PreparedTrace> batch(Layout layout, const Ray* rays, size_t n, const TraceOptions& options) const {
    return std::make_unique<EmbreeBatch<Layout>>(scene_, std::move(layout), rays, n, options, config_.coherent);
  }

  std::shared_ptr<const EmbreeScene> scene_;
  EmbreeConfig config_;
};

}  // namespace

bool embree_available() { return true; }

std::vector<std::unique_ptr<Accelerator>> make_embree_accelerators(const Mesh& mesh, const std::vector<EmbreeConfig>& configs) {
  std::map<std::pair<bool, bool>, std::shared_ptr<const EmbreeScene>> scenes;
  std::vector<std::unique_ptr<Accelerator>> out;
  for (const EmbreeConfig& c : configs) {
    auto& scene = scenes[{c.robust, c.high_quality}];
    if (!scene) scene = std::make_shared<const EmbreeScene>(mesh, c.robust, c.high_quality);
    out.push_back(std::make_unique<EmbreeAccelerator>(scene, c));
  }
  return out;
}

}  // namespace octrace

#else

namespace octrace {
bool embree_available() { return false; }
std::vector<std::unique_ptr<Accelerator>> make_embree_accelerators(const Mesh&, const std::vector<EmbreeConfig>&) {
  throw Error("octrace was built without Embree (install libembree-dev and rebuild)");
}
}  // namespace octrace

#endif
