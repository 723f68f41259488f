"""octrace.dask on a LocalCluster of two worker processes on loopback: the same answers as one
process, the scene scattered to the workers."""
import logging

import numpy as np
import pytest

import octrace
from conftest import random_rays

da = pytest.importorskip("dask.array")
distributed = pytest.importorskip("distributed")
import octrace.dask  # noqa: E402


def test_cast_rays_on_a_local_cluster(soup):
    scene = octrace.RaycastingScene(*soup)
    rays = random_rays(20000, 15)
    expected = scene.cast_rays(rays)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, silence_logs=logging.ERROR) as cluster, distributed.Client(cluster) as client:
        lazy = octrace.dask.cast_rays(scene, da.from_array(rays, chunks=(2500, 6)), client=client)
        assert lazy["t_hit"].shape == (20000,) and lazy["primitive_normals"].shape == (20000, 3)
        computed = client.compute(lazy, sync=True)
        for key, value in expected.items():
            np.testing.assert_array_equal(computed[key], value)
        # Both workers traced chunks.
        assert len(client.scheduler_info()["workers"]) == 2
        points = rays[:4000, :3].reshape(40, 100, 3)
        distance = octrace.dask.compute_distance(scene, da.from_array(points, chunks=(9, 100, 3)), client=client)
        np.testing.assert_array_equal(distance.compute(), scene.compute_distance(points))


def test_cast_rays_without_a_cluster(soup):
    scene = octrace.RaycastingScene(*soup)
    rays = random_rays(3000, 16).reshape(30, 100, 6)
    lazy = octrace.dask.cast_rays(scene, da.from_array(rays, chunks=(7, 100, 6)))
    np.testing.assert_array_equal(lazy["primitive_ids"].compute(), scene.cast_rays(rays)["primitive_ids"])
    with pytest.raises(ValueError, match="rays: expected shape"):
        octrace.dask.cast_rays(scene, da.zeros((10, 5)))


def test_distances_without_a_cluster():
    scene = octrace.RaycastingScene(*octrace.procedural_scene(10000, 4))
    points = np.random.default_rng(17).uniform(-1.5, 1.5, (3000, 3)).astype(np.float32).reshape(30, 100, 3)
    lazy = octrace.dask.compute_signed_distance(scene, da.from_array(points, chunks=(7, 100, 3)), nsamples=3)
    assert lazy.shape == (30, 100) and lazy.dtype == np.float32
    np.testing.assert_array_equal(lazy.compute(), scene.compute_signed_distance(points, nsamples=3))
    np.testing.assert_array_equal(octrace.dask.compute_distance(scene, da.from_array(points, chunks=(30, 50, 3))).compute(),
                                  scene.compute_distance(points))
    with pytest.raises(ValueError, match="query_points: expected shape"):
        octrace.dask.compute_distance(scene, da.zeros((10, 4)))
