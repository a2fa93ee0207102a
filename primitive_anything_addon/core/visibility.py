"""Keep the samples on a mesh's outer surface, dropping faces buried inside the shape.

Real meshes are often overlapping parts (a leg pushed into a seat) whose buried faces
nobody sees; the model was trained on outer surfaces only.  Ray casting a million faces
is too slow in plain NumPy, so we flood-fill the empty space from the border of a voxel
grid of the samples: a sample whose voxel touches outside-reachable empty space is on the
outer surface.  Cost: O(resolution^3) boolean ops per dilation step.
"""
from __future__ import annotations

import numpy as np

RESOLUTION = 40  # voxels along the longest side; needs ~10 samples per surface voxel
DENSE_SAMPLES = 60_000  # samples used to build the occupancy grid


def _dilate(mask):
    out = mask.copy()
    out[1:] |= mask[:-1]
    out[:-1] |= mask[1:]
    out[:, 1:] |= mask[:, :-1]
    out[:, :-1] |= mask[:, 1:]
    out[:, :, 1:] |= mask[:, :, :-1]
    out[:, :, :-1] |= mask[:, :, 1:]
    return out


def outside_space(occupied):
    """Empty voxels connected to the grid's border through empty voxels (6-connectivity)."""
    free = ~occupied
    reach = np.zeros_like(occupied)
    reach[[0, -1], :, :] = free[[0, -1], :, :]
    reach[:, [0, -1], :] |= free[:, [0, -1], :]
    reach[:, :, [0, -1]] |= free[:, :, [0, -1]]
    while True:
        grown = _dilate(reach) & free
        if grown.sum() == reach.sum():
            return reach
        reach = grown


def outer_surface_mask(points, resolution=RESOLUTION, min_keep=0.3):
    """(m,) bool: True for samples on the outer surface.

    points : (m, 3) float.  The grid spans the points' bounding box plus one empty voxel
    on each side.  If fewer than ``min_keep`` of the points would remain (an open or
    sparse mesh that the fill leaks through oddly), every point is kept.
    """
    p = np.asarray(points, dtype=np.float64)
    lo, hi = p.min(0), p.max(0)
    size = max(float((hi - lo).max()), 1e-12)
    cell = size / (resolution - 2)
    idx = np.floor((p - lo) / cell).astype(np.int64) + 1
    dims = np.ceil((hi - lo) / cell).astype(np.int64) + 3
    occupied = np.zeros(tuple(dims), dtype=bool)
    occupied[idx[:, 0], idx[:, 1], idx[:, 2]] = True
    reach = _dilate(_dilate(outside_space(occupied)))  # a shell on a voxel boundary is two voxels thick
    keep = reach[idx[:, 0], idx[:, 1], idx[:, 2]]
    if keep.mean() < min_keep:
        return np.ones(len(p), dtype=bool)
    return keep
