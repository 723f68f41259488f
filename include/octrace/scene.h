// A scene as a program using octrace as a library sees it, shaped like Open3D's
// RaycastingScene: meshes added as geometries, the accelerator built on the first query after
// a change, nearest hits, occlusion, counts and lists of intersections, and one .oct file that
// keeps the geometries. The Python package (python/) is a thin layer over this class.
#pragma once
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "backend.h"
#include "bvh.h"
#include "mesh.h"
#include "octree.h"

namespace octrace {

/// Open3D's INVALID_ID: the geometry and primitive of a miss.
constexpr uint32_t kInvalidId = 0xFFFFFFFFu;

struct SceneOptions {
  std::string backend = "octree";  ///< any name parse_backend() reads: octree, bvh, embree, cuda-octree, ...
  OctreeOptions octree;            ///< the octree's build (also built for intersection lists on any backend)
};

/// Rays as the caller holds them, read in place: `count` rows of `columns` floats, 8 (the Ray
/// layout: ox oy oz tmin dx dy dz tmax) or 6 (ox oy oz dx dy dz, Open3D's, with the window
/// [0, inf)). `tnear` and `tfar`, when not NaN, replace every row's window.
struct RayRows {
  const float* data = nullptr;
  size_t count = 0;
  int columns = 8;
  float tnear = __builtin_nanf(""), tfar = __builtin_nanf("");
  /// Per row, the scene triangle the ray ignores (TraceOptions::skip_prims), or null; made
  /// from faces by Scene::skipped_triangles().
  const int32_t* skip = nullptr;
  RayRows() = default;
  RayRows(const Ray* rays, size_t n) : data(reinterpret_cast<const float*>(rays)), count(n) {}
  RayRows(const float* rows, size_t n, int row_floats) : data(rows), count(n), columns(row_floats) {}
  Ray operator[](size_t i) const {
    const float* r = data + i * static_cast<size_t>(columns);
    Ray ray = columns == 8 ? Ray{{r[0], r[1], r[2]}, r[3], {r[4], r[5], r[6]}, r[7]} : Ray{{r[0], r[1], r[2]}, 0.0f, {r[3], r[4], r[5]}, kInf};
    if (tnear == tnear) ray.tmin = tnear;
    if (tfar == tfar) ray.tmax = tfar;
    return ray;
  }
};

/// Where cast_rays() writes, per ray; any pointer may be null (not asked).
struct CastResult {
  float* t_hit = nullptr;              ///< inf on a miss
  uint32_t* geometry_ids = nullptr;    ///< kInvalidId on a miss
  uint32_t* primitive_ids = nullptr;   ///< the face in its geometry's own list (polygons count once), kInvalidId on a miss
  float* primitive_uvs = nullptr;      ///< two per ray (Hit::u, Hit::v), 0 on a miss
  float* primitive_normals = nullptr;  ///< three per ray: the hit triangle's unit normal, 0 on a miss
};

/// Open3D's list_intersections(): the hits of ray i are entries ray_splits[i] .. ray_splits[i+1]-1.
struct IntersectionList {
  std::vector<uint64_t> ray_splits;
  std::vector<uint32_t> ray_ids, geometry_ids, primitive_ids;
  std::vector<float> t_hit, primitive_uvs;  ///< one, and two, per hit
};

/// Where compute_closest_points() writes, per query point; any pointer may be null. A NaN or
/// infinite query point has no nearest point: NaN points, infinite distance, kInvalidId ids,
/// zero uvs and normals.
struct ClosestResult {
  float* points = nullptr;             ///< three per point: the nearest point of the surface
  float* distances = nullptr;          ///< the distance to it
  uint32_t* geometry_ids = nullptr;    ///< of the triangle it lies on
  uint32_t* primitive_ids = nullptr;   ///< the face in its geometry's own list, as cast_rays() names it
  float* primitive_uvs = nullptr;      ///< two per point: its barycentric weights of the triangle's second and third vertices
  float* primitive_normals = nullptr;  ///< three per point: the triangle's unit normal
};

class Scene {
 public:
  explicit Scene(SceneOptions options = {});
  /// A mesh file (any load_mesh() reads: its polygons' faces kept) or an .oct file (its
  /// geometries kept).
  static Scene load(const std::string& path, SceneOptions options = {});
  /// The bytes of octree_bytes(); `name` is used in messages.
  static Scene from_octree_bytes(const std::string& name, const std::string& bytes, SceneOptions options = {});
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;
  ~Scene();

  /// Adds a mesh of `vertex_count` x y z triples and `triangle_count` index triples; returns
  /// its geometry id (0, 1, ...). Throws ArgumentError naming `vertices` or `triangles` for
  /// an empty mesh, a NaN or infinite vertex, or an index out of range.
  uint32_t add_triangles(const float* vertices, size_t vertex_count, const uint32_t* triangles, size_t triangle_count);
  /// The same for a mesh already loaded (its faces kept).
  uint32_t add_mesh(const Mesh& mesh);
  uint32_t geometry_count() const;
  const Mesh& mesh() const { return mesh_; }
  const SceneOptions& options() const { return options_; }

  /// Builds the backend when a geometry was added since the last build; every query calls it.
  /// Throws ArgumentError for a scene with no geometry.
  void commit();
  /// The built backend (commit() first).
  const Accelerator& accelerator();

  /// The nearest hit of each ray (tmin <= t <= tmax; invalid rays miss). The rays are read and
  /// the answers written a few thousand at a time on each core, with no copy of the batch.
  void cast_rays(const RayRows& rays, const CastResult& out, unsigned threads = 0);
  /// The scene triangle of each (geometry, face) pair, for RayRows::skip: the face a secondary
  /// ray leaves, as cast_rays() named it; kInvalidId in either (a miss) skips nothing.
  /// `geometry_ids` may be null in a scene of one geometry. Throws ArgumentError naming
  /// skip_geometry_ids or skip_primitive_ids and the row for a geometry or face the scene does
  /// not have, or a face of several triangles (a polygon: only triangles are skipped).
  std::vector<int32_t> skipped_triangles(const uint32_t* geometry_ids, const uint32_t* primitive_ids, size_t n) const;
  /// True where a ray hits anything in [tmin, tmax].
  void test_occlusions(const RayRows& rays, bool* occluded, unsigned threads = 0);
  /// Triangles each ray meets in [tmin, tmax], each once (a polygon's triangles apart).
  void count_intersections(const RayRows& rays, int32_t* counts, unsigned threads = 0);
  IntersectionList list_intersections(const RayRows& rays, unsigned threads = 0);

  /// The nearest point of the surface to each of `n` points (x y z floats), found on a BVH
  /// built for these queries at the first one (whatever the backend); ties go to the smaller
  /// triangle index.
  void compute_closest_points(const float* points, size_t n, const ClosestResult& out, unsigned threads = 0);
  /// 1 where a point is inside the scene's closed surfaces, else 0: the parity of the triangles
  /// a ray from the point crosses, the majority over `samples` rays (odd: 1, 3, ...) in fixed
  /// pseudo-random directions, the same on every call. As with Open3D's, the answer assumes
  /// watertight meshes that do not intersect, and a ray through an edge counts both of its
  /// triangles (more samples outvote it). Throws ArgumentError for an even or zero `samples`.
  void compute_occupancy(const float* points, size_t n, uint32_t samples, float* occupancy, unsigned threads = 0);

  /// The octree (built if the backend is another) with the geometry table, as an .oct file.
  void save(const std::string& path);
  std::string octree_bytes();

 private:
  static Scene from_octree(Octree octree, SceneOptions options);
  /// Calls answer(first ray's index, hits, n) on slices of the batch traced for `query`, every
  /// core taking slices in turn.
  template <class Answer>
  void trace_in_slices(const RayRows& rays, Query query, unsigned threads, const Answer& answer);
  const Octree& octree_for_lists();
  const Bvh& bvh_for_points();

  SceneOptions options_;
  Backend backend_;  ///< options_.backend, parsed
  Mesh mesh_;
  std::vector<Vec3> normals_;           ///< face_normals(mesh_), grown with each geometry
  std::unique_ptr<Accelerator> accel_;  ///< null until built, and again after a geometry is added
  std::unique_ptr<Octree> own_octree_;  ///< for lists and files when the backend is not the octree
  std::unique_ptr<Bvh> point_bvh_;      ///< for closest points, built at the first such query
  std::unique_ptr<std::mutex> lock_ = std::make_unique<std::mutex>();
};

}  // namespace octrace
