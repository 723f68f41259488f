"""octrace against the ray casters Python users reach for, on the same rays and meshes, end to
end from NumPy: Open3D's RaycastingScene (open3d-cpu), embreex (Embree 4) and trimesh (its
ray.intersects_first, which runs embreex when it is installed).

    pip install open3d-cpu embreex trimesh      # into the environment where octrace is installed
    apt-get install libusb-1.0-0                # open3d-cpu's library loads it (Debian 12)
    python bench/python_peers.py [MESH ...] [--repeat K] [--json FILE]

Without a mesh: the Stanford Bunny and Dragon where ../shared/meshes has them, and the built-in
scene. Workloads: `primary`, a 1024x768 pinhole camera framing the mesh (rays in row order, as
create_rays_pinhole makes them), and `diffuse`, one cosine-weighted bounce from each primary hit.
Each peer is timed building its scene from the arrays (to its first answer: Open3D and Embree
build lazily) and casting (the median of --repeat runs), from NumPy rays to NumPy answers, with
the threads it uses by default. Peers with a point query (octrace, Open3D) are also timed on
`compute_distance` of a 64^3 grid over the mesh's box padded by a tenth: the median of --repeat
on a built scene, and the first call from a fresh scene, its build included. Answers are compared with octrace's, ray by ray (`agree`: the
share of rays with the same triangle, or a miss for both). A peer that is not installed is
skipped and named.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import platform
import statistics
import time

import numpy as np

import octrace

ROOT = pathlib.Path(__file__).resolve().parents[1]


def timed(fn, repeat):
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        times.append(1e3 * (time.perf_counter() - start))
    return statistics.median(times), result


class Octrace:
    name = "octrace"

    def build(self, v, f):
        scene = self.unbuilt(v, f)
        scene.commit()
        return scene

    def cast(self, scene, rays):
        a = scene.cast_rays(rays)
        return a["t_hit"], np.where(a["primitive_ids"] == octrace.INVALID_ID, -1, a["primitive_ids"].astype(np.int64))

    def distance(self, scene, points):
        return scene.compute_distance(points)

    def unbuilt(self, v, f):
        return octrace.RaycastingScene(v, f)


class Open3D:
    name = "open3d"

    def __init__(self):
        import open3d as o3d
        self.o3d = o3d

    def build(self, v, f):
        scene = self.unbuilt(v, f)
        scene.cast_rays(self.o3d.core.Tensor(np.array([[0, 0, 0, 0, 0, 1]], np.float32)))  # builds its BVH
        return scene

    def cast(self, scene, rays):
        a = scene.cast_rays(self.o3d.core.Tensor(rays))
        prim = a["primitive_ids"].numpy()
        return a["t_hit"].numpy(), np.where(prim == 0xFFFFFFFF, -1, prim.astype(np.int64))

    def distance(self, scene, points):
        return scene.compute_distance(self.o3d.core.Tensor(points)).numpy()

    def unbuilt(self, v, f):
        scene = self.o3d.t.geometry.RaycastingScene()
        scene.add_triangles(self.o3d.core.Tensor(v), self.o3d.core.Tensor(f.astype(np.uint32)))
        return scene


class Embreex:
    name = "embreex"

    def __init__(self):
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh
        self.scene_type, self.mesh_type = rtcore_scene.EmbreeScene, TriangleMesh

    def build(self, v, f):
        scene = self.scene_type()
        self.mesh_type(scene, v, f.astype(np.int32))
        scene.run(np.zeros((1, 3), np.float32), np.array([[0, 0, 1]], np.float32))  # commits the scene
        return scene

    def cast(self, scene, rays):
        a = scene.run(np.ascontiguousarray(rays[:, :3]), np.ascontiguousarray(rays[:, 3:]), output=1)
        prim = a["primID"].astype(np.int64)
        return np.where(prim < 0, np.inf, a["tfar"]), prim


class Trimesh:
    name = "trimesh"

    def __init__(self):
        import trimesh
        self.trimesh = trimesh
        self.name = "trimesh+embree" if trimesh.ray.has_embree else "trimesh"

    def build(self, v, f):
        mesh = self.trimesh.Trimesh(v, f, process=False)
        mesh.ray.intersects_first(np.zeros((1, 3)), np.array([[0.0, 0, 1]]))
        return mesh

    def cast(self, mesh, rays):
        prim = mesh.ray.intersects_first(rays[:, :3], rays[:, 3:]).astype(np.int64)
        return None, prim


def camera_rays(v):
    lo, hi = v.min(0), v.max(0)
    center, radius = (lo + hi) / 2, float(np.linalg.norm(hi - lo)) / 2
    y_up = (hi - lo)[1] >= (hi - lo)[2]
    eye = center + 3.0 * radius * (np.array([0.6, 0.5, 0.6]) if y_up else np.array([0.6, -0.6, 0.5]))
    return octrace.create_rays_pinhole(40, center, eye, [0, 1, 0] if y_up else [0, 0, 1], 1024, 768).reshape(-1, 6), radius


def diffuse_rays(scene, primary, radius, seed=1):
    a = scene.cast_rays(primary)
    hit = np.isfinite(a["t_hit"])
    n = a["primitive_normals"][hit].astype(np.float64)
    d_in = primary[hit, 3:]
    n *= -np.sign(np.einsum("ij,ij->i", n, d_in))[:, None]  # the side the ray came from
    points = primary[hit, :3] + a["t_hit"][hit, None] * d_in + 1e-4 * radius * n
    rng = np.random.default_rng(seed)
    u1, u2 = rng.random(len(n)), rng.random(len(n))
    r, phi = np.sqrt(u1), 2 * np.pi * u2
    helper = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    tx = np.cross(n, helper)
    tx /= np.linalg.norm(tx, axis=1, keepdims=True)
    ty = np.cross(n, tx)
    d = (r * np.cos(phi))[:, None] * tx + (r * np.sin(phi))[:, None] * ty + np.sqrt(1 - u1)[:, None] * n
    return np.hstack([points, d]).astype(np.float32)


def grid_points(v, side=64):
    """A side^3 grid over the mesh's box padded by a tenth: the points of a distance field."""
    lo, hi = v.min(0), v.max(0)
    pad = 0.1 * (hi - lo)
    axes = [np.linspace(lo[a] - pad[a], hi[a] + pad[a], side) for a in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).astype(np.float32).reshape(-1, 3)


def meshes(paths):
    if paths:
        return [(pathlib.Path(p).name, *octrace.load_mesh(p)) for p in paths]
    found = []
    shared = pathlib.Path(os.environ.get("OCTRACE_MESH_DIR", ROOT.parent / "shared" / "meshes"))
    for name in ("bun_zipper_le.ply", "dragon_vrip_le.ply"):
        if (shared / name).is_file():
            found.append((name, *octrace.load_mesh(str(shared / name))))
    v, f = octrace.procedural_scene()
    found.append(("builtin", v, f))
    return found


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("meshes", nargs="*")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json")
    args = parser.parse_args()
    peers = [Octrace()]
    for peer in (Open3D, Embreex, Trimesh):
        try:
            peers.append(peer())
        except ImportError as e:
            print(f"skipped {peer.__name__}: {e}")
    records = []
    for mesh_name, v, f in meshes(args.meshes):
        primary, radius = camera_rays(v)
        built = {}
        for peer in peers:
            build_ms, built[peer.name] = timed(lambda: peer.build(v, f), 3)
            records.append(dict(mesh=mesh_name, triangles=len(f), peer=peer.name, workload="build", build_ms=build_ms))
        workloads = {"primary": primary, "diffuse": diffuse_rays(built["octrace"], primary, radius)}
        for workload, rays in workloads.items():
            reference = None
            for peer in peers:
                cast_ms, (t, prim) = timed(lambda: peer.cast(built[peer.name], rays), args.repeat)
                if reference is None:
                    reference = prim
                build_ms = next(r["build_ms"] for r in records if r["mesh"] == mesh_name and r["peer"] == peer.name)
                records.append(dict(mesh=mesh_name, triangles=len(f), peer=peer.name, workload=workload, rays=len(rays),
                                    cast_ms=cast_ms, mrays_per_s=len(rays) / cast_ms / 1e3, build_ms=build_ms,
                                    end_to_end_ms=build_ms + cast_ms, agree=float(np.mean(prim == reference)),
                                    hits=float(np.mean(prim >= 0))))
        # Distances (the peers with a point query): to the first answer from a fresh scene (the
        # structure built inside), and the median of --repeat on the built scene.
        points, reference = grid_points(v), None
        for peer in (p for p in peers if hasattr(p, "distance")):
            start = time.perf_counter()
            fresh = peer.unbuilt(v, f)
            peer.distance(fresh, points)
            first_ms = 1e3 * (time.perf_counter() - start)
            query_ms, d = timed(lambda: peer.distance(fresh, points), args.repeat)
            if reference is None:
                reference = d
            records.append(dict(mesh=mesh_name, triangles=len(f), peer=peer.name, workload="distance", points=len(points),
                                query_ms=query_ms, first_ms=first_ms, max_difference=float(np.max(np.abs(d - reference)))))
    machine = f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    print(f"\n{machine}; cast: median of {args.repeat}; build: median of 3\n")
    print("| mesh | workload | rays | " + " | ".join(f"{p.name} Mrays/s" for p in peers) + " | " +
          " | ".join(f"{p.name} build+cast ms" for p in peers) + " | agree with octrace |")
    print("|" + "---|" * (3 + 2 * len(peers) + 1))
    for mesh_name, *_ in meshes(args.meshes) if args.meshes else [(r["mesh"],) for r in records if r["peer"] == "octrace" and r["workload"] == "build"]:
        for workload in ("primary", "diffuse"):
            row = [r for r in records if r["mesh"] == mesh_name and r["workload"] == workload]
            if not row:
                continue
            by = {r["peer"]: r for r in row}
            print(f"| {mesh_name} | {workload} | {row[0]['rays']} | " +
                  " | ".join(f"{by[p.name]['mrays_per_s']:.2f}" for p in peers) + " | " +
                  " | ".join(f"{by[p.name]['end_to_end_ms']:.0f}" for p in peers) + " | " +
                  ", ".join(f"{p.name} {by[p.name]['agree']:.4f}" for p in peers[1:]) + " |")
    print("\n| mesh | triangles | " + " | ".join(f"{p.name} build ms" for p in peers) + " |")
    print("|" + "---|" * (2 + len(peers)))
    for r in records:
        if r["workload"] == "build" and r["peer"] == "octrace":
            by = {x["peer"]: x for x in records if x["mesh"] == r["mesh"] and x["workload"] == "build"}
            print(f"| {r['mesh']} | {r['triangles']} | " + " | ".join(f"{by[p.name]['build_ms']:.0f}" for p in peers) + " |")
    distance = [r for r in records if r["workload"] == "distance"]
    if distance:
        names = [p.name for p in peers if hasattr(p, "distance")]
        print("\n| mesh | points | " + " | ".join(f"{n} compute_distance ms" for n in names) + " | " +
              " | ".join(f"{n} first call ms (build included)" for n in names) + " | largest difference from octrace |")
        print("|" + "---|" * (3 + 2 * len(names)))
        for mesh_name in dict.fromkeys(r["mesh"] for r in distance):
            by = {r["peer"]: r for r in distance if r["mesh"] == mesh_name}
            print(f"| {mesh_name} | {by['octrace']['points']} | " + " | ".join(f"{by[n]['query_ms']:.0f}" for n in names) + " | " +
                  " | ".join(f"{by[n]['first_ms']:.0f}" for n in names) + " | " +
                  ", ".join(f"{n} {by[n]['max_difference']:.1e}" for n in names[1:]) + " |")
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps({"machine": machine, "records": records}, indent=1))


if __name__ == "__main__":
    main()
