"""Boards: one box per flat panel of a shape built from boards (shelves, cabinets, tables, walls).

    from primitive_anything_addon.core.boards import board_boxes
    seed = board_boxes(points, normals)        # model frame; may be empty

Completion grows boxes over *uncovered* points, so a hollow shape such as a bookshelf is
covered at once by one box over the whole, its shelves hidden inside it where no later round
sees them; and volume cuts cannot find the panels either, since a shell's parts fill the same
bounding box as the whole.  The panels show in the samples instead: the two faces of a board
are parallel planes a board's thickness apart, each a patch of samples whose normals agree.

1. directions: the shape's own box axes (``complete.oriented_box``; a blocked-out model's
   panels mostly follow them), then the directions most of the remaining normals share
   (``frames``: a tilted chair back);
2. per direction: the samples whose normal is within ``ALIGN`` of it, grouped along it into
   planes (runs with no gap above ``PLANE_GAP``, at most ``PLANE_SPREAD`` thick: a curved
   cap chains into a thick run and is no plane), each cut into connected patches;
   Patches that do not fill their footprint are not faces: the legs of a table flush with
   its top's edge, joined by that edge, lie in one plane but make no panel;
3. patches on parallel planes at most ``MAX_THICKNESS`` apart whose footprints overlap are
   paired, nearest first, each patch once: a board spans both planes and both footprints.
   Normal signs are not used (real files' windings are not to be trusted), and nearest
   first keeps two boards facing each other across a narrow gap from becoming one.

The boards only seed an answer: postprocess refines and completes them and lets the result
compete with the others (a solid cube's six faces pair with nothing and give no boards).
"""
from __future__ import annotations

import numpy as np

from .complete import MIN_HALF, PERCENTILE, oriented_box, voxel_clusters
from .primitives import CUBOID, Assembly, matrix_to_euler

ALIGN = 0.95  # |normal . axis| at least this: the sample lies on a face across that axis
PLANE_GAP = 0.004  # model frame: samples of one plane are this close along its axis ...
PLANE_SPREAD = 0.012  # ... and the plane is at most this thick (5-95 percentiles)
MAX_THICKNESS = 0.12  # two faces farther apart than this are not one board
MIN_PATCH = 0.004  # share of the samples a face patch needs ...
MIN_PATCH_POINTS = 12  # ... and at least this many
MIN_OVERLAP = 0.5  # footprints must share this much of the smaller one's area
MIN_FILL = 0.5  # a face's samples must fill this share of its footprint (a board's face is whole)
FILL_CELL_POINTS = 2.0  # ... counted on a grid with this many samples per cell if it were (86% filled)
MAX_BOARDS = 32  # the largest boards kept (a seed: completion and pruning do the rest)
EXTRA_DIRECTIONS = 3  # panel directions looked for besides the box axes ...
DIRECTION_TRIALS = 256  # ... each the best of about this many of the remaining normals


def board_boxes(points, normals, max_boards=MAX_BOARDS) -> Assembly:
    """Boxes for the boards found in surface samples (model frame).  -> Assembly (boxes only)

    points, normals : (m, 3) float (normals of any sign; None gives no boards)
    """
    if normals is None or len(points) < 2 * MIN_PATCH_POINTS:
        return Assembly()
    points = np.asarray(points, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    normals = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    centre, R, _ = oriented_box(points)
    min_points = max(MIN_PATCH_POINTS, int(MIN_PATCH * len(points)))
    boxes = []
    for F in frames(R, normals, min_points):  # the panel normal is each frame's third axis
        u, aligned = (points - centre) @ F, np.abs(normals @ F[:, 2]) >= ALIGN
        patches = [p for rows in _planes(u[:, 2], aligned, min_points) for p in _patches(u[rows], min_points)]
        boxes += [(centre + F @ c, h, n, F) for c, h, n in _pair(patches)]
    if not boxes:
        return Assembly()
    boxes = sorted(boxes, key=lambda b: -b[2])[:max_boards]
    return Assembly(np.full(len(boxes), CUBOID), [b[0] for b in boxes], [matrix_to_euler(b[3]) for b in boxes],
                    [b[1] for b in boxes])


def frames(R, normals, min_points, extra=EXTRA_DIRECTIONS):
    """Proper rotations whose third column is a panel direction: the shape's three box axes,
    then up to ``extra`` directions shared by many of the other samples' normals (a tilted
    chair back, a lean-to), each with the box axis most across it as its first column."""
    out = [R[:, [(k + 1) % 3, (k + 2) % 3, k]] for k in range(3)]  # cyclic: det stays +1
    rest = normals[np.all(np.abs(normals @ R) < ALIGN, axis=1)]
    for _ in range(extra):
        if len(rest) < 2 * min_points:
            break
        trial = rest[:: max(1, len(rest) // DIRECTION_TRIALS)]
        counts = (np.abs(trial @ rest.T) >= ALIGN).sum(1)
        if counts.max() < 2 * min_points:
            break
        d = trial[int(np.argmax(counts))]
        near = rest[np.abs(rest @ d) >= ALIGN]
        d = (near * np.sign(near @ d)[:, None]).mean(0)  # the mean of the agreeing normals, signs aligned
        d /= np.linalg.norm(d)
        e1 = R[:, int(np.argmin(np.abs(R.T @ d)))]
        e1 = e1 - (e1 @ d) * d
        e1 /= np.linalg.norm(e1)
        out.append(np.stack([e1, np.cross(d, e1), d], axis=1))
        rest = rest[np.abs(rest @ d) < ALIGN]
    return out


def _planes(coord, aligned, min_points):
    """Index arrays of the aligned samples grouped into thin planes across one axis."""
    rows = np.flatnonzero(aligned)
    if len(rows) < min_points:
        return []
    rows = rows[np.argsort(coord[rows], kind="stable")]
    c = coord[rows]
    breaks = np.flatnonzero(np.diff(c) > PLANE_GAP) + 1
    out = []
    for run in np.split(rows, breaks):
        if len(run) < min_points:
            continue
        lo, hi = np.percentile(coord[run], [5.0, 95.0])
        if hi - lo <= PLANE_SPREAD:
            out.append(run)
    return out


def _patches(u, min_points):
    """One plane's connected patches, in frame coordinates (the plane across the third axis):
    [(level, footprint lo (2,), hi (2,), count)]."""
    labels = voxel_clusters(u)
    out = []
    for c in range(labels.max() + 1 if len(labels) else 0):
        p = u[labels == c]
        if len(p) < min_points:
            continue
        lo, hi = np.percentile(p[:, :2], [PERCENTILE, 100.0 - PERCENTILE], axis=0)
        if _fill(p[:, :2], lo, hi) >= MIN_FILL:
            out.append((float(np.median(p[:, 2])), lo, hi, len(p)))
    return out


def _fill(p2, lo, hi):
    """Share of the footprint [lo, hi] that the 2D samples occupy, on a grid as fine as
    the samples' count allows (about FILL_CELL_POINTS per cell if they filled it)."""
    span = np.maximum(hi - lo, 1e-9)
    inside = p2[np.all((p2 >= lo) & (p2 <= hi), axis=1)]
    if len(inside) == 0:
        return 0.0
    cells = np.maximum(np.round(span / np.sqrt(np.prod(span) * FILL_CELL_POINTS / len(inside))), 1).astype(int)
    idx = np.minimum(((inside - lo) / span * cells).astype(int), cells - 1)
    return len(np.unique(idx[:, 0] * cells[1] + idx[:, 1])) / float(np.prod(cells))


def _overlap(a, b):
    """Shared footprint area as a share of the smaller footprint."""
    inter = np.prod(np.maximum(np.minimum(a[2], b[2]) - np.maximum(a[1], b[1]), 0.0))
    small = min(np.prod(a[2] - a[1]), np.prod(b[2] - b[1]))
    return inter / small if small > 0 else 0.0


def _pair(patches):
    """Boards from one frame's patches, nearest pairs first (frame coordinates).
    -> [(centre (3,), half (3,), count)]"""
    pairs = []
    for i in range(len(patches)):
        for j in range(i + 1, len(patches)):
            d = abs(patches[i][0] - patches[j][0])
            if 0 < d <= MAX_THICKNESS and _overlap(patches[i], patches[j]) >= MIN_OVERLAP:
                pairs.append((d, i, j))
    used, boards = set(), []
    for d, i, j in sorted(pairs):
        if i in used or j in used:
            continue
        used |= {i, j}
        a, b = patches[i], patches[j]
        lo, hi = np.minimum(a[1], b[1]), np.maximum(a[2], b[2])
        centre, half = np.zeros(3), np.zeros(3)
        centre[2], half[2] = (a[0] + b[0]) / 2.0, max(d / 2.0, MIN_HALF)
        centre[:2], half[:2] = (lo + hi) / 2.0, np.maximum((hi - lo) / 2.0, MIN_HALF)
        boards.append((centre, half, a[3] + b[3]))
    return boards
