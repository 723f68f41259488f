"""Rays past one machine: ``cast_rays`` over a ``dask.array`` of rays on a ``distributed`` cluster.

The scene is sent to every worker once (``Client.scatter(..., broadcast=True)``; a scene pickles
as its ``.oct`` bytes) and each chunk of rays is traced where it lies::

    from distributed import Client
    import dask.array as da
    import octrace, octrace.dask

    client = Client("scheduler:8786")
    rays = da.from_zarr("rays.zarr")            # (N, 6) or (N, 8), chunked along N
    hits = octrace.dask.cast_rays(scene, rays)  # a dict of dask arrays, as RaycastingScene.cast_rays
    depth = hits["t_hit"].compute()
    sdf = octrace.dask.compute_signed_distance(scene, da.from_zarr("grid.zarr"))   # (..., 3) points
"""
from __future__ import annotations

from typing import Any, Dict, Optional

import numpy as np

from . import RaycastingScene

__all__ = ["cast_rays", "compute_distance", "compute_signed_distance"]

#: One record per ray: every answer of a chunk comes from one trace.
_HIT = np.dtype([("t_hit", "<f4"), ("geometry_ids", "<u4"), ("primitive_ids", "<u4"),
                 ("primitive_uvs", "<f4", (2,)), ("primitive_normals", "<f4", (3,))])


def _cast_chunk(rays: np.ndarray, scene: RaycastingScene) -> np.ndarray:
    answers = scene.cast_rays(rays)
    out = np.empty(rays.shape[:-1], _HIT)
    for name in _HIT.names:
        out[name] = answers[name]
    return out


def cast_rays(scene: RaycastingScene, rays: Any, client: Optional[Any] = None) -> Dict[str, Any]:
    """The nearest hits of a dask array of rays, ``(..., 6)`` or ``(..., 8)``, chunked along any
    axis but the last: a dict of lazy dask arrays with ``RaycastingScene.cast_rays``'s keys,
    dtypes and shapes. ``client``: the ``distributed.Client`` to scatter the scene with (default:
    the current one); without one the chunks run in this process's scheduler."""
    import dask.array as da

    rays = da.asarray(rays)
    if rays.ndim < 1 or rays.shape[-1] not in (6, 8):
        raise ValueError(f"rays: expected shape (..., 6) or (..., 8), got {rays.shape}")
    rays = rays.rechunk({rays.ndim - 1: -1})  # every chunk holds whole rays
    records = da.map_blocks(_cast_chunk, rays, _shared(scene, client), dtype=_HIT, drop_axis=rays.ndim - 1)
    return {name: records[name] for name in _HIT.names}


def _shared(scene: RaycastingScene, client: Optional[Any]) -> Any:
    """The scene as the chunks receive it: scattered to every worker of ``client`` (default:
    the current client), or itself where there is none."""
    if not isinstance(scene, RaycastingScene):
        raise ValueError(f"scene: expected an octrace.RaycastingScene, got {type(scene).__name__}")
    if client is None:
        try:
            from distributed import get_client

            client = get_client()
        except (ImportError, ValueError):
            client = None
    return client.scatter(scene, broadcast=True) if client is not None else scene


def _per_point(query: str, scene: RaycastingScene, points: Any, client: Optional[Any], **options: Any) -> Any:
    import dask.array as da

    points = da.asarray(points)
    if points.ndim < 1 or points.shape[-1] != 3:
        raise ValueError(f"query_points: expected shape (..., 3), got {points.shape}")
    points = points.rechunk({points.ndim - 1: -1})  # every chunk holds whole points
    run = lambda chunk, s: getattr(s, query)(chunk, **options)  # noqa: E731
    return da.map_blocks(run, points, _shared(scene, client), dtype=np.float32, drop_axis=points.ndim - 1)


def compute_distance(scene: RaycastingScene, query_points: Any, client: Optional[Any] = None) -> Any:
    """``RaycastingScene.compute_distance`` of a dask array of points ``(..., 3)``, chunked along
    any axis but the last: a lazy float32 array of shape ``(...)``. ``client`` as in cast_rays."""
    return _per_point("compute_distance", scene, query_points, client)


def compute_signed_distance(scene: RaycastingScene, query_points: Any, client: Optional[Any] = None, nsamples: int = 1) -> Any:
    """``RaycastingScene.compute_signed_distance`` of a dask array of points, as compute_distance."""
    return _per_point("compute_signed_distance", scene, query_points, client, nsamples=nsamples)
