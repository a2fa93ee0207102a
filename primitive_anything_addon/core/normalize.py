"""The model's frame: bounding-box centre at the origin, longest side 1.6, and an object
turned about the vertical turned square to the axes first (``upright_turn``).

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


# An object turned about the vertical is read square to the axes: the corpus's parts are
# square to their object, so the decoder's rotation bins, the boards' face planes and the
# rows' steps are all easiest there (a bookshelf turned 30 degrees to face a wall: 18 parts as
# it lies, its 10 boards read square; docs/experiments.md).
TURN_COHERENCE = 0.15  # below this the upright faces agree on no square frame (a teapot: 0.07)
TURN_SNAP = np.radians(1.5)  # a smaller turn is noise on an object already square (a bottle: 0.4 deg)


def upright_turn(normals, coherence=TURN_COHERENCE, snap=TURN_SNAP):
    """The turn about z (radians) that squares the input's upright faces to the x and y axes.

    A square frame repeats every 90 degrees, so each normal's heading counts four times over
    (4 * phi), weighted by how upright its face is; the mean of those unit vectors points to
    the frame, and its length says how many of the faces agree on it (1: all, as for a box;
    0: none, as for a cylinder or a sphere).  0.0 where they do not agree or already fit.
    Samples are area-uniform, so each normal stands for an equal share of the surface.
    """
    n = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    upright = n[:, 0] ** 2 + n[:, 1] ** 2
    total = float(upright.sum())
    if total <= 0:
        return 0.0
    mean = np.sum(upright * np.exp(4j * np.arctan2(n[:, 1], n[:, 0]))) / total
    if abs(mean) < coherence:
        return 0.0
    turn = -float(np.angle(mean)) / 4.0
    return 0.0 if abs(turn) < snap else turn


def turn_about_z(turn):
    """4x4 rotation by ``turn`` radians about z (counter-clockwise seen from above)."""
    c, s = np.cos(turn), np.sin(turn)
    R = np.eye(4)
    R[:2, :2] = [[c, -s], [s, c]]
    return R


def turned_frame(vertices, turn, target=TARGET_EXTENT):
    """4x4 similarity that turns model-frame ``vertices`` by ``turn`` about z and puts them
    back in a model frame of their own (the turned bounding box centred, longest side 1.6)."""
    R = turn_about_z(turn)
    return normalization_matrix(apply(R, vertices), target) @ R
