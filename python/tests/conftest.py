"""Shared scenes, rays and the NumPy brute force the package's answers are checked against."""
import os
import pathlib

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def mesh_path(name):
    """A Stanford mesh from $OCTRACE_MESH_DIR or ../shared/meshes, or None."""
    for folder in (os.environ.get("OCTRACE_MESH_DIR"), ROOT.parent / "shared" / "meshes"):
        if folder and (pathlib.Path(folder) / name).is_file():
            return pathlib.Path(folder) / name
    return None


def random_soup(count, seed, edge=0.2):
    rng = np.random.default_rng(seed)
    centers = rng.random((count, 1, 3))
    vertices = (centers + rng.uniform(-edge, edge, (count, 3, 3))).reshape(-1, 3).astype(np.float32)
    return vertices, np.arange(3 * count, dtype=np.int64).reshape(-1, 3)


def random_rays(count, seed, lo=-0.2, hi=1.2):
    """(N, 6) rays from points around the unit cube towards points inside it."""
    rng = np.random.default_rng(seed)
    origins = rng.uniform(lo, hi, (count, 3))
    targets = rng.uniform(0.1, 0.9, (count, 3))
    return np.hstack([origins, targets - origins]).astype(np.float32)


def brute_force(vertices, triangles, rays, skip=None):
    """Nearest hit of every ray in float64 (Moller-Trumbore), ties to the smaller triangle, and the
    margin of each answer: how far its hit lies from an edge of its triangle (in barycentric units),
    or from being a hit at all, so that tests compare only rays that float64 decides. ``skip``
    (one triangle per ray, -1 for none) leaves that triangle out for that ray."""
    v = vertices.astype(np.float64)[triangles]
    a, e1, e2 = v[:, 0], v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    o, d = rays[:, None, 0:3].astype(np.float64), rays[:, None, 3:6].astype(np.float64)
    p = np.cross(d, e2)
    det = np.einsum("rtk,tk->rt", p, e1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = o - a
        u = np.einsum("rtk,rtk->rt", s, p) * inv
        q = np.cross(s, e1)
        w = np.einsum("rtk,rtk->rt", d * np.ones_like(q), q) * inv
        t = np.einsum("tk,rtk->rt", e2, q) * inv
    margin = np.minimum(np.minimum(u, w), 1.0 - u - w)
    hit = (np.abs(det) > 0) & (margin >= 0) & (t >= 0)
    if skip is not None:
        rows = np.flatnonzero(skip >= 0)
        hit[rows, skip[rows]] = False
        margin[rows, skip[rows]] = -1.0  # an excluded triangle decides nothing
    t_hit = np.where(hit, t, np.inf)
    prim = np.argmin(t_hit, axis=1)
    best = t_hit[np.arange(len(rays)), prim]
    prim = np.where(np.isfinite(best), prim, -1)
    sure = np.abs(margin[np.arange(len(rays)), np.maximum(prim, 0)]) > 1e-6
    sure &= np.where(np.isfinite(best), True, np.all(~hit | (margin < -1e-6), axis=1))
    return best, prim, sure


@pytest.fixture(scope="session")
def soup():
    return random_soup(300, 7)
