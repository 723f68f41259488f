// Scene (scene.h): geometries merged into one mesh (Mesh::append_geometry), so that one
// accelerator answers for all of them and a hit's triangle tells its geometry and face.
#include "octrace/scene.h"

#include <algorithm>
#include <cmath>

#include "../cpu/parallel.h"
#include "../cpu/ray_grid.h"
#include "octrace/error.h"
#include "../cpu/trace.h"
#include "closest_points.h"

namespace octrace {

namespace {

/// Rays per slice on the CPU: 4096, small enough to stay in the cache between reading the rays,
/// tracing them and writing the answers; for a camera's rays in rows (ray_grid.h), whole bands
/// of 8 rows, so that the octree traces each slice in its tiles (docs/design.md, "A camera's
/// rays: the descent"): Open3D's create_rays_pinhole lays its rays out so.
size_t cpu_slice(const RayRows& rays, const Accelerator& accel) {
  constexpr size_t kSlice = 4096, kProbe = size_t{1} << 17;
  const Octree* octree = accel.octree();
  if (!octree || rays.count < 2 * kSlice) return kSlice;
  std::vector<Ray> probe(std::min(rays.count, kProbe));
  for (size_t i = 0; i < probe.size(); ++i) probe[i] = rays[i];
  const RayGrid grid = find_grid(probe.data(), probe.size(), octree->root_size());
  if (!grid.width) return kSlice;
  const size_t band = 8 * grid.width;
  return band * ((kSlice + band - 1) / band);
}

bool is_octree_path(const std::string& path) { return path.size() >= 4 && path.compare(path.size() - 4, 4, ".oct") == 0; }

void expect_geometry(const Mesh& mesh) {
  if (mesh.triangle_count() == 0) throw ArgumentError("the scene has no geometry: add_triangles() first");
}

/// Row i of the outputs that name the triangle a point lies on (a hit's, a nearest point's):
/// its geometry, its face, its weights (u, v) and its unit normal; where there is none, ids
/// kInvalidId and zeros, as Open3D writes a miss. A null output is not asked.
void write_surface(const Mesh& mesh, const std::vector<Vec3>& normals, size_t i, bool found, uint32_t prim, float u, float v,
                   uint32_t* geometry_ids, uint32_t* primitive_ids, float* uvs, float* unit_normals) {
  if (geometry_ids) geometry_ids[i] = found ? mesh.geometry_of(prim) : kInvalidId;
  if (primitive_ids) primitive_ids[i] = found ? mesh.face_of(prim) : kInvalidId;
  if (uvs) {
    uvs[2 * i] = found ? u : 0.0f;
    uvs[2 * i + 1] = found ? v : 0.0f;
  }
  if (unit_normals) {
    const Vec3 normal = found ? normals[prim] : Vec3{0, 0, 0};
    for (int a = 0; a < 3; ++a) unit_normals[3 * i + a] = normal[a];
  }
}

}  // namespace

// An unknown or unavailable backend is refused now, not at the first query.
Scene::Scene(SceneOptions options) : options_(std::move(options)), backend_(parse_backend(options_.backend)) {}
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;
Scene::~Scene() = default;

/// A scene read from an .oct file: its octree is the octree backend, or is kept for lists and
/// files beside another backend built from its triangles.
Scene Scene::from_octree(Octree octree, SceneOptions options) {
  Scene scene(std::move(options));
  scene.add_mesh(mesh_from_octree(octree));
  if (scene.backend_ == Backend::Octree) scene.accel_ = make_accelerator(std::move(octree));
  else scene.own_octree_ = std::make_unique<Octree>(std::move(octree));
  return scene;
}

Scene Scene::load(const std::string& path, SceneOptions options) {
  if (is_octree_path(path)) return from_octree(load_octree(path), std::move(options));
  Scene scene(std::move(options));
  scene.add_mesh(load_mesh(path));
  return scene;
}

Scene Scene::from_octree_bytes(const std::string& name, const std::string& bytes, SceneOptions options) {
  return from_octree(parse_octree(name, bytes), std::move(options));
}

uint32_t Scene::add_triangles(const float* vertices, size_t vertex_count, const uint32_t* triangles, size_t triangle_count) {
  if (vertex_count == 0) throw ArgumentError("vertices: an empty array (a mesh needs at least three vertices)");
  if (triangle_count == 0) throw ArgumentError("triangles: an empty array (a mesh needs at least one triangle)");
  for (size_t i = 0; i < 3 * vertex_count; ++i)
    if (!std::isfinite(vertices[i]))
      throw ArgumentError("vertices: row " + std::to_string(i / 3) + " has a NaN or infinite coordinate");
  for (size_t i = 0; i < 3 * triangle_count; ++i)
    if (triangles[i] >= vertex_count)
      throw ArgumentError("triangles: row " + std::to_string(i / 3) + " names vertex " + std::to_string(triangles[i]) + " of " +
                          std::to_string(vertex_count));
  Mesh m;
  m.name = "geometry " + std::to_string(geometry_count());
  m.positions.assign(vertices, vertices + 3 * vertex_count);
  m.indices.assign(triangles, triangles + 3 * triangle_count);
  return add_mesh(m);
}

uint32_t Scene::add_mesh(const Mesh& mesh) {
  std::lock_guard<std::mutex> hold(*lock_);
  if (mesh.triangle_count() == 0) throw ArgumentError(mesh.name + ": no triangles");
  accel_.reset();
  own_octree_.reset();
  point_bvh_.reset();
  const uint32_t id = mesh_.append_geometry(mesh);
  const std::vector<Vec3> normals = face_normals(mesh);
  normals_.insert(normals_.end(), normals.begin(), normals.end());
  return id;
}

uint32_t Scene::geometry_count() const {
  if (mesh_.triangle_count() == 0) return 0;
  return mesh_.geometry_first.empty() ? 1 : static_cast<uint32_t>(mesh_.geometry_first.size());
}

void Scene::commit() {
  std::lock_guard<std::mutex> hold(*lock_);
  if (accel_) return;
  expect_geometry(mesh_);
  accel_ = make_accelerator(options_.backend, mesh_, options_.octree);
}

const Accelerator& Scene::accelerator() {
  commit();
  return *accel_;
}

template <class Answer>
void Scene::trace_in_slices(const RayRows& rays, Query query, unsigned threads, const Answer& answer) {
  commit();
  // Slices (cpu_slice); a GPU backend takes the batch whole (one upload, one launch).
  const bool device = backend_ == Backend::CudaOctree || backend_ == Backend::CudaBvh;
  const size_t slice = device ? std::max<size_t>(rays.count, 1) : cpu_slice(rays, *accel_);
  struct Scratch {
    std::vector<Ray> rays;
    std::vector<Hit> hits;
  };
  std::vector<Scratch> scratch(worker_count(rays.count, slice, device ? 1 : threads));
  parallel_for_workers(rays.count, slice, [&](size_t begin, size_t end, unsigned worker) {
    std::vector<Ray>& r = scratch[worker].rays;  // kept from slice to slice: no allocation (and no page faults) per slice
    std::vector<Hit>& h = scratch[worker].hits;
    r.resize(end - begin), h.resize(end - begin);
    for (size_t i = begin; i < end; ++i) r[i - begin] = rays[i];
    TraceOptions options{query, device ? threads : 1};
    options.skip_prims = rays.skip ? rays.skip + begin : nullptr;
    accel_->trace(r.data(), h.data(), r.size(), options);
    answer(begin, h.data(), h.size());
  }, device ? 1 : threads);
}

void Scene::cast_rays(const RayRows& rays, const CastResult& out, unsigned threads) {
  trace_in_slices(rays, Query::Closest, threads, [&](size_t first, const Hit* hits, size_t n) {
    for (size_t k = 0; k < n; ++k) {
      const Hit& h = hits[k];
      const size_t i = first + k;
      if (out.t_hit) out.t_hit[i] = h.t;
      write_surface(mesh_, normals_, i, h.hit(), static_cast<uint32_t>(h.prim), h.u, h.v, out.geometry_ids, out.primitive_ids,
                    out.primitive_uvs, out.primitive_normals);
    }
  });
}

std::vector<int32_t> Scene::skipped_triangles(const uint32_t* geometry_ids, const uint32_t* primitive_ids, size_t n) const {
  if (!geometry_ids && geometry_count() > 1)
    throw ArgumentError("skip_geometry_ids: needed beside skip_primitive_ids in a scene of " + std::to_string(geometry_count()) + " geometries");
  std::vector<int32_t> skip(n, kNoSkip);
  for (size_t i = 0; i < n; ++i) {
    const uint32_t g = geometry_ids ? geometry_ids[i] : 0, face = primitive_ids[i];
    if (g == kInvalidId || face == kInvalidId) continue;
    uint32_t first = 0, count = 0;
    if (!mesh_.face_triangles(g, face, first, count))
      throw ArgumentError(std::string(g >= geometry_count() ? "skip_geometry_ids" : "skip_primitive_ids") + ": row " + std::to_string(i) +
                          " names face " + std::to_string(face) + " of geometry " + std::to_string(g) + ", which the scene does not have");
    if (count != 1)
      throw ArgumentError("skip_primitive_ids: row " + std::to_string(i) + " names face " + std::to_string(face) + " of geometry " +
                          std::to_string(g) + ", a polygon of " + std::to_string(count) + " triangles: only triangle faces can be skipped");
    skip[i] = static_cast<int32_t>(first);
  }
  return skip;
}

void Scene::test_occlusions(const RayRows& rays, bool* occluded, unsigned threads) {
  trace_in_slices(rays, Query::Any, threads, [&](size_t first, const Hit* hits, size_t n) {
    for (size_t k = 0; k < n; ++k) occluded[first + k] = hits[k].hit();
  });
}

/// The octree backend's own octree, or one built beside another backend (not the backend itself,
/// which lists and files do not need).
const Octree& Scene::octree_for_lists() {
  if (backend_ == Backend::Octree) return *accelerator().octree();
  std::lock_guard<std::mutex> hold(*lock_);
  expect_geometry(mesh_);
  if (!own_octree_) own_octree_ = std::make_unique<Octree>(build_octree(mesh_, options_.octree));
  return *own_octree_;
}

namespace {
std::vector<Ray> rays_of(const RayRows& rows) {
  std::vector<Ray> rays(rows.count);
  for (size_t i = 0; i < rows.count; ++i) rays[i] = rows[i];
  return rays;
}
}  // namespace

void Scene::count_intersections(const RayRows& rows, int32_t* counts, unsigned threads) {
  const std::vector<Ray> rays = rays_of(rows);
  const AllHits all = trace_all_hits(octree_for_lists(), rays.data(), rays.size(), TraceOptions{Query::Closest, threads});
  for (size_t i = 0; i < rays.size(); ++i) counts[i] = static_cast<int32_t>(all.first[i + 1] - all.first[i]);
}

IntersectionList Scene::list_intersections(const RayRows& rows, unsigned threads) {
  const std::vector<Ray> rays = rays_of(rows);
  const size_t count = rays.size();
  const AllHits all = trace_all_hits(octree_for_lists(), rays.data(), count, TraceOptions{Query::Closest, threads});
  IntersectionList list;
  list.ray_splits = all.first;
  const size_t n = all.hits.size();
  list.ray_ids.resize(n);
  list.geometry_ids.resize(n);
  list.primitive_ids.resize(n);
  list.t_hit.resize(n);
  list.primitive_uvs.resize(2 * n);
  for (size_t r = 0; r < count; ++r)
    for (uint64_t k = all.first[r]; k < all.first[r + 1]; ++k) {
      const Hit& h = all.hits[k];
      list.ray_ids[k] = static_cast<uint32_t>(r);
      list.geometry_ids[k] = mesh_.geometry_of(static_cast<uint32_t>(h.prim));
      list.primitive_ids[k] = mesh_.face_of(static_cast<uint32_t>(h.prim));
      list.t_hit[k] = h.t;
      list.primitive_uvs[2 * k] = h.u;
      list.primitive_uvs[2 * k + 1] = h.v;
    }
  return list;
}

const Bvh& Scene::bvh_for_points() {
  std::lock_guard<std::mutex> hold(*lock_);
  expect_geometry(mesh_);
  if (!point_bvh_) point_bvh_ = std::make_unique<Bvh>(build_bvh(mesh_, BvhOptions{8, 1.0f, options_.octree.threads}));
  return *point_bvh_;
}

void Scene::compute_closest_points(const float* points, size_t n, const ClosestResult& out, unsigned threads) {
  std::vector<ClosestPoint> found(n);
  closest_points(bvh_for_points(), points, n, found.data(), threads);
  for (size_t i = 0; i < n; ++i) {
    const ClosestPoint& c = found[i];
    const bool on = c.prim >= 0;
    if (out.points)
      for (int a = 0; a < 3; ++a) out.points[3 * i + a] = on ? static_cast<float>(c.at.q[a]) : __builtin_nanf("");
    if (out.distances) out.distances[i] = on ? static_cast<float>(std::sqrt(c.at.d2)) : kInf;
    write_surface(mesh_, normals_, i, on, static_cast<uint32_t>(c.prim), static_cast<float>(c.at.u), static_cast<float>(c.at.v),
                  out.geometry_ids, out.primitive_ids, out.primitive_uvs, out.primitive_normals);
  }
}

namespace {
/// Direction `k` of compute_occupancy(): normal deviates from a fixed generator (splitmix64,
/// Steele et al. 2014; Box-Muller), so that no direction lies along an axis or a diagonal,
/// where the faces of box-like meshes would put their edges.
Vec3 occupancy_direction(uint32_t k) {
  uint64_t state = 0x9E3779B97F4A7C15ull * (k + 1);
  auto uniform = [&state] {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return (static_cast<double>((z ^ (z >> 31)) >> 11) + 0.5) * 0x1p-53;
  };
  double d[3];
  for (double& x : d) x = std::sqrt(-2.0 * std::log(uniform())) * std::cos(6.283185307179586 * uniform());
  const double norm = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  return {static_cast<float>(d[0] / norm), static_cast<float>(d[1] / norm), static_cast<float>(d[2] / norm)};
}
}  // namespace

void Scene::compute_occupancy(const float* points, size_t n, uint32_t samples, float* occupancy, unsigned threads) {
  if (samples == 0 || samples % 2 == 0)
    throw ArgumentError("nsamples: expected an odd number of rays (1, 3, 5, ...), got " + std::to_string(samples));
  std::vector<uint32_t> inside(n, 0);
  std::vector<Ray> rays(n);
  for (uint32_t k = 0; k < samples; ++k) {
    const Vec3 d = occupancy_direction(k);
    for (size_t i = 0; i < n; ++i) rays[i] = {{points[3 * i], points[3 * i + 1], points[3 * i + 2]}, 0.0f, d, kInf};
    const AllHits all = trace_all_hits(octree_for_lists(), rays.data(), n, TraceOptions{Query::Closest, threads});  // as count_intersections()
    for (size_t i = 0; i < n; ++i) inside[i] += static_cast<uint32_t>((all.first[i + 1] - all.first[i]) & 1);
  }
  for (size_t i = 0; i < n; ++i) occupancy[i] = 2 * inside[i] > samples ? 1.0f : 0.0f;
}

void Scene::save(const std::string& path) { save_octree(octree_for_lists(), path); }

std::string Scene::octree_bytes() { return octree_file_bytes(octree_for_lists()); }

}  // namespace octrace
