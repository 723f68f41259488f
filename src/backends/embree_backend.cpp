#include "embree_backend.h"

#include "octrace/error.h"

#if defined(OCTRACE_HAVE_EMBREE)
#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>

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
/// benchmarks, are handed over as they are.
struct EmbreeRay {
  float org[3], dir[3], tnear, tfar;
  double scale = 1.0;   ///< t = offset + scale * Embree's t
  double offset = 0.0;

  EmbreeRay() = default;
  explicit EmbreeRay(const Ray& r) {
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
  /// Embree's answer as the contract's: t back in the ray's units, inside the window, a float.
  Hit hit(const Ray& r, float t, uint32_t prim, float u, float v) const {
    const double back = offset + static_cast<double>(t) / scale;
    if (!in_window(back, r.tmin, r.tmax)) return {};
    return {static_cast<float>(back), static_cast<int32_t>(prim), u, v};
  }
};

class EmbreeAccelerator final : public Accelerator {
 public:
  EmbreeAccelerator(const Mesh& mesh, bool packets) : packets_(packets) {
    const auto t0 = std::chrono::steady_clock::now();
    device_ = rtcNewDevice(nullptr);
    if (!device_) throw Error("Embree: cannot create a device");
    rtcSetDeviceMemoryMonitorFunction(device_, count_bytes, &bytes_);
    scene_ = rtcNewScene(device_);
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertex_count()));
    auto* i = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), mesh.triangle_count()));
    if (!v || !i) throw Error("Embree: cannot allocate geometry buffers");
    std::copy(mesh.positions.begin(), mesh.positions.end(), v);
    std::copy(mesh.indices.begin(), mesh.indices.end(), i);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene_, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene_);
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE) throw Error("Embree: scene build failed");
    build_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  ~EmbreeAccelerator() override {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
  }
  Backend backend() const override { return packets_ ? Backend::Embree8 : Backend::Embree; }

  bool trace(const Ray* rays, Hit* hits, size_t n, const TraceOptions& options, RayStats*) const override {
    const bool any = options.query == Query::Any;
    parallel_for(n, 1024, [&](size_t begin, size_t end) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      if (packets_) {
        for (size_t b = begin; b < end; b += 8) trace8(ctx, rays + b, hits + b, std::min<size_t>(8, end - b), any);
      } else {
        for (size_t k = begin; k < end; ++k) hits[k] = trace1(ctx, rays[k], any);
      }
    }, options.threads);
    return false;
  }

  std::vector<MemoryUse> memory() const override { return {{"embree", static_cast<uint64_t>(bytes_.load())}}; }
  std::vector<std::pair<std::string, double>> build_ms() const override { return {{"embree_build", build_ms_}}; }

 private:
  Hit trace1(RTCIntersectContext& ctx, const Ray& r, bool any) const {
    Hit h;
    if (!is_valid(r)) return h;
    const EmbreeRay e(r);
    RTCRayHit rh{};
    rh.ray.org_x = e.org[0]; rh.ray.org_y = e.org[1]; rh.ray.org_z = e.org[2];
    rh.ray.dir_x = e.dir[0]; rh.ray.dir_y = e.dir[1]; rh.ray.dir_z = e.dir[2];
    rh.ray.tnear = e.tnear;
    rh.ray.tfar = e.tfar;
    rh.ray.mask = UINT_MAX;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    if (any) {
      rtcOccluded1(scene_, &ctx, &rh.ray);
      if (rh.ray.tfar < 0.0f) { h.t = r.tmin; h.prim = kOccluded; }
      return h;
    }
    rtcIntersect1(scene_, &ctx, &rh);
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) h = e.hit(r, rh.ray.tfar, rh.hit.primID, rh.hit.u, rh.hit.v);
    return h;
  }

  void trace8(RTCIntersectContext& ctx, const Ray* r, Hit* out, size_t n, bool any) const {
    alignas(32) int valid[8];
    alignas(32) RTCRayHit8 rh;
    EmbreeRay lanes[8];
    for (size_t k = 0; k < 8; ++k) {
      const bool ok = k < n && is_valid(r[k]);
      valid[k] = ok ? -1 : 0;
      const EmbreeRay& q = lanes[k] = EmbreeRay(ok ? r[k] : r[0]);  // an invalid lane carries ray 0, unread
      rh.ray.org_x[k] = q.org[0]; rh.ray.org_y[k] = q.org[1]; rh.ray.org_z[k] = q.org[2];
      rh.ray.dir_x[k] = q.dir[0]; rh.ray.dir_y[k] = q.dir[1]; rh.ray.dir_z[k] = q.dir[2];
      rh.ray.tnear[k] = q.tnear;
      rh.ray.tfar[k] = q.tfar;
      rh.ray.time[k] = 0.0f;
      rh.ray.mask[k] = UINT_MAX;
      rh.ray.flags[k] = 0;
      rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    }
    if (any) rtcOccluded8(valid, scene_, &ctx, &rh.ray);
    else rtcIntersect8(valid, scene_, &ctx, &rh);
    for (size_t k = 0; k < n; ++k) {
      Hit h;
      if (valid[k]) {
        if (any) {
          if (rh.ray.tfar[k] < 0.0f) { h.t = r[k].tmin; h.prim = kOccluded; }
        } else if (rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
          h = lanes[k].hit(r[k], rh.ray.tfar[k], rh.hit.primID[k], rh.hit.u[k], rh.hit.v[k]);
        }
      }
      out[k] = h;
    }
  }

  bool packets_;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::atomic<int64_t> bytes_{0};
  double build_ms_ = 0;
};

}  // namespace

bool embree_available() { return true; }
std::unique_ptr<Accelerator> make_embree_accelerator(const Mesh& mesh, bool packets) {
  return std::make_unique<EmbreeAccelerator>(mesh, packets);
}

}  // namespace octrace

#else

namespace octrace {
bool embree_available() { return false; }
std::unique_ptr<Accelerator> make_embree_accelerator(const Mesh&, bool) {
  throw Error("octrace was built without Embree (install libembree-dev and rebuild)");
}
}  // namespace octrace

#endif
