"""Kind switching: give a refined primitive another kind when that fits the input better.

Refinement moves, turns and resizes primitives but never changes what they are, and an
undertrained decoder often picks the wrong kind: a round top on a square table.  Coverage
completion then patches the corners the cylinder misses with extra boxes instead of fixing it.

    from primitive_anything_addon.core.kinds import switch_kinds
    better, switched = switch_kinds(assembly, points, normals, mirror=plane)   # model frame

Each primitive (each mirror pair, switched together so the result stays exactly symmetric)
is tried as the other kinds in the same place: a cylinder as its bounding box and as that
box shrunk to the circle's area, a box as the cylinder inscribed along each of its three axes
and slightly grown, and so on.  The trials are screened on ``SCREEN_POINTS`` of the input; the
best one that lowers the score by ``GAIN`` is confirmed on all the points and kept, and after
any switch every primitive takes a few Levenberg-Marquardt steps.
"""
from __future__ import annotations

import numpy as np

from . import progress
from .canonical import canonicalize
from .distance import contains, signed_distance
from .fit import Layout, evaluate, nearest, per_primitive, quadrature, score
from .primitives import CUBOID, CYLINDER, ELLIPSOID, Assembly, matrix_to_euler
from .refine import _unit, optimize, subsample
from .sampling import CONTACT_EPS
from .symmetry import mirror_partners, reflect

SCREEN_POINTS = 1024  # input points the trials are compared on
GAIN = 0.99  # a switch must bring the score below this times the current one
POLISH_STEPS = 4  # LM steps on the whole assembly after switching
# A box that a cylinder should have been is about the cylinder's bounding box; the box with
# the disc's area is sqrt(pi)/2 ~ 0.89 of it.  A cylinder replacing a box is inscribed, or
# grown to reach about as far as the box's edges.
SHRINK_TO_AREA = 0.89
GROW_TO_EDGES = 1.12
# Local axes cycled so that a cylinder's axis (its local z) lies along the box's x or y.
_AXES = (np.eye(3), np.eye(3)[:, [1, 2, 0]], np.eye(3)[:, [2, 0, 1]])


def trials(a: Assembly, i):
    """(kind, rotation matrix, half-extents) for primitive i as each other kind."""
    k0, R, s = int(a.kinds[i]), a.rotations()[i], a.scale[i]
    out = []
    for k in (CUBOID, CYLINDER, ELLIPSOID):
        if k == k0:
            continue
        if k0 == CUBOID and k == CYLINDER:
            for P in _AXES:
                for f in (1.0, GROW_TO_EDGES):
                    out.append((k, R @ P, (P.T @ s) * [f, f, 1.0]))
        elif k0 == CYLINDER and k == CUBOID:
            out += [(k, R, s * [f, f, 1.0]) for f in (1.0, SHRINK_TO_AREA)]
        elif k == ELLIPSOID:  # the ellipsoid inscribed in the old shape, or grown a little past it
            out += [(k, R, s * f) for f in (1.0, 1.1)]
        else:  # from an ellipsoid: the box or cylinder around it, or shrunk towards its volume
            out += [(k, R, s * f) for f in (1.0, 0.85)]
    return out


def switch_kinds(a: Assembly, points, normals=None, *, mirror=None, seed=0):
    """-> (assembly, number of primitives switched).  With ``mirror`` (symmetry.Mirror) the
    result is exactly symmetric when the input is: partners switch together."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(a) == 0 or len(points) == 0:
        return a, 0
    points, normals = subsample(points, normals, seed)
    normals = None if normals is None else _unit(normals)
    screen = points[:SCREEN_POINTS]  # i.i.d. samples (or a random subset): the first ones will do
    partner = mirror_partners(a, mirror) if mirror is not None else np.full(len(a), -1)
    current, judge, switched = None, Swaps(a, screen, seed), 0  # current: the full score, when first needed
    for i in range(len(a)):
        j = int(partner[i])
        if 0 <= j < i:
            continue  # switched with its partner
        cols = [i] if j < 0 or j == i else [i, j]
        best = None
        for kind, R, s in trials(a, i):
            progress.check()
            b = _replaced(a, i, kind, R, s)
            if len(cols) == 2:
                image = reflect(b.subset([i]), mirror)
                b = _replaced(b, j, kind, image.rotations()[0], image.scale[0], image.translation[0])
            trial = judge.score(b, cols)
            if trial < judge.base * GAIN and (best is None or trial < best[0]):
                best = (trial, b)
        if best is None or (mirror is not None and not _still_paired(best[1], mirror, i, j)):
            continue
        current = score(a, points, seed) if current is None else current
        full = score(best[1], points, seed)
        if full < current * GAIN:
            a, current, switched = best[1], full, switched + len(cols)
            judge = Swaps(a, screen, seed)
    if switched:
        keep = (mirror, mirror_partners(a, mirror)) if mirror is not None else None
        a, _ = optimize(a, points, normals, POLISH_STEPS, seed, keep)
    return canonicalize(a), switched


class Swaps:
    """fit.score of ``a`` with a few primitives replaced, from one evaluation of ``a``: only
    the replaced primitives' distances and quadrature points are computed anew (a score
    evaluation costs as much for every primitive as for all of them)."""

    def __init__(self, a: Assembly, points, seed=0):
        self.a, self.points, self.seed = a, points, seed
        self.per = per_primitive(len(a))  # what the pattern of each primitive is drawn with
        # all_samples: exact distance columns and every quadrature point's nearest input point
        self.ev = evaluate(a, Layout.of(a.kinds, seed), points, all_samples=True)
        self.base = self.ev.score

    def score(self, b: Assembly, cols):
        """fit.score(b, points, seed) for b equal to ``a`` except at the indices ``cols``."""
        ev, cols = self.ev, np.asarray(cols)
        rest = np.setdiff1d(np.arange(len(self.a)), cols)
        new, others = b.subset(cols), self.a.subset(rest)
        # input -> union: the new columns are solved only where they may be the nearest
        near = ev.sd[:, rest].min(1) if len(rest) else np.full(len(self.points), np.inf)
        near = np.minimum(near, signed_distance(new, self.points, exact=False, bound=near).min(1))
        forward = np.abs(near).mean()
        # union -> input: the kept primitives' points, outer unless the new ones cover them,
        # and the new primitives' points that nothing covers
        layout = Layout.of(new.kinds, self.seed, budget=self.per * len(cols))
        x, normal, weight = quadrature(new, layout)
        inside = contains(new, x + CONTACT_EPS * normal)
        inside[np.arange(len(x)), layout.owner] = False
        if len(rest):
            inside = np.concatenate([inside, contains(others, x + CONTACT_EPS * normal)], 1)
        fresh = ~inside.any(1)
        covered = ev.cover[:, rest].any(1) | contains(new, ev.x + CONTACT_EPS * ev.normal).any(1)
        outer = ~np.isin(ev.owner, cols) & ~covered
        w = np.concatenate([ev.weight[outer], weight[fresh]])
        d = np.concatenate([ev.nn_dist[outer], nearest(x[fresh], self.points, exact=False)[1]])
        return forward + (float((w * d).sum() / w.sum()) if w.sum() > 0 else 0.0)


def _replaced(a, i, kind, R, s, t=None):
    b = a.copy()
    b.kinds[i], b.rotation[i], b.scale[i] = kind, matrix_to_euler(R), s
    if t is not None:
        b.translation[i] = t
    return b


def _still_paired(b, mirror, i, j):
    """Partners stay partners (a primitive on the plane stays its own mirror image)."""
    if j < 0:
        return True
    p = mirror_partners(b, mirror)
    return p[i] == j and p[j] == i
