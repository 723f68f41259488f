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

#include "../cpu/parallel.h"

namespace octrace {

namespace {

/// Embree reports its allocations through this callback: the only honest measure of its memory.
bool count_bytes(void* user, ssize_t bytes, bool /*post*/) {
  static_cast<std::atomic<int64_t>*>(user)->fetch_add(bytes);
  return true;
}

// Any-hit answers from Embree say only that something is hit: prim is kOccluded, t is tmin.
constexpr int32_t kOccluded = INT32_MAX;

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
  Hit occluded(const Ray& r, float tfar_after) const {
    Hit h;
    if (active && tfar_after < 0.0f) h.t = r.tmin, h.prim = kOccluded;
    return h;
  }
};

/// A device and a committed scene: one per scene flags and build quality.
struct EmbreeScene {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::atomic<int64_t> bytes{0};
  double build_ms = 0;

  EmbreeScene(const Mesh& mesh, bool robust, bool high_quality) {
    device = rtcNewDevice(nullptr);
    if (!device) throw Error("Embree: cannot create a device");
    const auto t0 = std::chrono::steady_clock::now();  // the build, not the device's start
    rtcSetDeviceMemoryMonitorFunction(device, count_bytes, &bytes);
    scene = rtcNewScene(device);
    rtcSetSceneFlags(scene, robust ? RTC_SCENE_FLAG_ROBUST : RTC_SCENE_FLAG_NONE);
    rtcSetSceneBuildQuality(scene, high_quality ? RTC_BUILD_QUALITY_HIGH : RTC_BUILD_QUALITY_MEDIUM);
    RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertex_count()));
    auto* i = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), mesh.triangle_count()));
    if (!v || !i) throw Error("Embree: cannot allocate geometry buffers");
    std::copy(mesh.positions.begin(), mesh.positions.end(), v);
    std::copy(mesh.indices.begin(), mesh.indices.end(), i);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene);
    if (rtcGetDeviceError(device) != RTC_ERROR_NONE) throw Error("Embree: scene build failed");
    build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  ~EmbreeScene() {
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
  }
};

/// Embree's packet types and calls by width.
template <int K>
struct Packet;
template <>
struct Packet<4> {
  using RayHit = RTCRayHit4;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcIntersect4(valid, s, c, r); }
  static void occluded(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcOccluded4(valid, s, c, &r->ray); }
};
template <>
struct Packet<8> {
  using RayHit = RTCRayHit8;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcIntersect8(valid, s, c, r); }
  static void occluded(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcOccluded8(valid, s, c, &r->ray); }
};
template <>
struct Packet<16> {
  using RayHit = RTCRayHit16;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcIntersect16(valid, s, c, r); }
  static void occluded(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcOccluded16(valid, s, c, &r->ray); }
};

/// Rays in Embree's field-per-array layout: a packet's lanes, or a stream's (RTCRayHitNp).
template <int N>
struct alignas(64) FieldArrays {
  float org_x[N], org_y[N], org_z[N], tnear[N], dir_x[N], dir_y[N], dir_z[N], time[N], tfar[N];
  unsigned mask[N], id[N], flags[N];
  float ng_x[N], ng_y[N], ng_z[N], u[N], v[N];
  unsigned prim[N], geom[N], inst[N];

  void set(int k, const EmbreeRay& e) {
    org_x[k] = e.org[0], org_y[k] = e.org[1], org_z[k] = e.org[2];
    dir_x[k] = e.dir[0], dir_y[k] = e.dir[1], dir_z[k] = e.dir[2];
    tnear[k] = e.tnear, tfar[k] = e.tfar, time[k] = 0.0f;
    mask[k] = UINT_MAX, id[k] = 0, flags[k] = 0;
    geom[k] = RTC_INVALID_GEOMETRY_ID, inst[k] = RTC_INVALID_GEOMETRY_ID;
  }
  RTCRayHitNp pointers() {
    RTCRayHitNp p;
    p.ray = {org_x, org_y, org_z, tnear, dir_x, dir_y, dir_z, time, tfar, mask, id, flags};
    p.hit.Ng_x = ng_x, p.hit.Ng_y = ng_y, p.hit.Ng_z = ng_z, p.hit.u = u, p.hit.v = v;
    p.hit.primID = prim, p.hit.geomID = geom;
    for (auto& i : p.hit.instID) i = inst;
    return p;
  }
};

class EmbreeAccelerator final : public Accelerator {
 public:
  EmbreeAccelerator(std::shared_ptr<const EmbreeScene> scene, const EmbreeConfig& config) : scene_(std::move(scene)), config_(config) {}
  Backend backend() const override { return config_.call == EmbreeConfig::Call::Packet8 ? Backend::Embree8 : Backend::Embree; }
  std::string name() const override { return embree_config_name(config_); }

  bool trace(const Ray* rays, Hit* hits, size_t n, const TraceOptions& options, RayStats*) const override {
    const bool any = options.query == Query::Any;
    using Call = EmbreeConfig::Call;
    parallel_for(n, 1024, [&](size_t begin, size_t end) {  // 1024: a whole number of streams
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      if (config_.coherent) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      auto in_groups = [&](size_t width, auto&& group) {
        for (size_t b = begin; b < end; b += width) group(ctx, rays + b, hits + b, std::min(width, end - b), any);
      };
      switch (config_.call) {
        case Call::One: in_groups(1, [&](auto& c, const Ray* r, Hit* h, size_t, bool a) { *h = one(c, *r, a); }); break;
        case Call::Packet4: in_groups(4, [&](auto&&... x) { packet<4>(x...); }); break;
        case Call::Packet8: in_groups(8, [&](auto&&... x) { packet<8>(x...); }); break;
        case Call::Packet16: in_groups(16, [&](auto&&... x) { packet<16>(x...); }); break;
        case Call::Stream: in_groups(kEmbreeStreamRays, [&](auto&&... x) { stream(x...); }); break;
        case Call::StreamSoa: in_groups(kEmbreeStreamRays, [&](auto&&... x) { stream_soa(x...); }); break;
      }
    }, options.threads);
    return false;
  }

  std::vector<MemoryUse> memory() const override { return {{"embree", static_cast<uint64_t>(scene_->bytes.load())}}; }
  std::vector<std::pair<std::string, double>> build_ms() const override { return {{"embree_build", scene_->build_ms}}; }

 private:
  Hit one(RTCIntersectContext& ctx, const Ray& r, bool any) const {
    const EmbreeRay e(r);
    if (!e.active) return {};
    RTCRayHit rh{};
    set_ray(rh, e);
    if (any) {
      rtcOccluded1(scene_->scene, &ctx, &rh.ray);
      return e.occluded(r, rh.ray.tfar);
    }
    rtcIntersect1(scene_->scene, &ctx, &rh);
    return e.closest(r, rh.hit.geomID, rh.ray.tfar, rh.hit.primID, rh.hit.u, rh.hit.v);
  }

  template <int K>
  void packet(RTCIntersectContext& ctx, const Ray* r, Hit* out, size_t n, bool any) const {
    alignas(64) int valid[K];
    alignas(64) typename Packet<K>::RayHit rh;
    EmbreeRay lanes[K];
    for (int k = 0; k < K; ++k) {
      if (static_cast<size_t>(k) < n) lanes[k] = EmbreeRay(r[k]);
      const EmbreeRay& q = lanes[k];
      valid[k] = q.active ? -1 : 0;
      rh.ray.org_x[k] = q.org[0], rh.ray.org_y[k] = q.org[1], rh.ray.org_z[k] = q.org[2];
      rh.ray.dir_x[k] = q.dir[0], rh.ray.dir_y[k] = q.dir[1], rh.ray.dir_z[k] = q.dir[2];
      rh.ray.tnear[k] = q.tnear, rh.ray.tfar[k] = q.tfar, rh.ray.time[k] = 0.0f;
      rh.ray.mask[k] = UINT_MAX, rh.ray.id[k] = 0, rh.ray.flags[k] = 0;
      rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    }
    if (any) Packet<K>::occluded(valid, scene_->scene, &ctx, &rh);
    else Packet<K>::intersect(valid, scene_->scene, &ctx, &rh);
    for (size_t k = 0; k < n; ++k)
      out[k] = any ? lanes[k].occluded(r[k], rh.ray.tfar[k]) : lanes[k].closest(r[k], rh.hit.geomID[k], rh.ray.tfar[k], rh.hit.primID[k], rh.hit.u[k], rh.hit.v[k]);
  }

  void stream(RTCIntersectContext& ctx, const Ray* r, Hit* out, size_t n, bool any) const {
    alignas(64) RTCRayHit rh[kEmbreeStreamRays];
    EmbreeRay e[kEmbreeStreamRays];
    for (size_t k = 0; k < n; ++k) {
      e[k] = EmbreeRay(r[k]);
      rh[k] = RTCRayHit{};
      set_ray(rh[k], e[k]);
    }
    const auto m = static_cast<unsigned>(n);
    if (any) rtcOccluded1M(scene_->scene, &ctx, &rh[0].ray, m, sizeof(RTCRayHit));
    else rtcIntersect1M(scene_->scene, &ctx, rh, m, sizeof(RTCRayHit));
    for (size_t k = 0; k < n; ++k)
      out[k] = any ? e[k].occluded(r[k], rh[k].ray.tfar) : e[k].closest(r[k], rh[k].hit.geomID, rh[k].ray.tfar, rh[k].hit.primID, rh[k].hit.u, rh[k].hit.v);
  }

  void stream_soa(RTCIntersectContext& ctx, const Ray* r, Hit* out, size_t n, bool any) const {
    FieldArrays<kEmbreeStreamRays> f;
    EmbreeRay e[kEmbreeStreamRays];
    for (size_t k = 0; k < n; ++k) f.set(static_cast<int>(k), e[k] = EmbreeRay(r[k]));
    const RTCRayHitNp p = f.pointers();
    const auto m = static_cast<unsigned>(n);
    if (any) rtcOccludedNp(scene_->scene, &ctx, &p.ray, m);
    else rtcIntersectNp(scene_->scene, &ctx, &p, m);
    for (size_t k = 0; k < n; ++k)
      out[k] = any ? e[k].occluded(r[k], f.tfar[k]) : e[k].closest(r[k], f.geom[k], f.tfar[k], f.prim[k], f.u[k], f.v[k]);
  }

  static void set_ray(RTCRayHit& rh, const EmbreeRay& e) {
    rh.ray.org_x = e.org[0], rh.ray.org_y = e.org[1], rh.ray.org_z = e.org[2];
    rh.ray.dir_x = e.dir[0], rh.ray.dir_y = e.dir[1], rh.ray.dir_z = e.dir[2];
    rh.ray.tnear = e.tnear, rh.ray.tfar = e.tfar;
    rh.ray.mask = UINT_MAX;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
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
