// octrace._core: the library's Scene (scene.h) for Python, over NumPy buffers the caller
// (octrace/__init__.py) has already shaped and typed, so that nothing here copies an array
// and every long call runs without the GIL.
#include <cmath>

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>
#include <nanobind/stl/pair.h>

#include "octrace/error.h"
#include "octrace/scene.h"

namespace nb = nanobind;
using namespace nb::literals;

namespace octrace {
namespace {

template <class T, int... Shape>
using In = nb::ndarray<const T, nb::shape<Shape...>, nb::c_contig, nb::device::cpu>;
template <class T, int... Shape>
using Out = nb::ndarray<T, nb::shape<Shape...>, nb::c_contig, nb::device::cpu>;

using Rays = nb::ndarray<const float, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

/// The caller's (N, 6) or (N, 8) float32 rows, read in place (RayRows).
RayRows rows_of(const Rays& rays, float tnear = __builtin_nanf(""), float tfar = __builtin_nanf("")) {
  if (rays.shape(1) != 6 && rays.shape(1) != 8)
    throw ArgumentError("rays: expected 6 or 8 columns, got " + std::to_string(rays.shape(1)));
  RayRows rows(rays.data(), rays.shape(0), static_cast<int>(rays.shape(1)));
  rows.tnear = tnear;
  rows.tfar = tfar;
  return rows;
}

/// Checks that an output array has one entry per ray (the Python layer makes them so).
template <class A>
void expect_rows(const A& a, size_t rows, const char* name) {
  if (a.shape(0) != rows) throw ArgumentError(std::string(name) + ": " + std::to_string(a.shape(0)) + " rows for " + std::to_string(rows) + " rays");
}

/// An output's data, or null where the Python layer passed an empty array: not asked (so that
/// compute_distance() makes and writes no points, ids or normals).
template <class A>
auto asked(A& a, size_t rows, const char* name) -> decltype(a.data()) {
  if (a.shape(0) == 0) return nullptr;
  expect_rows(a, rows, name);
  return a.data();
}

/// The scene triangle each of `rows` skips (Scene::skipped_triangles), from the faces the Python
/// layer passes as uint32 arrays (empty `primitive`: none skipped; empty `geometry`: geometry
/// 0), pointed to by rows.skip; the caller keeps the returned vector while tracing.
std::vector<int32_t> attach_skips(const Scene& s, RayRows& rows, const In<uint32_t, -1>& geometry, const In<uint32_t, -1>& primitive) {
  if (primitive.shape(0) == 0) return {};
  expect_rows(primitive, rows.count, "skip_primitive_ids");
  if (geometry.shape(0) != 0) expect_rows(geometry, rows.count, "skip_geometry_ids");
  std::vector<int32_t> skip = s.skipped_triangles(geometry.shape(0) ? geometry.data() : nullptr, primitive.data(), rows.count);
  rows.skip = skip.data();
  return skip;
}

/// A vector handed to NumPy without a copy: the array owns it through a capsule.
template <class T>
nb::ndarray<nb::numpy, T> to_numpy(std::vector<T>&& v, size_t columns = 1) {
  auto* owned = new std::vector<T>(std::move(v));
  nb::capsule free_it(owned, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
  const size_t shape[2] = {owned->size() / columns, columns};
  return nb::ndarray<nb::numpy, T>(owned->data(), columns == 1 ? 1 : 2, shape, free_it);
}

/// A query that writes one value per ray, as a binding run without the GIL.
template <class T>
auto per_ray(void (Scene::*query)(const RayRows&, T*, unsigned), const char* name) {
  return [query, name](Scene& s, Rays rays, Out<T, -1> out, unsigned threads, float tnear, float tfar) {
    const RayRows rows = rows_of(rays, tnear, tfar);
    expect_rows(out, rows.count, name);
    nb::gil_scoped_release unlocked;
    (s.*query)(rows, out.data(), threads);
  };
}

SceneOptions scene_options(const std::string& backend, uint32_t leaf_size, uint32_t max_depth, uint32_t map_level, unsigned threads) {
  SceneOptions o;
  o.backend = backend;
  o.octree.leaf_size = leaf_size;
  o.octree.max_depth = max_depth;
  o.octree.map_level = map_level;
  o.octree.threads = threads;
  return o;
}

}  // namespace
}  // namespace octrace

NB_MODULE(_core, m) {
  using namespace octrace;
  m.doc() = "octrace's compiled core; use the octrace package (RaycastingScene) rather than this module.";
  static nb::exception<Error> error(m, "Error", PyExc_RuntimeError);
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const ArgumentError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  m.attr("INVALID_ID") = kInvalidId;

  nb::class_<Scene>(m, "Scene", "A scene of triangle meshes (octrace::Scene); built on the first query after a change.")
      .def("__init__",
           [](Scene* self, const std::string& backend, uint32_t leaf_size, uint32_t max_depth, uint32_t map_level, unsigned threads) {
             new (self) Scene(scene_options(backend, leaf_size, max_depth, map_level, threads));
           },
           "backend"_a = "octree", "leaf_size"_a = 0, "max_depth"_a = 0, "map_level"_a = 0, "threads"_a = 0)
      .def_static("load",
                  [](const std::string& path, const std::string& backend, uint32_t leaf_size, uint32_t max_depth, uint32_t map_level,
                     unsigned threads) {
                    nb::gil_scoped_release unlocked;
                    return Scene::load(path, scene_options(backend, leaf_size, max_depth, map_level, threads));
                  },
                  "path"_a, "backend"_a = "octree", "leaf_size"_a = 0, "max_depth"_a = 0, "map_level"_a = 0, "threads"_a = 0,
                  "A mesh file (PLY, OBJ, STL, OFF, glTF, each optionally .gz) or an .oct file.")
      .def_static("from_bytes",
                  [](nb::bytes data, const std::string& backend, uint32_t leaf_size, uint32_t max_depth, uint32_t map_level,
                     unsigned threads) {
                    std::string bytes(data.c_str(), data.size());
                    nb::gil_scoped_release unlocked;
                    return Scene::from_octree_bytes("pickled scene", bytes, scene_options(backend, leaf_size, max_depth, map_level, threads));
                  },
                  "data"_a, "backend"_a = "octree", "leaf_size"_a = 0, "max_depth"_a = 0, "map_level"_a = 0, "threads"_a = 0)
      .def("add_triangles",
           [](Scene& s, In<float, -1, 3> vertices, In<uint32_t, -1, 3> triangles) {
             nb::gil_scoped_release unlocked;
             return s.add_triangles(vertices.data(), vertices.shape(0), triangles.data(), triangles.shape(0));
           },
           "vertices"_a, "triangles"_a)
      .def("commit", [](Scene& s) {
        nb::gil_scoped_release unlocked;
        s.commit();
      })
      .def_prop_ro("geometry_count", &Scene::geometry_count)
      .def("bounds", [](const Scene& s) {
        Vec3 lo, hi;
        s.mesh().bounds(lo, hi);
        return nb::make_tuple(nb::make_tuple(lo.x, lo.y, lo.z), nb::make_tuple(hi.x, hi.y, hi.z));
      }, "The box of the finite vertices that triangles use: ((x, y, z), (x, y, z)).")
      .def_prop_ro("triangle_count", [](const Scene& s) { return s.mesh().triangle_count(); })
      .def_prop_ro("backend", [](Scene& s) {
        nb::gil_scoped_release unlocked;
        return s.accelerator().name();
      })
      .def("memory", [](Scene& s) {
        std::vector<std::pair<std::string, uint64_t>> out;
        nb::gil_scoped_release unlocked;
        for (const MemoryUse& u : s.accelerator().memory()) out.emplace_back(u.array, u.bytes);
        return out;
      })
      .def("build_ms", [](Scene& s) {
        nb::gil_scoped_release unlocked;
        return s.accelerator().build_ms();
      })
      .def("cast_rays",
           [](Scene& s, Rays rays, Out<float, -1> t, Out<uint32_t, -1> geometry, Out<uint32_t, -1> primitive,
              Out<float, -1, 2> uv, Out<float, -1, 3> normal, unsigned threads, In<uint32_t, -1> skip_geometry, In<uint32_t, -1> skip_primitive) {
             RayRows rows = rows_of(rays);
             const size_t n = rows.count;
             const std::vector<int32_t> skip = attach_skips(s, rows, skip_geometry, skip_primitive);
             expect_rows(t, n, "t_hit");
             expect_rows(geometry, n, "geometry_ids");
             expect_rows(primitive, n, "primitive_ids");
             expect_rows(uv, n, "primitive_uvs");
             expect_rows(normal, n, "primitive_normals");
             nb::gil_scoped_release unlocked;
             s.cast_rays(rows, CastResult{t.data(), geometry.data(), primitive.data(), uv.data(), normal.data()}, threads);
           },
           "rays"_a, "t_hit"_a, "geometry_ids"_a, "primitive_ids"_a, "primitive_uvs"_a, "primitive_normals"_a, "threads"_a,
           "skip_geometry_ids"_a, "skip_primitive_ids"_a)
      .def("test_occlusions",
           [](Scene& s, Rays rays, Out<bool, -1> out, unsigned threads, float tnear, float tfar, In<uint32_t, -1> skip_geometry,
              In<uint32_t, -1> skip_primitive) {
             RayRows rows = rows_of(rays, tnear, tfar);
             expect_rows(out, rows.count, "occluded");
             const std::vector<int32_t> skip = attach_skips(s, rows, skip_geometry, skip_primitive);
             nb::gil_scoped_release unlocked;
             s.test_occlusions(rows, out.data(), threads);
           },
           "rays"_a, "occluded"_a, "threads"_a, "tnear"_a, "tfar"_a, "skip_geometry_ids"_a, "skip_primitive_ids"_a)
      .def("count_intersections", per_ray<int32_t>(&Scene::count_intersections, "counts"), "rays"_a, "counts"_a, "threads"_a = 0,
           "tnear"_a = NAN, "tfar"_a = NAN)
      .def("list_intersections",
           [](Scene& s, Rays rays, unsigned threads) {
             const RayRows rows = rows_of(rays);
             IntersectionList list;
             {
               nb::gil_scoped_release unlocked;
               list = s.list_intersections(rows, threads);
             }
             nb::dict out;
             out["ray_splits"] = to_numpy(std::move(list.ray_splits));
             out["ray_ids"] = to_numpy(std::move(list.ray_ids));
             out["geometry_ids"] = to_numpy(std::move(list.geometry_ids));
             out["primitive_ids"] = to_numpy(std::move(list.primitive_ids));
             out["t_hit"] = to_numpy(std::move(list.t_hit));
             out["primitive_uvs"] = to_numpy(std::move(list.primitive_uvs), 2);
             return out;
           },
           "rays"_a, "threads"_a = 0)
      .def("compute_closest_points",
           [](Scene& s, In<float, -1, 3> points, Out<float, -1, 3> nearest, Out<float, -1> distances, Out<uint32_t, -1> geometry,
              Out<uint32_t, -1> primitive, Out<float, -1, 2> uv, Out<float, -1, 3> normal, unsigned threads) {
             const size_t n = points.shape(0);
             const ClosestResult out{asked(nearest, n, "points"),          asked(distances, n, "distances"),
                                     asked(geometry, n, "geometry_ids"),   asked(primitive, n, "primitive_ids"),
                                     asked(uv, n, "primitive_uvs"),        asked(normal, n, "primitive_normals")};
             nb::gil_scoped_release unlocked;
             s.compute_closest_points(points.data(), n, out, threads);
           },
           "query_points"_a, "points"_a, "distances"_a, "geometry_ids"_a, "primitive_ids"_a, "primitive_uvs"_a, "primitive_normals"_a,
           "threads"_a)
      .def("compute_occupancy",
           [](Scene& s, In<float, -1, 3> points, Out<float, -1> out, uint32_t samples, unsigned threads) {
             expect_rows(out, points.shape(0), "occupancy");
             nb::gil_scoped_release unlocked;
             s.compute_occupancy(points.data(), points.shape(0), samples, out.data(), threads);
           },
           "query_points"_a, "occupancy"_a, "nsamples"_a, "threads"_a)
      .def("save",
           [](Scene& s, const std::string& path) {
             nb::gil_scoped_release unlocked;
             s.save(path);
           },
           "path"_a)
      .def("to_bytes", [](Scene& s) {
        std::string bytes;
        {
          nb::gil_scoped_release unlocked;
          bytes = s.octree_bytes();
        }
        return nb::bytes(bytes.data(), bytes.size());
      });

  m.def("cpu_kernels", [] { return octrace::cpu_kernels(); },
        "The instruction set of the kernels traces run on this machine ('avx512', 'avx2' or 'x86-64'): the widest this CPU runs, "
        "or the one the environment variable OCTRACE_ISA names (octrace.Error when it names one this CPU lacks). Every set gives "
        "the same answers, bit for bit.");
  m.def("load_mesh",
        [](const std::string& path) {
          Mesh mesh;
          {
            nb::gil_scoped_release unlocked;
            mesh = octrace::load_mesh(path);
          }
          return nb::make_tuple(to_numpy(std::move(mesh.positions), 3), to_numpy(std::move(mesh.indices), 3));
        },
        "path"_a, "A mesh file's vertices (V, 3) float32 and triangles (T, 3) uint32, polygons split into triangles.");
  m.def("procedural_scene",
        [](uint64_t triangles, uint32_t seed) {
          Mesh mesh;
          {
            nb::gil_scoped_release unlocked;
            mesh = make_procedural_scene({triangles, seed});
          }
          return nb::make_tuple(to_numpy(std::move(mesh.positions), 3), to_numpy(std::move(mesh.indices), 3));
        },
        "triangles"_a = 350000, "seed"_a = 1, "The built-in scene (`octrace render builtin`): vertices (V, 3) float32, triangles (T, 3) uint32.");
}
