"""Fusion: one primitive where an answer has two pieces of one part.

    from primitive_anything_addon.core.fuse import fuse
    a, fused = fuse(a, points, normals, mirror=plane, cost=cost)     # model frame

Refinement merges only near-duplicates of one kind that abut (refine.merge_candidates), and
not at all in a mirror-symmetric answer, so completion's patches stay separate pieces: a
chair's back post as a box with a small cylinder under it, a rear leg and its post on
either side of the seat.  Here any two primitives may become their common bounding
primitive (in either one's frame and kind) when that adds little volume outside the
union as it is (``WASTE``, measured on interior samples, so a gap filled by a third part,
the seat, does not count against it).  With a mirror plane, mirror pairs fuse with their
images, so the answer stays exactly symmetric.  A fusion is kept when the score rises by
at most ``cost`` per primitive saved, the measure pruning uses.
"""
from __future__ import annotations

import numpy as np

from .canonical import canonicalize
from .distance import contains, volumes
from .fit import Layout, evaluate
from .primitives import Assembly, inside_canonical
from .refine import POLISH_ITERATIONS, best_replacement, frame_extents, optimize, spanning
from .symmetry import mirror_partners, onto_plane, reflect

WASTE = 0.15  # fused volume outside the union, at most this share of the two parts' volume
BOUND = 3.0  # a fused primitive larger than this times the two parts is not considered
SAMPLES = 512  # interior samples of a fused primitive (the waste estimate)
CANDIDATES = 6  # tried per round, least wasteful first
ROUNDS = 6


def fuse(a: Assembly, points, normals=None, *, mirror=None, cost=0.0, seed=0, rounds=ROUNDS):
    """Fuse pairs of primitives while each fusion pays for itself; -> (assembly, fusions).

    points : (m, 3) the input's outer-surface samples (callers pass at most refine.MAX_POINTS)
    mirror : symmetry.Mirror or None; ``a`` is then exactly symmetric and stays so
    cost : score increase one primitive fewer is worth
    """
    points = np.asarray(points, dtype=np.float64)
    if len(a) < 2 or len(points) == 0:
        return a, 0
    current = evaluate(a, Layout.of(a.kinds, seed), points).score
    fusions = 0
    for _ in range(rounds):
        options = [(drop, new) for _, drop, new in candidates(a, mirror, seed)[:CANDIDATES]]
        best = best_replacement(a, options, points, seed, lambda saved: current + cost * saved)
        if best is None:
            break
        (current, a), fusions = best, fusions + 1
    if fusions:
        keep = None if mirror is None else (mirror, mirror_partners(a, mirror))
        a, _ = optimize(a, points, normals, POLISH_ITERATIONS, seed, keep)
    return canonicalize(a), fusions


def candidates(a: Assembly, mirror=None, seed=0):
    """-> list of (waste ratio, indices replaced, Assembly replacing them), least waste first."""
    rng = np.random.default_rng(seed)
    vol = volumes(a)
    partner = mirror_partners(a, mirror) if mirror is not None else None
    out = []
    for i in range(len(a)):
        for j in range(i + 1, len(a)):
            drop = _replaced(partner, i, j)
            if drop is None:
                continue
            hosts = (i, j) if a.kinds[i] != a.kinds[j] else (i if vol[i] >= vol[j] else j,)
            parts = vol[i] + vol[j]
            for merged in [m for h in hosts for m in bounding(a, h, j if h == i else i)]:
                size = volumes(merged)[0]
                if size > BOUND * parts:
                    continue
                if partner is not None:
                    if len(drop) == 2:  # across the plane or on it: the fused part is its own image
                        merged = onto_plane(merged, mirror)[0]
                    else:
                        merged = Assembly.concatenate([merged, reflect(merged, mirror)])
                waste = size * outside_share(merged.subset([0]), a, rng) / parts
                if waste <= WASTE:
                    out.append((waste, drop, merged))
    out.sort(key=lambda c: c[0])
    return out


def _replaced(partner, i, j):
    """The primitives fusing i with j replaces: i and j, with a mirror their images too;
    None where the pair is not one symmetric unit (or is the image of a pair already seen)."""
    if partner is None:
        return [i, j]
    pi, pj = partner[i], partner[j]
    if pi < 0 or pj < 0:
        return None
    if (pi == i and pj == j) or pi == j:
        return [i, j]
    if pi in (i, j) or pj in (i, j) or pi == pj or min(pi, pj) < i:
        return None
    return [i, j, int(pi), int(pj)]


def bounding(a: Assembly, host, other):
    """Primitives of ``host``'s kind and frame replacing both (one-primitive Assemblies):
    the one bounding both, and ``host`` only stretched along the axis that bounding stretches
    most (a post grown down over the stub under it keeps its own section)."""
    axes, (lo_h, up_h), (lo_o, up_o) = frame_extents(a, host, other)
    lo, up = np.minimum(lo_h, lo_o), np.maximum(up_h, up_o)
    k = int(np.argmax((up - lo) - (up_h - lo_h)))
    lo_k, up_k = lo_h.copy(), up_h.copy()
    lo_k[k], up_k[k] = lo[k], up[k]
    bounds = [(lo, up)] if np.allclose(lo_k, lo) and np.allclose(up_k, up) else [(lo, up), (lo_k, up_k)]
    return [spanning(a, host, axes, l, u) for l, u in bounds]


def outside_share(one: Assembly, a: Assembly, rng, samples=SAMPLES):
    """Share of the primitive ``one``'s volume outside every primitive of ``a`` (Monte Carlo)."""
    q = rng.uniform(-1.0, 1.0, size=(samples, 3))
    q = q[inside_canonical(q, one.kinds[0])]
    x = one.translation[0] + (q * one.scale[0]) @ one.rotations()[0].T
    return float((~contains(a, x).any(1)).mean()) if len(x) else 0.0
