"""Rings: a cluster with a hole through it, cut into sectors around the hole.

Completion cuts a cluster across the axes of its box (complete.volume_split), which serves
tables and L shapes but not a ring: half a torus fills its half of the box as the whole
torus fills the whole, so no cut saves volume and the ring came out as one disc over its
hole.  A person blocks a ring out as a loop of short pieces, so a cluster whose points,
seen along one of its box's axes, leave the middle empty and go all the way round is cut
into equal sectors about that axis, each fitted alone (a cylinder or a box along the arc),
provided its wall faces the axis (a hole through it, not a solid's walls with their ends cut off):

    parts, volume = sectors(u, normals, directions)   # u, normals: in the cluster's box's axes

The sectors compete with the axis cuts on the same measure, their boxes' total volume
(each sector's box along its own arc), so a square frame still goes to its four bars.
"""
from __future__ import annotations

import numpy as np

# complete imports this module; its names are read at call time, so the cycle is harmless
from . import complete

HOLE = 0.4  # a ring: its points keep this share of its radius clear of its centre ...
INSIDE = 0.01  # ... all but this share of them
TURNS = 16  # ... and fill every one of this many angular bins (a C is not a ring) ...
INWARD = 0.1  # ... and this share of them face the axis (cos > FACING): a wall round a hole
FACING = 0.5
SLACK = 0.15  # the fewest sectors (a multiple of 4) whose boxes take at most this much more
#               volume than the best cut's ...
MAX_SECTORS = 16  # ... of at most this many


def sectors(u, normals, directions=np.eye(3), min_points=12, most=MAX_SECTORS):
    """A ring's sectors, or None when ``u`` is no ring.

    u : (m, 3) points in the axes of their oriented box (centred near 0)
    normals : (m, 3) their outward normals in the same axes
    directions : (k, 3) unit vectors in those coordinates; the sectors are centred on the
        first one within 60 degrees of the ring's plane (else the nearest), so that a ring
        symmetric about a plane with that normal is cut symmetrically: the mirror plane's
        normal first where there is one, else the model frame's axes (the rows of the box's
        rotation R, with u = points @ R)
    -> (list of index arrays, their boxes' total volume) or None
    """
    ring = _hole(u, normals, min_points)
    if ring is None:
        return None
    k, centre = ring
    i, j = (k + 1) % 3, (k + 2) % 3
    q = u[:, [i, j]] - centre
    angle = np.arctan2(q[:, 1], q[:, 0])
    axis = np.atleast_2d(directions)[:, [i, j]]
    near = np.linalg.norm(axis, axis=1)
    axis = axis[int(np.argmax(near > 0.5)) if (near > 0.5).any() else int(np.argmax(near))]
    start = np.arctan2(axis[1], axis[0])
    # Sectors centred on that axis (a square frame: a sector a bar), or their edges on it;
    # the fewest whose boxes come within SLACK of the least volume any cut here reaches
    cuts = [_cut(q, u[:, k], angle, n, start + shift * np.pi / n, min_points)
            for n in range(4, max(most, 4) + 1, 4) for shift in (0.0, 1.0)]
    cuts = [c for c in cuts if c is not None]
    if not cuts:
        return None
    least = min(v for _, v in cuts)
    return next(c for c in cuts if c[1] <= (1.0 + SLACK) * least)


def _cut(q, height, angle, n, start, min_points):
    """n equal sectors, the first centred on ``start``.  -> (index arrays, boxes' volume) or None"""
    width = 2.0 * np.pi / n
    s = np.minimum(np.floor(((angle - start + 0.5 * width) % (2.0 * np.pi)) / width).astype(int), n - 1)
    parts, volume = [], 0.0
    for t in range(n):
        rows = np.flatnonzero(s == t)
        if len(rows) < min_points:
            return None
        a = start + t * width
        c, d = np.cos(a), np.sin(a)
        along = np.stack([q[rows] @ [c, d], q[rows] @ [-d, c], height[rows]], axis=1)
        volume += float(complete.box_volume(np.ptp(along, axis=0)))
        parts.append(rows)
    return parts, volume


def _hole(u, normals, min_points):
    """(axis, centre in the other two axes) of the widest hole (the largest clear share of the
    radius), or None.

    A hole goes through: its wall faces the axis.  A slice of a solid's walls (a box's sides cut
    off its top and bottom by completion's cuts) leaves the middle as empty, but faces away.
    """
    if len(u) < 4 * min_points:
        return None
    best, widest = None, -1.0
    for k in range(3):
        p = u[:, [(k + 1) % 3, (k + 2) % 3]]
        lo, hi = p.min(0), p.max(0)
        centre, half = (lo + hi) / 2.0, np.maximum((hi - lo) / 2.0, complete.MIN_HALF)
        q = (p - centre) / half
        inner = float(np.quantile(np.linalg.norm(q, axis=1), INSIDE))
        if inner < HOLE or inner <= widest:
            continue
        turn = np.floor((np.arctan2(q[:, 1], q[:, 0]) + np.pi) / (2.0 * np.pi) * TURNS).astype(int)
        if np.bincount(np.minimum(turn, TURNS - 1), minlength=TURNS).min() == 0:
            continue
        out = (p - centre) / np.maximum(np.linalg.norm(p - centre, axis=1), 1e-9)[:, None]
        facing = np.einsum("md,md->m", normals[:, [(k + 1) % 3, (k + 2) % 3]], out)
        if np.mean(facing < -FACING) < INWARD:
            continue
        best, widest = (k, centre), inner
    return best
