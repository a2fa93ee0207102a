"""A small NumPy renderer for previews and report pictures: splatted, z-buffered PNGs.

    from primitive_anything_addon.preview import render_comparison
    render_comparison("chair.png", result.points, result.normalized)   # input | primitives

No matplotlib or PIL is needed (neither ships with Blender or this project's venv):
surfaces are drawn as dense point splats with a z-buffer, and PNGs are written with
zlib.  Everything is drawn in the model frame (centred, longest side 1.6).  Used by the
command line's --png, the corpus report and the benchmarks; good enough to see what the
model reads and makes, not meant to be pretty.
"""
from __future__ import annotations

import math
import struct
import zlib

import numpy as np

from .core.primitives import Assembly
from .core.sampling import sample_primitives

BACKGROUND = (255, 255, 255)
GAP = 4  # pixels of background between panels
LIGHT = np.array([0.35, -0.45, 0.82]) / np.linalg.norm([0.35, -0.45, 0.82])  # camera frame

# 3x5 digit glyphs, one string of 15 bits per digit (rows top to bottom).
_DIGITS = [
    "111101101101111", "010110010010111", "111001111100111", "111001111001111", "101101111001001",
    "111100111001111", "111100111101111", "111001001001001", "111101111101111", "111101111001111",
]


def view_matrix(azimuth=-35.0, elevation=25.0):
    """Rows = camera right, up, towards-viewer axes, for a camera looking at the origin."""
    a, e = math.radians(azimuth), math.radians(elevation)
    forward = np.array([math.cos(e) * math.sin(a), -math.cos(e) * math.cos(a), math.sin(e)])  # to viewer
    right = np.cross([0.0, 0.0, 1.0], forward)
    right /= np.linalg.norm(right)
    up = np.cross(forward, right)
    return np.stack([right, up, forward])


def palette(count, seed=7):
    """Distinct-ish saturated colours, (count, 3) float in [0, 1]."""
    h = (np.arange(count) * 0.618033988749895 + np.random.default_rng(seed).random()) % 1.0
    s, v = 0.55, 0.92
    k = (np.array([5.0, 3.0, 1.0])[None, :] + h[:, None] * 6) % 6
    return v - v * s * np.clip(np.minimum(k, 4 - k), 0, 1)


def splat(image, depth, points, colors, view, half_extent=1.2, size=2):
    """Draw points (m, 3) with colours (m, 3) in [0, 1] into image (H, W, 3) float, z-buffered."""
    H, W = image.shape[:2]
    cam = np.asarray(points, dtype=np.float64) @ view.T
    ix = ((cam[:, 0] / half_extent + 1) * 0.5 * (W - 1)).astype(np.int64)
    iy = ((1 - cam[:, 1] / half_extent) * 0.5 * (H - 1)).astype(np.int64)
    z = cam[:, 2]
    xs, ys, zs, cs = [], [], [], []
    for dx in range(size):
        for dy in range(size):
            xs.append(ix + dx), ys.append(iy + dy), zs.append(z), cs.append(colors)
    x, y, z, c = np.concatenate(xs), np.concatenate(ys), np.concatenate(zs), np.concatenate(cs)
    ok = (x >= 0) & (x < W) & (y >= 0) & (y < H)
    x, y, z, c = x[ok], y[ok], z[ok], c[ok]
    pix = y * W + x
    order = np.lexsort((-z, pix))  # nearest (largest z, towards the viewer) first per pixel
    pix, z, c = pix[order], z[order], c[order]
    first = np.ones(len(pix), dtype=bool)
    first[1:] = pix[1:] != pix[:-1]
    pix, z, c = pix[first], z[first], c[first]
    flat_depth, flat_img = depth.reshape(-1), image.reshape(-1, 3)
    win = z > flat_depth[pix]
    flat_depth[pix[win]] = z[win]
    flat_img[pix[win]] = c[win]


def shade(normals, view, base):
    """Lambert shading in the camera frame, two-sided."""
    n = np.asarray(normals) @ view.T
    lam = np.abs(n @ LIGHT)
    return base * (0.35 + 0.65 * lam)[:, None]


def render_assembly(assembly: Assembly, size=160, view=None, density=10, seed=0):
    """RGB float image (size, size, 3) of an assembly in the normalized frame, one colour per primitive."""
    view = view_matrix() if view is None else view
    img = np.ones((size, size, 3)) * np.array(BACKGROUND) / 255
    depth = np.full(size * size, -np.inf).reshape(size, size)
    if len(assembly):
        pts, nrm, own = sample_primitives(assembly, density * size * size, seed)
        splat(img, depth, pts, shade(nrm, view, palette(len(assembly))[own]), view)
    return img


def render_points(points, normals=None, size=160, view=None):
    """RGB float image of a point cloud (grey): Lambert-shaded with normals, depth-shaded without."""
    view = view_matrix() if view is None else view
    img = np.ones((size, size, 3)) * np.array(BACKGROUND) / 255
    depth = np.full((size, size), -np.inf)
    base = np.full((len(points), 3), 0.45)
    if normals is None:
        z = np.asarray(points, dtype=np.float64) @ view[2]  # towards the viewer
        near = (z - z.min()) / max(float(np.ptp(z)), 1e-12) if len(z) else z
        colors = base * (0.55 + 0.45 * near)[:, None]
    else:
        colors = shade(normals, view, base)
    splat(img, depth, points, colors, view, size=2)
    return img


def side_by_side(panels, gap=GAP):
    """Equally tall (H, W, 3) images left to right, ``gap`` background pixels between."""
    bar = np.ones((panels[0].shape[0], gap, 3)) * np.array(BACKGROUND) / 255
    return np.concatenate(sum(([p, bar] for p in panels), [])[:-1], axis=1)


def render_comparison(path, points, assembly: Assembly, size=320, normals=None):
    """Write one PNG: the input point cloud (left) beside the assembly (right).

    points : (m, 3) float and assembly, both in the model frame;  normals : optional (m, 3)
    for shading the points;  size : pixels of each square panel.
    """
    write_png(path, side_by_side([render_points(points, normals, size=size), render_assembly(assembly, size=size)]))


def draw_number(image, value, x, y, scale=2, color=(0.0, 0.0, 0.0)):
    """Write a non-negative integer with the 3x5 digit font at pixel (x, y), top-left."""
    for k, ch in enumerate(str(int(value))):
        glyph = np.array([int(b) for b in _DIGITS[int(ch)]], dtype=bool).reshape(5, 3)
        block = np.kron(glyph, np.ones((scale, scale), dtype=bool))
        x0 = x + k * 4 * scale
        h, w = block.shape
        region = image[y : y + h, x0 : x0 + w]
        region[block[: region.shape[0], : region.shape[1]]] = color


def bar_chart(values, height=120, bar=6, gap=2, color=(0.25, 0.45, 0.8)):
    """A plain bar chart image (no text) of non-negative values."""
    values = np.asarray(values, dtype=np.float64)
    W = len(values) * (bar + gap) + gap
    img = np.ones((height, W, 3))
    top = values.max() if len(values) and values.max() > 0 else 1.0
    for i, v in enumerate(values):
        h = int(round((height - 4) * v / top))
        x = gap + i * (bar + gap)
        img[height - h :, x : x + bar] = color
    return img


def write_png(path, image):
    """Write an (H, W, 3) float [0, 1] or uint8 image as an 8-bit RGB PNG."""
    a = np.asarray(image)
    if a.dtype != np.uint8:
        a = (np.clip(a, 0, 1) * 255 + 0.5).astype(np.uint8)
    H, W = a.shape[:2]
    raw = b"".join(b"\x00" + a[r].tobytes() for r in range(H))  # filter type 0 per row

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)
