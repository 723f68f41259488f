"""Bad input raises ValueError naming the argument, or octrace.Error naming the file; never a crash."""
import numpy as np
import pytest

import octrace
from conftest import random_rays, random_soup


@pytest.mark.parametrize("vertices, triangles, message", [
    (np.zeros((3, 2)), [[0, 1, 2]], "vertices: expected shape (V, 3)"),
    (np.zeros((3, 3)), [[0, 1]], "triangles: expected shape (T, 3)"),
    (np.zeros((3, 3)), [[0.0, 1.0, 2.0]], "triangles: expected an integer array"),
    (np.array([["a", "b", "c"]] * 3), [[0, 1, 2]], "vertices: expected a numeric array"),
    (np.zeros((0, 3)), np.zeros((0, 3), np.int64), "vertices: an empty array"),
    (np.zeros((3, 3)), np.zeros((0, 3), np.int64), "triangles: an empty array"),
    ([[0, 0, 0], [1, np.nan, 0], [0, 1, 0]], [[0, 1, 2]], "vertices: row 1 has a NaN"),
    ([[0, 0, 0], [1, 0, 0], [0, 1e39, 0]], [[0, 1, 2]], "vertices: row 2 has a NaN or infinite"),
    (np.zeros((3, 3)), [[0, 1, 3]], "triangles: row 0 names vertex 3 of 3"),
    (np.zeros((3, 3)), [[0, 1, 2], [0, -1, 2]], "triangles: row 1 has an index outside"),
    (np.zeros((3, 3)), [[0, 1, 2**33]], "triangles: row 0 has an index outside"),
])
def test_bad_meshes_raise_value_error(vertices, triangles, message):
    scene = octrace.RaycastingScene()
    with pytest.raises(ValueError) as e:
        scene.add_triangles(vertices, triangles)
    assert message in str(e.value)
    assert scene.geometry_count == 0


def test_bad_rays_raise_value_error(soup):
    scene = octrace.RaycastingScene(*soup)
    for rays, message in [(np.zeros((4, 5)), "rays: expected shape (..., 6)"), (np.zeros(()), "rays: expected shape"),
                          (np.array([["x"] * 6]), "rays: expected a numeric array")]:
        with pytest.raises(ValueError, match=r"rays: expected"):
            scene.cast_rays(rays)


def test_odd_rays_are_documented_misses(soup):
    scene = octrace.RaycastingScene(*soup)
    rays = random_rays(6, 3)
    rays[0, 0] = np.nan
    rays[1, 3:6] = 0
    rays[2, 4] = np.inf
    answers = scene.cast_rays(rays)
    assert np.all(np.isinf(answers["t_hit"][:3]))
    assert np.all(answers["primitive_ids"][:3] == octrace.INVALID_ID)
    assert scene.count_intersections(rays)[:3].tolist() == [0, 0, 0]
    assert scene.cast_rays(np.zeros((0, 6)))["t_hit"].shape == (0,)


def test_an_empty_scene_and_bad_options():
    with pytest.raises(ValueError, match="no geometry"):
        octrace.RaycastingScene().cast_rays(random_rays(3, 1))
    with pytest.raises(octrace.Error, match="octopus"):
        octrace.RaycastingScene(backend="octopus")
    with pytest.raises(ValueError, match="leaf_size"):
        octrace.RaycastingScene(leaf_size=-1)
    with pytest.raises(ValueError, match="fov_deg"):
        octrace.create_rays_pinhole(0, [0, 0, 0], [1, 0, 0], [0, 0, 1], 4, 4)
    with pytest.raises(ValueError, match="up: parallel"):
        octrace.create_rays_pinhole(40, [0, 0, 0], [0, 0, 1], [0, 0, 1], 4, 4)
    with pytest.raises(ValueError, match="triangle count"):
        octrace.procedural_scene(5)


def test_bad_files_name_the_file(tmp_path):
    with pytest.raises(octrace.Error, match="missing.ply"):
        octrace.RaycastingScene.load(tmp_path / "missing.ply")
    bad = tmp_path / "bad.oct"
    bad.write_bytes(b"OCTRACE\x1a" + b"\0" * 300)
    with pytest.raises(octrace.Error, match="bad.oct"):
        octrace.RaycastingScene.load(bad)
    truncated = tmp_path / "truncated.ply"
    truncated.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                         "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n")
    with pytest.raises(octrace.Error, match="truncated.ply"):
        octrace.RaycastingScene.load(truncated)
    # A pickled scene whose bytes were cut short.
    restore, (data, options) = octrace.RaycastingScene(*random_soup(10, 1)).__reduce__()
    with pytest.raises(octrace.Error, match="pickled scene: .*truncated or corrupt"):
        restore(data[:-20], options)
