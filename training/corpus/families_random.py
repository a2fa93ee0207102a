"""Free compositions: stacked, attached and scattered primitives with no template behind them.

They keep the model from learning only the catalogue of objects above, and they can hit
any primitive count exactly, so the sampler also falls back on them when no template
lands in the wanted complexity bucket.  Every builder here returns exactly ``budget``
primitives.

Attachment works on axis-aligned boxes (yaw in quarter turns, cylinders upright or lying)
so that faces meet exactly, as in a person's block-out; the pose step turns the whole
assembly afterwards.
"""
from __future__ import annotations

import math

import numpy as np

from primitive_anything_addon.core.primitives import CUBOID, CYLINDER, ELLIPSOID

from .builders import Parts, family

HALF_PI = math.pi / 2
KIND_P = (0.88, 0.095, 0.025)  # cuboid, cylinder, ellipsoid among free primitives


def random_kind(rng, p=KIND_P):
    return int(rng.choice(3, p=p))


def add_aligned(p: Parts, kind, center, half, lying_axis=None):
    """Add a primitive whose world bounds are exactly centre +- half (world axes).

    A cylinder's axis is z unless ``lying_axis`` is 0 or 1; its cross-section uses the
    other two half-extents.
    """
    hx, hy, hz = half
    if kind == CYLINDER and lying_axis == 0:
        return p.add(kind, center, (hz, hy, hx), (0, HALF_PI, 0))  # Ry(90): local z -> world x
    if kind == CYLINDER and lying_axis == 1:
        return p.add(kind, center, (hx, hz, hy), (HALF_PI, 0, 0))  # Rx(90): local z -> world y
    return p.add(kind, center, half)


class _Boxes:
    """World-aligned bounds of the parts placed so far, for rejecting buried placements."""

    def __init__(self, capacity):
        self.lo = np.zeros((capacity, 3))
        self.hi = np.zeros((capacity, 3))
        self.n = 0

    def add(self, center, half):
        self.lo[self.n] = np.subtract(center, half)
        self.hi[self.n] = np.add(center, half)
        self.n += 1

    def crowded(self, center, half, skip, limit=0.2):
        """Whether a box would share more than ``limit`` of the smaller volume with any part but ``skip``."""
        lo, hi = self.lo[: self.n], self.hi[: self.n]
        clo, chi = np.subtract(center, half), np.add(center, half)
        inter = np.prod(np.clip(np.minimum(chi, hi) - np.maximum(clo, lo), 0, None), axis=1)
        small = np.minimum(np.prod(chi - clo), np.prod(hi - lo, axis=1))
        frac = inter / np.maximum(small, 1e-12)
        frac[skip] = 0.0
        return bool(frac.max(initial=0.0) > limit)


@family("random", (1, 144), weight=2.5)
def random_attached(rng, budget):
    """Grow an assembly by attaching each new part flush to a face of an earlier one.

    Placements that would bury themselves in (or swallow) another part are redrawn: a
    hidden part has a token but no points.
    """
    u = rng.uniform
    p = Parts()
    boxes = _Boxes(budget + 1)
    half = tuple(u(0.2, 1.0, 3))
    add_aligned(p, random_kind(rng), (0, 0, 0), half)
    boxes.add((0.0, 0.0, 0.0), half)
    misses = 0
    while len(p) < budget:
        parent = int(rng.integers(boxes.n))
        pc, ph = (boxes.lo[parent] + boxes.hi[parent]) / 2, (boxes.hi[parent] - boxes.lo[parent]) / 2
        axis = int(rng.integers(3))
        sign = 1.0 if rng.random() < 0.5 else -1.0
        rel = u(0.3, 1.1, 3)
        ch = np.maximum(1e-3, ph * rel)
        ch[axis] = max(1e-3, ph.max() * u(0.2, 1.0))  # scaled from the largest side: no endless shrinking
        overlap = u(0.0, 0.6) * ch[axis] if rng.random() < 0.3 else 0.0
        c = pc.copy()
        c[axis] = pc[axis] + sign * (ph[axis] + ch[axis] - overlap)
        for k in range(3):
            if k != axis and rng.random() < 0.6:  # off-centre on the face, still on it
                slack = max(0.0, ph[k] - ch[k])
                c[k] = pc[k] + u(-slack, slack)
        kind = random_kind(rng)
        if kind == ELLIPSOID:  # an ellipsoid only touches at a point: sink it in a little
            c[axis] -= sign * 0.3 * ch[axis]
        pair = len(p) + 1 < budget and rng.random() < 0.35  # mirror pair across the parent's centre
        mirror_axis = axis if rng.random() < 0.5 else (axis + 1 + int(rng.integers(2))) % 3
        m = c.copy()
        m[mirror_axis] = 2 * pc[mirror_axis] - c[mirror_axis]
        pair = pair and not np.allclose(m, c)
        if misses < 50 and (boxes.crowded(c, ch, parent) or (pair and boxes.crowded(m, ch, parent))):
            misses += 1
            continue
        misses = 0
        lying = axis if (kind == CYLINDER and axis < 2 and rng.random() < 0.6) else None
        start = len(p)
        add_aligned(p, kind, c, tuple(ch), lying)
        boxes.add(c, ch)
        if pair:
            p.mirror_from(start, mirror_axis, pc[mirror_axis])
            boxes.add(m, ch)
    return p


@family("random", (1, 144), weight=1.5)
def random_stack(rng, budget):
    """One or more stacks, each part resting on the one below (top face meets bottom face)."""
    u = rng.uniform
    p = Parts()
    stacks = int(min(budget, rng.integers(1, 3 + budget // 12)))
    counts = [budget // stacks + (1 if i < budget % stacks else 0) for i in range(stacks)]
    cols = max(1, int(math.ceil(math.sqrt(stacks))))
    for s, n in enumerate(counts):  # stacks stand on a grid of 1.8-unit cells
        x0, y0 = 1.8 * (s % cols) + u(-0.2, 0.2), 1.8 * (s // cols) + u(-0.2, 0.2)
        w = u(0.3, 0.8)
        z = 0.0
        for i in range(n):
            kind = random_kind(rng, (0.88, 0.09, 0.03))
            w = min(w * u(0.75, 1.1), 0.9) if i else w
            hx, hy, hz = w * u(0.5, 1.0), w * u(0.5, 1.0), u(0.05, 0.4)
            if kind == CYLINDER:
                hy = hx if rng.random() < 0.7 else hy
            sink = 0.25 * hz if kind == ELLIPSOID else 0.0
            z += hz - sink
            yaw = u(0, math.pi) if rng.random() < 0.4 else 0.0
            p.add(kind, (x0 + u(-0.1, 0.1) * w, y0 + u(-0.1, 0.1) * w, z), (hx, hy, hz), (0, 0, yaw))
            z += hz - sink
    return p


@family("random", (1, 144), weight=1.5)
def random_scatter(rng, budget):
    """Parts scattered on the ground or floating; the model must handle disconnected pieces."""
    u = rng.uniform
    p = Parts()
    floating = rng.random() < 0.35
    area = math.sqrt(budget) * u(0.5, 1.2)
    for _ in range(budget):
        kind = random_kind(rng)
        half = u(0.05, 0.5, 3)
        if kind == CYLINDER and rng.random() < 0.6:
            half[1] = half[0]
        x, y = u(-area, area), u(-area, area)
        if floating:
            e = (u(-math.pi, math.pi), u(-HALF_PI, HALF_PI), u(-math.pi, math.pi)) if rng.random() < 0.5 else (0, 0, u(0, math.pi))
            p.add(kind, (x, y, u(0, area)), half, e)
        else:
            p.add(kind, (x, y, half[2] * (0.85 if kind == ELLIPSOID else 1.0)), half, (0, 0, u(0, math.pi)))
    return p


@family("random", (4, 144), weight=1.0)
def random_blocks(rng, budget):
    """Voxel-style block builds: unit blocks on a grid, every block resting on another or the ground."""
    u = rng.uniform
    p = Parts()
    size = u(0.5, 1.0)
    taken = set()
    frontier = [(0, 0, 0)]
    slab = rng.random() < 0.3  # some builds use half-height blocks
    h = size * (0.5 if slab else 1.0)
    while len(p) < budget and frontier:
        i = int(rng.integers(len(frontier)))
        cell = frontier.pop(i)
        if cell in taken:
            continue
        x, y, z = cell
        if z > 0 and (x, y, z - 1) not in taken:
            continue  # nothing floats
        taken.add(cell)
        kind = CUBOID if rng.random() < 0.95 else CYLINDER
        p.add(kind, (x * size, y * size, z * h + h / 2), (size / 2, size / 2, h / 2))
        for d in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, 1)):
            frontier.append((x + d[0], y + d[1], z + d[2]))
    while len(p) < budget:  # frontier exhausted (cannot happen on an unbounded grid, but be sure)
        p.add(CUBOID, (len(p) * size, 0, h / 2), (size / 2, size / 2, h / 2))
    return p
