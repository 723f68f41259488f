"""Renders a mesh's depth and normals with octrace: python depth_and_normals.py [MESH] [OUT_PREFIX]

MESH is any file octrace reads (PLY, OBJ, STL, OFF, glTF, .oct); without one, the built-in
scene. Writes OUT_PREFIX-depth.png and OUT_PREFIX-normal.png (default prefix: "octrace").
"""
import struct
import sys
import time
import zlib

import numpy as np

import octrace


def write_png(path, rgb):
    """An 8-bit RGB PNG from an (H, W, 3) uint8 array, with zlib alone."""
    height, width, _ = rgb.shape
    rows = b"".join(b"\0" + rgb[y].tobytes() for y in range(height))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(rows, 6)) + chunk(b"IEND", b""))


def main():
    mesh = sys.argv[1] if len(sys.argv) > 1 else None
    prefix = sys.argv[2] if len(sys.argv) > 2 else "octrace"
    scene = octrace.RaycastingScene.load(mesh) if mesh else octrace.RaycastingScene(*octrace.procedural_scene())
    start = time.perf_counter()
    scene.commit()
    print(f"{scene}: built in {1e3 * (time.perf_counter() - start):.0f} ms")

    # Look at the box's center from the front-right-above, three half-diagonals away; the up axis
    # is the box's taller one of y and z (scanned meshes come either way).
    lo, hi = scene.bounds()
    center, radius = (lo + hi) / 2, float(np.linalg.norm(hi - lo)) / 2
    y_up = (hi - lo)[1] >= (hi - lo)[2]
    up = [0, 1, 0] if y_up else [0, 0, 1]
    eye = center + 3.0 * radius * (np.array([0.6, 0.5, 0.6]) if y_up else np.array([0.6, -0.6, 0.5]))
    rays = octrace.RaycastingScene.create_rays_pinhole(40, center, eye, up, 1024, 768)

    start = time.perf_counter()
    answers = scene.cast_rays(rays)
    seconds = time.perf_counter() - start
    count = rays.shape[0] * rays.shape[1]
    print(f"cast {count} rays in {1e3 * seconds:.1f} ms: {count / seconds / 1e6:.1f} Mrays/s")

    # Open3D's pinhole rays run row 0 along the camera's +y (towards up) and column 0 along
    # up x forward (to the left): turn the image half a turn to view it upright.
    t = answers["t_hit"][::-1, ::-1]
    normals = answers["primitive_normals"][::-1, ::-1]
    hit = np.isfinite(t)
    depth = np.zeros(t.shape + (3,), np.uint8)
    if hit.any():
        near, far = t[hit].min(), t[hit].max()
        depth[hit] = (255 * (1 - 0.85 * (t[hit] - near) / max(far - near, 1e-12)))[:, None].astype(np.uint8)
    normal = np.zeros_like(depth)
    normal[hit] = (127.5 * (normals[hit] + 1)).astype(np.uint8)
    write_png(prefix + "-depth.png", depth)
    write_png(prefix + "-normal.png", normal)
    print(f"wrote {prefix}-depth.png and {prefix}-normal.png ({hit.mean():.0%} of the pixels hit)")


if __name__ == "__main__":
    main()
