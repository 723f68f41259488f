"""RaycastingScene against a NumPy brute force, the command line, itself across threads and
backends, and pickling; the Open3D-shaped results."""
import concurrent.futures
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest

import octrace
from conftest import ROOT, brute_force, mesh_path, random_rays, random_soup


def test_nearest_hits_equal_brute_force(soup):
    vertices, triangles = soup
    scene = octrace.RaycastingScene(vertices, triangles)
    rays = random_rays(4000, 8)
    answers = scene.cast_rays(rays)
    t, prim, sure = brute_force(vertices, triangles, rays)
    assert sure.mean() > 0.99
    hit = np.isfinite(t)
    assert 0.3 < hit.mean() < 0.99, "the rays should both hit and miss"
    expected_prim = np.where(hit, prim, octrace.INVALID_ID).astype(np.uint32)
    np.testing.assert_array_equal(answers["primitive_ids"][sure], expected_prim[sure])
    np.testing.assert_array_equal(np.isfinite(answers["t_hit"][sure]), hit[sure])
    np.testing.assert_allclose(answers["t_hit"][sure & hit], t[sure & hit], rtol=1e-5)
    np.testing.assert_array_equal(answers["geometry_ids"], np.where(np.isfinite(answers["t_hit"]), 0, octrace.INVALID_ID))
    # Normals: unit, perpendicular to the hit triangle.
    h = np.isfinite(answers["t_hit"])
    n = answers["primitive_normals"][h]
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=1e-5)
    tri = vertices[triangles[answers["primitive_ids"][h]]]
    np.testing.assert_allclose(np.einsum("ik,ik->i", n, tri[:, 1] - tri[:, 0]), 0.0, atol=1e-5)
    # The hit point from t and from the barycentric weights agree.
    uv = answers["primitive_uvs"][h]
    from_uv = (1 - uv[:, :1] - uv[:, 1:]) * tri[:, 0] + uv[:, :1] * tri[:, 1] + uv[:, 1:] * tri[:, 2]
    from_t = rays[h, 0:3] + answers["t_hit"][h, None] * rays[h, 3:6]
    np.testing.assert_allclose(from_uv, from_t, atol=1e-4)
    # Misses say so as Open3D does.
    assert np.all(answers["primitive_ids"][~h] == octrace.INVALID_ID)
    assert np.all(answers["primitive_uvs"][~h] == 0) and np.all(answers["primitive_normals"][~h] == 0)


def test_occlusion_counts_and_lists(soup):
    vertices, triangles = soup
    scene = octrace.RaycastingScene(vertices, triangles)
    rays = random_rays(1500, 9)
    t, _, sure = brute_force(vertices, triangles, rays)
    occluded = scene.test_occlusions(rays)
    assert occluded.dtype == np.bool_
    np.testing.assert_array_equal(occluded[sure], np.isfinite(t)[sure])
    # A window that ends before the nearest hit sees nothing: per ray as (N, 8) rays, or for all
    # rays by tfar (which replaces the rays' own window).
    near = np.where(np.isfinite(t), t, 1.0)
    eight = np.hstack([rays[:, :3], np.zeros((len(rays), 1)), rays[:, 3:], 0.999 * near[:, None]]).astype(np.float32)
    assert not scene.test_occlusions(eight[sure]).any()
    assert not scene.test_occlusions(eight[sure], tfar=0.999 * near[sure].min()).any()
    np.testing.assert_array_equal(scene.test_occlusions(eight, tfar=np.inf)[sure], np.isfinite(t)[sure])
    counts = scene.count_intersections(rays)
    listed = scene.list_intersections(rays)
    splits = listed["ray_splits"]
    assert splits.shape == (len(rays) + 1,) and splits[0] == 0
    np.testing.assert_array_equal(np.diff(splits), counts)
    np.testing.assert_array_equal(listed["ray_ids"], np.repeat(np.arange(len(rays)), counts))
    assert listed["primitive_uvs"].shape == (splits[-1], 2)
    # Per ray: the first listed hit is cast_rays' nearest, and t grows.
    first = scene.cast_rays(rays)
    has = counts > 0
    np.testing.assert_array_equal(listed["primitive_ids"][splits[:-1][has]], first["primitive_ids"][has])
    assert np.all(np.diff(listed["t_hit"])[np.diff(listed["ray_ids"]) == 0] >= 0)
    # Every listed hit is a real one: the brute force in each listed triangle's own window.
    for r in np.flatnonzero(counts > 1)[:50]:
        for k in range(splits[r], splits[r + 1]):
            prim = listed["primitive_ids"][k]
            one = brute_force(vertices, triangles[prim:prim + 1], rays[r:r + 1])[0][0]
            assert np.isclose(one, listed["t_hit"][k], rtol=1e-5)


def test_inputs_in_any_layout_give_the_same_answers(soup):
    vertices, triangles = soup
    scene = octrace.RaycastingScene(vertices.astype(np.float64), triangles.astype(np.int32))
    rays = random_rays(2000, 10)
    base = scene.cast_rays(rays)["t_hit"]
    np.testing.assert_array_equal(scene.cast_rays(rays.astype(np.float64))["t_hit"], base)
    np.testing.assert_array_equal(scene.cast_rays(np.asfortranarray(rays))["t_hit"], base)
    wide = np.zeros((2000, 12), np.float32)
    wide[:, :6] = rays
    np.testing.assert_array_equal(scene.cast_rays(wide[:, :6])["t_hit"], base)
    eight = np.hstack([rays[:, :3], np.zeros((2000, 1)), rays[:, 3:], np.full((2000, 1), np.inf)]).astype(np.float32)
    np.testing.assert_array_equal(scene.cast_rays(eight)["t_hit"], base)
    np.testing.assert_array_equal(scene.cast_rays(rays.tolist())["t_hit"], base)
    # Leading dimensions are kept.
    image = scene.cast_rays(rays.reshape(40, 50, 6))
    assert image["t_hit"].shape == (40, 50) and image["primitive_normals"].shape == (40, 50, 3)
    np.testing.assert_array_equal(image["t_hit"].reshape(-1), base)


def test_threads_and_concurrent_calls_agree(soup):
    vertices, triangles = soup
    scene = octrace.RaycastingScene(vertices, triangles)
    rays = random_rays(20000, 11)
    one = scene.cast_rays(rays, nthreads=1)
    for answer in (scene.cast_rays(rays, nthreads=2), scene.cast_rays(rays)):
        for key in one:
            np.testing.assert_array_equal(answer[key], one[key])
    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        results = list(pool.map(lambda r: scene.cast_rays(r)["primitive_ids"], [rays] * 8))
    for r in results:
        np.testing.assert_array_equal(r, one["primitive_ids"])


def test_backends_agree(soup):
    vertices, triangles = soup
    rays = random_rays(3000, 12)
    octree = octrace.RaycastingScene(vertices, triangles).cast_rays(rays)
    bvh = octrace.RaycastingScene(vertices, triangles, backend="bvh").cast_rays(rays)
    for key in octree:
        np.testing.assert_array_equal(bvh[key], octree[key])
    try:
        embree = octrace.RaycastingScene(vertices, triangles, backend="embree")
    except octrace.Error as e:
        pytest.skip(f"no Embree: {e}")
    same = embree.cast_rays(rays)["primitive_ids"] == octree["primitive_ids"]
    assert same.mean() > 0.999  # Embree rounds in float


def test_every_instruction_set_gives_the_same_answers(tmp_path):
    # OCTRACE_ISA picks the kernels; each set this CPU runs answers bit for bit alike, and one it
    # lacks is refused at the first trace.
    script = (
        "import sys, numpy as np, octrace\n"
        "from conftest import random_rays, random_soup\n"
        "v, t = random_soup(2000, 5)\n"
        "a = octrace.RaycastingScene(v, t).cast_rays(random_rays(4000, 6))\n"
        "np.save(sys.argv[1], np.stack([a['t_hit'], a['primitive_ids'].astype(np.float32)]))\n"
        "print(octrace.cpu_kernels())\n")
    here = os.path.dirname(__file__)
    default = octrace.cpu_kernels()
    assert default in ("avx512", "avx2", "x86-64", "portable", "native")
    answers = {}
    for isa in ["", "x86-64", "avx2", "avx512"]:
        env = dict(os.environ, OCTRACE_ISA=isa, PYTHONPATH=here)
        out = tmp_path / f"hits_{isa or 'default'}.npy"
        run = subprocess.run([sys.executable, "-c", script, str(out)], env=env, capture_output=True, text=True)
        if run.returncode != 0:
            assert isa and f"OCTRACE_ISA={isa}: not a set of kernels" in run.stderr, run.stderr
            continue
        assert run.stdout.strip() == (isa or default)
        answers[isa or default] = np.load(out)
    assert default in answers and len(answers) >= 2
    for isa, hits in answers.items():
        np.testing.assert_array_equal(hits, answers[default], err_msg=isa)


def test_rays_skip_the_face_they_leave(soup):
    # Secondary rays from primary hits, at tmin 0 and no offset: without the skip many hit their
    # own face again; with it none does, and the answers are the brute force's without that face.
    v, f = soup
    scene = octrace.RaycastingScene(v, f)
    rays = random_rays(3000, 21)
    first = scene.cast_rays(rays)
    hit = np.isfinite(first["t_hit"])
    points = rays[hit, :3] + first["t_hit"][hit, None] * rays[hit, 3:]
    second = np.hstack([points, np.random.default_rng(3).normal(size=points.shape)]).astype(np.float32)
    own = first["primitive_ids"][hit]
    plain = scene.cast_rays(second)
    skipped = scene.cast_rays(second, skip_primitive_ids=own)
    assert np.mean(plain["primitive_ids"] == own) > 0.2
    assert not np.any(skipped["primitive_ids"] == own)
    best, prim, sure = brute_force(v, f, second, skip=own.astype(np.int64))
    got = np.where(skipped["primitive_ids"] == octrace.INVALID_ID, -1, skipped["primitive_ids"].astype(np.int64))
    assert sure.mean() > 0.9
    np.testing.assert_array_equal(got[sure], prim[sure])
    occluded = scene.test_occlusions(second, skip_primitive_ids=own)
    np.testing.assert_array_equal(occluded, np.isfinite(skipped["t_hit"]))
    # A miss's ids (INVALID_ID) and -1 skip nothing; the ids keep the rays' shape.
    np.testing.assert_array_equal(scene.cast_rays(second, skip_primitive_ids=np.full(len(second), -1))["t_hit"], plain["t_hit"])
    grid = scene.cast_rays(second[:6].reshape(2, 3, 6), skip_primitive_ids=own[:6].reshape(2, 3))
    np.testing.assert_array_equal(grid["primitive_ids"].reshape(-1), skipped["primitive_ids"][:6])
    with pytest.raises(ValueError, match="skip_primitive_ids"):
        scene.cast_rays(second, skip_primitive_ids=own[:-1])
    with pytest.raises(ValueError, match="skip_primitive_ids: row 0"):
        scene.cast_rays(second[:1], skip_primitive_ids=[len(f)])
    with pytest.raises(ValueError, match="skip_geometry_ids"):
        scene.cast_rays(second[:1], skip_primitive_ids=[0], skip_geometry_ids=[1])


def test_geometries_and_polygon_faces(tmp_path):
    # An OBJ with a triangle (face 0) and a hexagon (face 1, four triangles), then a second mesh.
    obj = tmp_path / "hexagon.obj"
    angles = np.arange(6) * np.pi / 3
    hexagon = np.stack([np.cos(angles), np.sin(angles), np.zeros(6)], axis=1)
    lines = ["v 5 5 0", "v 6 5 0", "v 5 6 0"] + [f"v {x:.6f} {y:.6f} {z}" for x, y, z in hexagon]
    obj.write_text("\n".join(lines) + "\nf 1 2 3\nf 4 5 6 7 8 9\n")
    scene = octrace.RaycastingScene.load(obj)
    assert scene.add_triangles(hexagon + [0, 0, -2], [[0, 1, 2], [2, 3, 4], [4, 5, 0], [0, 2, 4]]) == 1
    assert scene.geometry_count == 2 and scene.triangle_count == 9
    rays = np.array([[x, 0.1, 1, 0, 0, -1] for x in (-0.8, -0.3, 0.3, 0.8)], np.float32)
    answers = scene.cast_rays(rays)
    np.testing.assert_array_equal(answers["geometry_ids"], [0, 0, 0, 0])
    np.testing.assert_array_equal(answers["primitive_ids"], [1, 1, 1, 1])  # the hexagon is face 1, whichever triangle
    listed = scene.list_intersections(rays)
    np.testing.assert_array_equal(listed["geometry_ids"], [0, 1] * 4)
    np.testing.assert_array_equal(scene.count_intersections(rays), [2, 2, 2, 2])
    # Saved and loaded, and pickled: the same geometries and faces.
    scene.save(tmp_path / "scene.oct")
    for other in (octrace.RaycastingScene.load(tmp_path / "scene.oct"), pickle.loads(pickle.dumps(scene)),
                  octrace.RaycastingScene.load(tmp_path / "scene.oct", backend="bvh")):
        again = other.cast_rays(rays)
        for key in answers:
            np.testing.assert_array_equal(again[key], answers[key])
        assert other.geometry_count == 2
    # Skipping names a face in its geometry; a polygon cannot be skipped, a triangle can.
    down = np.array([[5.2, 5.2, 1, 0, 0, -1], [0.1, 0.1, 1, 0, 0, -1]], np.float32)
    np.testing.assert_array_equal(scene.cast_rays(down, skip_primitive_ids=[0, 3], skip_geometry_ids=[0, 1])["t_hit"],
                                  [np.inf, 1.0])
    with pytest.raises(ValueError, match="polygon of 4 triangles"):
        scene.cast_rays(down, skip_primitive_ids=[0, 1], skip_geometry_ids=[0, 0])
    with pytest.raises(ValueError, match="skip_geometry_ids: needed"):
        scene.cast_rays(down, skip_primitive_ids=[0, 1])


def test_pickle_keeps_options_and_answers(soup):
    vertices, triangles = soup
    scene = octrace.RaycastingScene(vertices, triangles, leaf_size=8, nthreads=1)
    rays = random_rays(1000, 13)
    back = pickle.loads(pickle.dumps(scene))
    assert back.backend == "octree" and back._options == scene._options
    for key, value in scene.cast_rays(rays).items():
        np.testing.assert_array_equal(back.cast_rays(rays)[key], value)


def test_ten_million_rays():
    vertices, triangles = octrace.procedural_scene(10000)
    scene = octrace.RaycastingScene(vertices, triangles)
    rng = np.random.default_rng(14)
    lo, hi = vertices.min(0), vertices.max(0)
    n = 10_000_000
    rays = np.empty((n, 8), np.float32)
    rays[:, 0:3] = lo - 0.5 * (hi - lo) + rng.random((n, 3), np.float32) * 2 * (hi - lo)
    rays[:, 3] = 0
    rays[:, 4:7] = rng.standard_normal((n, 3), np.float32)
    rays[:, 7] = np.inf
    answers = scene.cast_rays(rays)
    assert answers["t_hit"].shape == (n,)
    hit = np.isfinite(answers["t_hit"])
    assert 0.05 < hit.mean() < 0.95
    sample = rng.choice(n, 2000, replace=False)
    for key in ("t_hit", "primitive_ids"):
        np.testing.assert_array_equal(scene.cast_rays(rays[sample])[key], answers[key][sample])


def test_stanford_bunny_matches_the_command_line(tmp_path):
    bunny = mesh_path("bun_zipper_le.ply")
    cli = os.environ.get("OCTRACE_CLI", str(ROOT / "build" / "octrace"))
    if bunny is None or not os.path.exists(cli):
        pytest.skip("needs the Stanford Bunny and the octrace command line (build/octrace or $OCTRACE_CLI)")
    scene = octrace.RaycastingScene.load(bunny)
    v = np.array([-0.0168, 0.110, -0.0015]) + 0.0
    rays = octrace.create_rays_pinhole(40, v, v + [0.1, 0.1, 0.25], [0, 1, 0], 160, 120).reshape(-1, 6)
    eight = np.hstack([rays[:, :3], np.zeros((len(rays), 1)), rays[:, 3:], np.full((len(rays), 1), np.inf)]).astype(np.float32)
    np.save(tmp_path / "rays.npy", eight)
    subprocess.run([cli, "trace", str(bunny), "--rays", str(tmp_path / "rays.npy"), "--out", str(tmp_path / "hits.npy")],
                   check=True, capture_output=True)
    cli_hits = np.load(tmp_path / "hits.npy")
    answers = scene.cast_rays(rays)
    assert np.isfinite(answers["t_hit"]).mean() > 0.3
    np.testing.assert_array_equal(answers["t_hit"], cli_hits["t"])
    np.testing.assert_array_equal(answers["primitive_ids"].astype(np.int64), np.where(cli_hits["prim"] < 0, octrace.INVALID_ID, cli_hits["prim"].astype(np.int64)))
    np.testing.assert_array_equal(answers["primitive_uvs"][:, 0], cli_hits["u"])


def test_create_rays_pinhole_is_open3ds():
    rays = octrace.RaycastingScene.create_rays_pinhole(60, [0, 0, 0], [0, -4, 0], [0, 0, 1], 64, 48)
    assert rays.shape == (48, 64, 6) and rays.dtype == np.float32
    np.testing.assert_array_equal(rays[..., 0:3], np.broadcast_to([0, -4, 0], (48, 64, 3)))
    d = rays[..., 3:6]
    np.testing.assert_allclose(d[..., 1], 1.0, rtol=1e-6)  # t is depth along the view axis
    # Horizontal field of view: the outer pixel edges are 30 degrees off the axis.
    half = np.degrees(np.arctan(np.abs(d[24, 0, 0]) * 32 / 31.5))
    assert abs(half - 30) < 0.01
    try:
        import open3d as o3d
    except ImportError:
        return
    theirs = o3d.t.geometry.RaycastingScene.create_rays_pinhole(60, [0, 0, 0], [0, -4, 0], [0, 0, 1], 64, 48).numpy()
    np.testing.assert_allclose(rays, theirs, rtol=1e-5, atol=1e-6)


def test_bounds_and_the_example(tmp_path):
    vertices, triangles = octrace.procedural_scene(10000, seed=3)
    scene = octrace.RaycastingScene(vertices, triangles)
    lo, hi = scene.bounds()
    np.testing.assert_array_equal(lo, vertices.min(0))
    np.testing.assert_array_equal(hi, vertices.max(0))
    scene.save(tmp_path / "blob.oct")
    example = ROOT / "examples" / "python" / "depth_and_normals.py"
    done = subprocess.run([sys.executable, str(example), str(tmp_path / "blob.oct"), str(tmp_path / "blob")],
                          capture_output=True, text=True, check=True)
    assert "Mrays/s" in done.stdout
    for kind in ("depth", "normal"):
        png = (tmp_path / f"blob-{kind}.png").read_bytes()
        assert png.startswith(b"\x89PNG") and len(png) > 2000


def _closest_by_brute_force(vertices, triangles, points):
    """The distance from each point to the nearest triangle, in float64, by dense projection:
    the interior projection where it falls inside, else the nearest of the three edges."""
    v = vertices.astype(np.float64)[triangles]
    a, b, c = v[:, 0], v[:, 1], v[:, 2]

    def to_segment(p, x, y):
        e = y - x
        s = np.clip(np.einsum("pk,tk->pt", p, e) - np.einsum("tk,tk->t", x, e), 0, None) / np.maximum(np.einsum("tk,tk->t", e, e), 1e-300)
        s = np.clip(s, 0, 1)
        q = x[None] + s[..., None] * e[None]
        return np.linalg.norm(p[:, None] - q, axis=-1)

    e, f = b - a, c - a
    n = np.cross(e, f)
    nn = np.einsum("tk,tk->t", n, n)
    w = points[:, None] - a[None]
    height = np.einsum("ptk,tk->pt", w, n) / np.sqrt(np.maximum(nn, 1e-300))
    foot = points[:, None] - height[..., None] * (n / np.sqrt(np.maximum(nn, 1e-300))[:, None])[None]
    # Barycentric weights of the foot.
    g = foot - a[None]
    ee, ef, ff = np.einsum("tk,tk->t", e, e), np.einsum("tk,tk->t", e, f), np.einsum("tk,tk->t", f, f)
    ge, gf = np.einsum("ptk,tk->pt", g, e), np.einsum("ptk,tk->pt", g, f)
    det = np.maximum(ee * ff - ef * ef, 1e-300)
    u, vv = (ff * ge - ef * gf) / det, (ee * gf - ef * ge) / det
    inside = (u >= 0) & (vv >= 0) & (u + vv <= 1) & (nn > 0)
    d = np.minimum(np.minimum(to_segment(points, a, b), to_segment(points, b, c)), to_segment(points, c, a))
    d = np.where(inside, np.abs(height), d)
    return d.min(axis=1), d.argmin(axis=1)


def test_closest_points_and_distances_equal_brute_force(soup):
    vertices, triangles = soup
    scene = octrace.RaycastingScene(vertices, triangles)
    points = np.random.default_rng(21).uniform(-0.5, 1.5, (600, 3)).astype(np.float32)
    d, prim = _closest_by_brute_force(vertices, triangles, points.astype(np.float64))
    answers = scene.compute_closest_points(points)
    assert answers["points"].shape == (600, 3) and answers["primitive_uvs"].shape == (600, 2)
    found = np.linalg.norm(answers["points"].astype(np.float64) - points, axis=1)
    np.testing.assert_allclose(found, d, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(scene.compute_distance(points), d, rtol=1e-5, atol=1e-6)
    # The triangle named holds the point (its weights give it) and is as near as the nearest.
    tri = vertices.astype(np.float64)[triangles[answers["primitive_ids"]]]
    uv = answers["primitive_uvs"].astype(np.float64)
    from_uv = (1 - uv[:, :1] - uv[:, 1:]) * tri[:, 0] + uv[:, :1] * tri[:, 1] + uv[:, 1:] * tri[:, 2]
    np.testing.assert_allclose(from_uv, answers["points"], atol=1e-5)
    assert np.all(answers["geometry_ids"] == 0)
    # Shapes follow the query's; NaN points have no nearest point.
    grid = scene.compute_distance(points.reshape(20, 30, 3))
    assert grid.shape == (20, 30)
    nan = scene.compute_closest_points(np.array([[np.nan, 0, 0]], np.float32))
    assert np.isnan(nan["points"]).all() and nan["primitive_ids"][0] == octrace.INVALID_ID


def test_occupancy_and_signed_distance_of_a_closed_mesh():
    vertices, triangles = octrace.procedural_scene(20000, 3)
    scene = octrace.RaycastingScene(vertices, triangles)
    rng = np.random.default_rng(22)
    g = rng.normal(size=(1000, 3))
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    inside = (g * rng.uniform(0, 0.5, (1000, 1))).astype(np.float32)   # the scene is closed, and holds radius 0.5
    outside = (g * 4.0).astype(np.float32)                              # beyond its box
    for nsamples in (1, 3):
        assert np.all(scene.compute_occupancy(inside, nsamples=nsamples) == 1.0)
        assert np.all(scene.compute_occupancy(outside, nsamples=nsamples) == 0.0)
    signed = scene.compute_signed_distance(np.vstack([inside, outside]))
    distance = scene.compute_distance(np.vstack([inside, outside]))
    np.testing.assert_array_equal(signed, np.concatenate([-distance[:1000], distance[1000:]]))
    assert np.all(distance > 0)
    with pytest.raises(ValueError, match="nsamples"):
        scene.compute_occupancy(inside, nsamples=2)
    with pytest.raises(ValueError, match="query_points"):
        scene.compute_distance(np.zeros((4, 2)))
