"""The model's frame: bounding-box centre at the origin, longest side 1.6.

Everything the model sees lives in this frame; results are mapped back with the inverse
so that users always get their own coordinates.
"""
from __future__ import annotations

import numpy as np

TARGET_EXTENT = 1.6


def normalization_matrix(points, target=TARGET_EXTENT):
    """4x4 similarity taking ``points`` (m, 3) into the model frame.

    Raises ValueError for empty, non-finite or degenerate (zero-size) input.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0:
        raise ValueError("no points to normalize")
    if not np.all(np.isfinite(p)):
        raise ValueError("coordinates contain NaN or infinite values")
    lo, hi = p.min(0), p.max(0)
    extent = float(np.max(hi - lo))
    if not extent > 1e-12 * max(1.0, float(np.abs(p).max())):
        raise ValueError("the geometry has zero size")
    k = target / extent
    M = np.eye(4)
    M[:3, :3] *= k
    M[:3, 3] = -k * (lo + hi) / 2
    return M


def apply(M, points):
    """Apply a 4x4 matrix to (m, 3) points."""
    p = np.asarray(points, dtype=np.float64)
    return p @ M[:3, :3].T + M[:3, 3]


def apply_normals(M, normals):
    """Directions under the linear part of M, renormalized (valid for similarities)."""
    n = np.asarray(normals, dtype=np.float64) @ np.linalg.inv(M[:3, :3])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
