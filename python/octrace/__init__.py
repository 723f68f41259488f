"""Exact ray casting for triangle meshes, through the leaf-linked octree of Portalez & Duguet
(2016), with the API of Open3D's ``RaycastingScene``::

    import octrace
    scene = octrace.RaycastingScene()
    scene.add_triangles(vertices, triangles)       # (V, 3) floats, (T, 3) integers
    rays = octrace.RaycastingScene.create_rays_pinhole(60, [0, 0, 0], [0, -3, 1], [0, 0, 1], 640, 480)
    answers = scene.cast_rays(rays)                # t_hit, geometry_ids, primitive_ids, ...

Switching from Open3D is a change of import: the same method names, the same shapes, the same
miss values (``t_hit = inf``, ids ``INVALID_ID``), NumPy arrays in and out. Answers are exact:
every backend returns the nearest hit under one tie rule, the same as the ``octrace`` command
line, bit for bit.

Rays are ``(..., 6)`` arrays of origin and direction (as Open3D's), or ``(..., 8)`` in the
command line's layout ``ox oy oz tmin dx dy dz tmax``. Directions need not be unit length;
``t`` is measured in units of the direction. Rays with a NaN or infinite component, a zero
direction or ``tmin > tmax`` miss.
"""
from __future__ import annotations

import math
import os
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._core import Error, cpu_kernels, load_mesh, procedural_scene

__all__ = ["RaycastingScene", "INVALID_ID", "Error", "cpu_kernels", "load_mesh", "procedural_scene", "create_rays_pinhole"]
__version__ = "0.1.0"

#: The geometry and primitive id of a miss (Open3D's ``RaycastingScene.INVALID_ID``): 2^32 - 1.
INVALID_ID: int = _core.INVALID_ID

PathLike = Union[str, "os.PathLike[str]"]


def _as_rays(rays: Any) -> Tuple[np.ndarray, Tuple[int, ...]]:
    """Rays as the core reads them in place, C-ordered float32 (N, 6) or (N, 8), and the
    caller's leading shape. An array already in that form is not copied; any other is converted
    once (dtype and order; the columns stay as given)."""
    a = np.asarray(rays)
    if a.ndim < 1 or a.shape[-1] not in (6, 8):
        raise ValueError(f"rays: expected shape (..., 6) (origin, direction) or (..., 8) (ox oy oz tmin dx dy dz tmax), got {a.shape}")
    if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise ValueError(f"rays: expected a numeric array, got dtype {a.dtype}")
    lead = a.shape[:-1]
    return np.ascontiguousarray(a.reshape(-1, a.shape[-1]), dtype=np.float32), lead


def _as_points(points: Any) -> Tuple[np.ndarray, Tuple[int, ...]]:
    """Query points as the core reads them, C-ordered float32 (N, 3), and the caller's leading
    shape; converted once where they are not already so."""
    a = np.asarray(points)
    if a.ndim < 1 or a.shape[-1] != 3:
        raise ValueError(f"query_points: expected shape (..., 3) (x, y, z), got {a.shape}")
    if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise ValueError(f"query_points: expected a numeric array, got dtype {a.dtype}")
    return np.ascontiguousarray(a.reshape(-1, 3), dtype=np.float32), a.shape[:-1]


_NONE = np.empty(0, np.uint32)
_NO_FLOATS, _NO_PAIRS, _NO_TRIPLES = np.empty(0, np.float32), np.empty((0, 2), np.float32), np.empty((0, 3), np.float32)


def _as_ids(ids: Any, lead: Tuple[int, ...], name: str) -> np.ndarray:
    """Face or geometry ids, one per ray (the rays' leading shape), as C-ordered uint32; None
    gives an empty array (none given). INVALID_ID (or -1) skips nothing."""
    if ids is None:
        return _NONE
    a = np.asarray(ids)
    if a.shape != lead:
        raise ValueError(f"{name}: expected shape {lead}, one per ray, got {a.shape}")
    if not np.issubdtype(a.dtype, np.integer):
        raise ValueError(f"{name}: expected integers, got dtype {a.dtype}")
    if np.issubdtype(a.dtype, np.signedinteger):
        if a.size and a.min() < -1:
            raise ValueError(f"{name}: negative ids other than -1 (none)")
        a = np.where(a == -1, INVALID_ID, a)
    if a.size and a.max() > INVALID_ID:
        raise ValueError(f"{name}: ids above 2^32 - 1")
    return np.ascontiguousarray(a.reshape(-1), dtype=np.uint32)


def _window(value: Optional[float]) -> float:
    return float("nan") if value is None else float(value)


def _as_mesh_arrays(vertices: Any, triangles: Any) -> Tuple[np.ndarray, np.ndarray]:
    """(V, 3) float32 and (T, 3) uint32, C-ordered, from array-likes or a mesh object (trimesh:
    ``.vertices`` and ``.faces``; Open3D: ``.vertices`` and ``.triangles``, or the tensor mesh's
    ``.vertex.positions`` and ``.triangle.indices``)."""
    if triangles is None:
        mesh = vertices
        if hasattr(mesh, "vertex") and hasattr(mesh, "triangle"):  # open3d.t.geometry.TriangleMesh
            vertices, triangles = mesh.vertex.positions.numpy(), mesh.triangle.indices.numpy()
        elif hasattr(mesh, "vertices") and hasattr(mesh, "faces"):  # trimesh.Trimesh
            vertices, triangles = mesh.vertices, mesh.faces
        elif hasattr(mesh, "vertices") and hasattr(mesh, "triangles"):  # open3d.geometry.TriangleMesh
            vertices, triangles = mesh.vertices, mesh.triangles
        else:
            raise ValueError("triangles: missing (pass vertices and triangles, or a mesh with vertices and faces)")
    v = np.asarray(vertices)
    t = np.asarray(triangles)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices: expected shape (V, 3), got {v.shape}")
    if t.ndim != 2 or t.shape[1] != 3:
        raise ValueError(f"triangles: expected shape (T, 3), got {t.shape}")
    if not (np.issubdtype(v.dtype, np.floating) or np.issubdtype(v.dtype, np.integer)):
        raise ValueError(f"vertices: expected a numeric array, got dtype {v.dtype}")
    if not np.issubdtype(t.dtype, np.integer):
        raise ValueError(f"triangles: expected an integer array, got dtype {t.dtype}")
    if t.size and (t.min() < 0 or t.max() > 0xFFFFFFFE):
        row = int(np.argwhere((t < 0) | (t > 0xFFFFFFFE))[0][0])
        raise ValueError(f"triangles: row {row} has an index outside [0, 2^32 - 2]: {t[row].tolist()}")
    with np.errstate(over="ignore"):  # beyond float32's range: infinite, refused by the core by row
        v32 = np.ascontiguousarray(v, dtype=np.float32)
    return v32, np.ascontiguousarray(t, dtype=np.uint32)


class RaycastingScene:
    """A scene of triangle meshes for ray queries, shaped like ``open3d.t.geometry.RaycastingScene``.

    ``RaycastingScene(vertices, triangles)`` adds a first mesh. Build options:

    - ``backend``: ``"octree"`` (default), ``"bvh"`` (octrace's Aila–Laine BVH), ``"embree"``
      (where octrace was built with Embree), ``"cuda-octree"`` / ``"cuda-bvh"`` (with a CUDA
      device), or any Embree configuration ``octrace bench`` names;
    - ``leaf_size``, ``max_depth``, ``map_level``: the octree's build (0: automatic);
    - ``nthreads``: threads for the build and, by default, the queries (0: every core).

    The structure is built on the first query after a mesh is added (as Open3D commits its
    scene). Queries release the GIL and use every core; they may be called from several threads.
    A scene pickles as its ``.oct`` bytes, so it travels to worker processes (``octrace.dask``).
    """

    INVALID_ID = INVALID_ID

    def __init__(self, vertices: Any = None, triangles: Any = None, *, backend: str = "octree", leaf_size: int = 0,
                 max_depth: int = 0, map_level: int = 0, nthreads: int = 0, _core_scene: Optional[_core.Scene] = None):
        self._options = dict(backend=backend, leaf_size=leaf_size, max_depth=max_depth, map_level=map_level, threads=nthreads)
        for name in ("leaf_size", "max_depth", "map_level", "nthreads"):
            value = locals()[name]
            if not isinstance(value, (int, np.integer)) or value < 0:
                raise ValueError(f"{name}: expected a non-negative integer, got {value!r}")
        self._scene = _core_scene if _core_scene is not None else _core.Scene(**self._options)
        if vertices is not None:
            self.add_triangles(vertices, triangles)

    @classmethod
    def load(cls, path: PathLike, **options: Any) -> "RaycastingScene":
        """A scene from a mesh file (PLY, OBJ, STL, OFF, glTF; each optionally ``.gz``) or an
        ``.oct`` file saved by :meth:`save` or ``octrace build``. A polygon file's hits name its
        faces; an ``.oct`` keeps the geometries and faces of the scene it was saved from."""
        scene = cls(**options)
        core_options = dict(scene._options)
        scene._scene = _core.Scene.load(os.fspath(path), **core_options)
        return scene

    def save(self, path: PathLike) -> None:
        """Writes the octree, with the geometries and their faces, as an ``.oct`` file (the
        octree is built for it when the backend is another)."""
        self._scene.save(os.fspath(path))

    def add_triangles(self, vertices: Any, triangles: Any = None) -> int:
        """Adds a mesh; returns its geometry id (0, 1, ...), which hits report.

        ``vertices``: (V, 3) numbers; ``triangles``: (T, 3) integers indexing them. A mesh
        object (trimesh, Open3D) may be passed alone. Raises ValueError for a wrong shape or
        dtype, an empty mesh, a NaN or infinite vertex, or an index out of range."""
        v, t = _as_mesh_arrays(vertices, triangles)
        return self._scene.add_triangles(v, t)

    def commit(self) -> None:
        """Builds the structure now rather than at the first query."""
        self._scene.commit()

    @property
    def geometry_count(self) -> int:
        return self._scene.geometry_count

    @property
    def triangle_count(self) -> int:
        """Triangles in the scene, polygons counted as the triangles they were split into."""
        return self._scene.triangle_count

    @property
    def backend(self) -> str:
        """The built backend's name (builds the scene)."""
        return self._scene.backend

    def bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        """The scene's box: the lowest and highest corners, (3,) float32 each."""
        lo, hi = self._scene.bounds()
        return np.array(lo, np.float32), np.array(hi, np.float32)

    def memory(self) -> Dict[str, int]:
        """Bytes per array of the built structure."""
        return dict(self._scene.memory())

    def build_ms(self) -> Dict[str, float]:
        """Milliseconds per build stage."""
        return dict(self._scene.build_ms())

    def _threads_for(self, nthreads: int) -> int:
        return nthreads if nthreads else self._options["threads"]

    def cast_rays(self, rays: Any, nthreads: int = 0, skip_primitive_ids: Any = None,
                  skip_geometry_ids: Any = None) -> Dict[str, np.ndarray]:
        """The nearest hit of each ray: a dict of ``t_hit`` (..., float32, inf on a miss),
        ``geometry_ids`` and ``primitive_ids`` (..., uint32, INVALID_ID on a miss; a primitive is
        the face in its geometry's own list, so a polygon is one primitive), ``primitive_uvs``
        (..., 2, float32: the barycentric weights of the triangle's second and third vertices)
        and ``primitive_normals`` (..., 3, float32: the triangle's unit normal, in its winding).

        ``skip_primitive_ids`` (and, in a scene of several geometries, ``skip_geometry_ids``),
        one per ray, name a face each ray ignores: the surface a secondary ray leaves, as the
        hit it leaves from named it, so that it can start there (tmin 0) without an offset.
        INVALID_ID or -1 skips nothing; a polygon face cannot be skipped (ValueError)."""
        r, lead = _as_rays(rays)
        skip_p = _as_ids(skip_primitive_ids, lead, "skip_primitive_ids")
        skip_g = _as_ids(skip_geometry_ids, lead, "skip_geometry_ids")
        n = r.shape[0]
        out = {
            "t_hit": np.empty(n, np.float32),
            "geometry_ids": np.empty(n, np.uint32),
            "primitive_ids": np.empty(n, np.uint32),
            "primitive_uvs": np.empty((n, 2), np.float32),
            "primitive_normals": np.empty((n, 3), np.float32),
        }
        self._scene.cast_rays(r, out["t_hit"], out["geometry_ids"], out["primitive_ids"], out["primitive_uvs"],
                              out["primitive_normals"], self._threads_for(nthreads), skip_g, skip_p)
        return {k: v.reshape(lead + v.shape[1:]) for k, v in out.items()}

    def test_occlusions(self, rays: Any, tnear: Optional[float] = None, tfar: Optional[float] = None, nthreads: int = 0,
                        skip_primitive_ids: Any = None, skip_geometry_ids: Any = None) -> np.ndarray:
        """True where a ray hits anything with ``tnear <= t <= tfar`` (bool, ...). The window
        defaults to [0, inf) for (..., 6) rays and to their own tmin and tmax for (..., 8).
        ``skip_primitive_ids`` and ``skip_geometry_ids`` as in cast_rays: a shadow ray from a
        surface need not be offset from it."""
        r, lead = _as_rays(rays)
        skip_p = _as_ids(skip_primitive_ids, lead, "skip_primitive_ids")
        skip_g = _as_ids(skip_geometry_ids, lead, "skip_geometry_ids")
        out = np.empty(r.shape[0], np.bool_)
        self._scene.test_occlusions(r, out, self._threads_for(nthreads), _window(tnear), _window(tfar), skip_g, skip_p)
        return out.reshape(lead)

    def count_intersections(self, rays: Any, nthreads: int = 0) -> np.ndarray:
        """Triangles each ray meets (int32, ...), each counted once, in the ray's window."""
        r, lead = _as_rays(rays)
        out = np.empty(r.shape[0], np.int32)
        self._scene.count_intersections(r, out, self._threads_for(nthreads))
        return out.reshape(lead)

    def list_intersections(self, rays: Any, nthreads: int = 0) -> Dict[str, np.ndarray]:
        """Every intersection, nearest first per ray: ``ray_splits`` (N + 1; ray i's hits are
        entries ray_splits[i] to ray_splits[i+1] - 1), ``ray_ids``, ``geometry_ids``,
        ``primitive_ids``, ``t_hit`` and ``primitive_uvs`` (M, 2), the rays taken in C order."""
        r, _ = _as_rays(rays)
        return self._scene.list_intersections(r, self._threads_for(nthreads))

    def compute_closest_points(self, query_points: Any, nthreads: int = 0) -> Dict[str, np.ndarray]:
        """The nearest point of the surface to each query point (..., 3): a dict of ``points``
        (..., 3, float32), ``geometry_ids`` and ``primitive_ids`` (..., uint32: the face it lies
        on, named as cast_rays names a hit's), ``primitive_uvs`` (..., 2, float32: its barycentric
        weights of the triangle's second and third vertices) and ``primitive_normals`` (..., 3).
        Exact up to double rounding, ties to the smaller triangle index; a NaN or infinite query
        point gets NaN points and INVALID_ID ids."""
        p, lead = _as_points(query_points)
        n = p.shape[0]
        out = {
            "points": np.empty((n, 3), np.float32),
            "geometry_ids": np.empty(n, np.uint32),
            "primitive_ids": np.empty(n, np.uint32),
            "primitive_uvs": np.empty((n, 2), np.float32),
            "primitive_normals": np.empty((n, 3), np.float32),
        }
        self._scene.compute_closest_points(p, out["points"], _NO_FLOATS, out["geometry_ids"], out["primitive_ids"],
                                           out["primitive_uvs"], out["primitive_normals"], self._threads_for(nthreads))
        return {k: v.reshape(lead + v.shape[1:]) for k, v in out.items()}

    def compute_distance(self, query_points: Any, nthreads: int = 0) -> np.ndarray:
        """The distance from each query point (..., 3) to the surface (..., float32; inf for a NaN
        or infinite point)."""
        p, lead = _as_points(query_points)
        n = p.shape[0]
        d = np.empty(n, np.float32)
        self._scene.compute_closest_points(p, _NO_TRIPLES, d, _NONE, _NONE, _NO_PAIRS, _NO_TRIPLES, self._threads_for(nthreads))
        return d.reshape(lead)

    def compute_occupancy(self, query_points: Any, nthreads: int = 0, nsamples: int = 1) -> np.ndarray:
        """1.0 where a query point (..., 3) is inside the scene's closed surfaces, else 0.0
        (float32, ...): the parity of the triangles a ray from it crosses, the majority of
        ``nsamples`` (odd) rays in fixed directions. As with Open3D's, meshes must be watertight
        and not intersect; raise ``nsamples`` where a ray through an edge flips a point."""
        if int(nsamples) < 1 or int(nsamples) % 2 == 0:
            raise ValueError(f"nsamples: expected an odd number of rays (1, 3, 5, ...), got {nsamples}")
        p, lead = _as_points(query_points)
        out = np.empty(p.shape[0], np.float32)
        self._scene.compute_occupancy(p, out, int(nsamples), self._threads_for(nthreads))
        return out.reshape(lead)

    def compute_signed_distance(self, query_points: Any, nthreads: int = 0, nsamples: int = 1) -> np.ndarray:
        """compute_distance, negative inside the closed surfaces (compute_occupancy's inside)."""
        distance = self.compute_distance(query_points, nthreads)
        inside = self.compute_occupancy(query_points, nthreads, nsamples)
        return np.where(inside > 0.5, -distance, distance).astype(np.float32)

    @staticmethod
    def create_rays_pinhole(fov_deg: float, center: Sequence[float], eye: Sequence[float], up: Sequence[float],
                            width_px: int, height_px: int) -> np.ndarray:
        """Open3D's pinhole rays, (height_px, width_px, 6) float32: see :func:`create_rays_pinhole`."""
        return create_rays_pinhole(fov_deg, center, eye, up, width_px, height_px)

    def __reduce__(self):
        return (_restore, (self._scene.to_bytes(), self._options))

    def __repr__(self) -> str:
        return (f"octrace.RaycastingScene({self.geometry_count} geometries, {self.triangle_count} triangles, "
                f"backend={self._options['backend']!r})")


def _restore(data: bytes, options: Dict[str, Any]) -> RaycastingScene:
    return RaycastingScene(backend=options["backend"], leaf_size=options["leaf_size"], max_depth=options["max_depth"],
                           map_level=options["map_level"], nthreads=options["threads"],
                           _core_scene=_core.Scene.from_bytes(data, **options))


def create_rays_pinhole(fov_deg: float, center: Sequence[float], eye: Sequence[float], up: Sequence[float],
                        width_px: int, height_px: int) -> np.ndarray:
    """Rays of a pinhole camera at ``eye`` looking at ``center``, as Open3D makes them:
    (height_px, width_px, 6) float32, ``fov_deg`` the horizontal field of view, the camera's
    x axis ``up`` x forward and its y axis forward x x, the rays through pixel centers and their
    directions scaled so that t is the depth along the view axis."""
    center, eye, up = (np.asarray(x, np.float64).reshape(-1) for x in (center, eye, up))
    for name, x in (("center", center), ("eye", eye), ("up", up)):
        if x.shape != (3,) or not np.all(np.isfinite(x)):
            raise ValueError(f"{name}: expected three finite numbers, got {x.tolist()}")
    if not (0.0 < fov_deg < 180.0):
        raise ValueError(f"fov_deg: expected a field of view between 0 and 180 degrees, got {fov_deg}")
    if int(width_px) < 1 or int(height_px) < 1:
        raise ValueError(f"width_px, height_px: expected positive sizes, got {width_px} x {height_px}")
    forward = center - eye
    if not np.linalg.norm(forward) > 0.0:
        raise ValueError("eye: the camera is at the point it looks at (eye == center)")
    z = forward / np.linalg.norm(forward)
    x = np.cross(up / np.linalg.norm(up) if np.linalg.norm(up) > 0 else up, z)
    if not np.linalg.norm(x) > 0.0:
        raise ValueError("up: parallel to the view direction (or zero)")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    focal = 0.5 * width_px / math.tan(0.5 * math.radians(fov_deg))
    px = (np.arange(width_px) + 0.5 - 0.5 * width_px) / focal
    py = (np.arange(height_px) + 0.5 - 0.5 * height_px) / focal
    dirs = px[None, :, None] * x + py[:, None, None] * y + z
    rays = np.empty((height_px, width_px, 6), np.float32)
    rays[..., 0:3] = eye
    rays[..., 3:6] = dirs
    return rays
