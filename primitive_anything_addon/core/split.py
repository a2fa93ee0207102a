"""Splitting: a primitive that spans two parts becomes one primitive per part, where that pays.

Refinement moves, prunes and merges primitives, and completion adds them only where the
input is bare (or rebuilds a primitive that overhangs it), so one primitive covering two
parts (a seat and its front legs in one box, both arms of an L) stays one primitive however
badly it fits.

    from primitive_anything_addon.core.split import split
    finer, kept = split(assembly, points, normals, cost=3e-4)      # model frame

Each try takes the primitive that adds most to the score (its own points' distances and
its outer surface's), cuts the input points it owns with completion's ``volume_split``
(where the parts' boxes take clearly less volume than the whole's), fits one primitive per
piece, settles the whole assembly a few steps and prunes what the pieces made useless.
The split is kept when it lowers score + ``cost`` * count + ``gap_weight`` * fit.farthest
(the same worth post-processing chooses its answer by).  With a mirror plane a pair is
split together and the pieces come in mirror pairs.
"""
from __future__ import annotations

import numpy as np

from .canonical import canonicalize
from .complete import MIN_CLUSTER_POINTS, fit_cluster, settle
from .fit import Layout, evaluate, farthest
from .price import total
from .primitives import Assembly
from .symmetry import mirror_partners, reflect, symmetrize

TRIES = 8  # splits tried per answer, worst primitive first (4: about half the gain)
DEPTH = 2  # levels of cuts of one primitive's points (a seat over four legs needs two)
MIN_GAIN = 1e-3  # a split must lower the worth by this fraction


def split(a, points, normals=None, *, mirror=None, cost=0.0, gap_weight=0.0, max_primitives=64, seed=0,
          tries=None, snap=None):
    """Split primitives of ``a`` that span several parts of the input.

    points, normals : the input's outer-surface samples (model frame; subsample them first:
        the search needs shape, not density)
    mirror : symmetry.Mirror or None; ``a`` must then be exactly symmetric about it and stays so
    cost, gap_weight : the worth minimized, score + cost * count + gap_weight * farthest
    tries : splits tried at most (default ``TRIES``)
    snap : None or a function applied to every candidate before it is judged (the answer
        post-processing keeps is snapped, so its rivals must be too)
    returns (Assembly, number of splits kept); ``a`` itself when none paid
    """
    def attempt(a, i, ev):
        return split_one(a, i, points, normals, mirror=mirror, cost=cost, seed=seed, ev=ev)

    return improve(a, points, _order, attempt, cost=cost, gap_weight=gap_weight, max_primitives=max_primitives,
                   seed=seed, tries=TRIES if tries is None else tries, snap=snap)


def improve(a, points, order, attempt, *, cost=0.0, gap_weight=0.0, max_primitives=64, seed=0, tries=TRIES,
            snap=None):
    """Greedy local search shared by splitting and solidifying (solidify.py).

    order(a, ev) -> primitive indices, the most promising first; attempt(a, i, ev) -> a
    candidate answer changed around primitive i, or None.  A candidate is kept when it lowers
    the worth by ``MIN_GAIN``; a primitive whose attempt failed is not tried again until
    something is kept.  -> (Assembly, changes kept)
    """
    if len(a) == 0 or len(points) == 0:
        return a, 0
    finish = snap or (lambda x: x)
    ev = _evaluate(a, points, seed)  # one evaluation per state: the worth, the order, the owners
    best = _worth(a, ev, cost, gap_weight)
    ranked, kept, failed = order(a, ev), 0, set()
    for _ in range(tries):
        i = next((int(k) for k in ranked if not _key(a, int(k)) & failed), None)
        if i is None:
            break
        cand = attempt(a, i, ev)
        if cand is not None and len(cand) <= max_primitives:
            cand = finish(cand)
            cev = _evaluate(cand, points, seed)
            w = _worth(cand, cev, cost, gap_weight)
            if w < best * (1.0 - MIN_GAIN):
                a, ev, best, kept, failed = cand, cev, w, kept + 1, set()
                ranked = order(a, ev)
                continue
        failed |= _key(a, i)
    return a, kept


def split_one(a, i, points, normals=None, *, mirror=None, cost=0.0, seed=0, ev=None):
    """``a`` with primitive ``i`` (and its mirror partner) replaced by one primitive per piece of
    the points it owns, settled and pruned; None when those points do not split.

    ev : ``a``'s evaluation on ``points`` (fit.evaluate) if already at hand
    """
    ev = _evaluate(a, points, seed) if ev is None else ev
    j = -1 if mirror is None else int(mirror_partners(a, mirror)[i])
    if mirror is not None and j < 0:
        return None  # not symmetric after all: leave it
    own = ev.own == i
    p, n = pair_cloud(points, normals, own, None if mirror is None else (ev.own == j if j != i else own), mirror)
    if len(p) < 2 * MIN_CLUSTER_POINTS:
        return None
    pieces = fit_cluster(p, n, DEPTH, seed=seed, min_parts=2, mirror=mirror)  # most tries end here, nothing fitted
    if len(pieces) == 0:
        return None
    if mirror is not None:
        pieces = symmetrize(pieces, mirror) if j == i else Assembly.concatenate([pieces, reflect(pieces, mirror)])
    rest = a.subset(np.setdiff1d(np.arange(len(a)), [i, j]))
    return canonicalize(settle(rest, pieces, points, normals, mirror=mirror, cost=cost, seed=seed))


def pair_cloud(points, normals, own, image=None, mirror=None):
    """The points (and normals) selected by ``own``, with those selected by ``image`` reflected
    through ``mirror`` beside them: both sides' points on one side, so pieces fitted to them fit
    the pair (image = own: the symmetric cloud of a part on the plane).  -> (p, n)"""
    p, n = points[own], None if normals is None else normals[own]
    if mirror is None or image is None:
        return p, n
    p = np.concatenate([p, mirror.reflect(points[image])])
    if n is not None:
        m = normals[image]
        n = np.concatenate([n, m - 2.0 * (m @ mirror.normal)[:, None] * mirror.normal])
    return p, n


def _order(a, ev):
    """Primitive indices, the one adding most to the score (its points' distances and its outer
    surface's) first."""
    m = len(ev.own)
    forward = np.bincount(ev.own, weights=np.abs(ev.sd[np.arange(m), ev.own]), minlength=len(a)) / m
    w = ev.weight * ev.outer
    backward = np.bincount(ev.owner, weights=w * ev.nn_dist, minlength=len(a)) / max(w.sum(), 1e-300)
    return np.argsort(-(forward + backward), kind="stable")


def _key(a, i):
    """A primitive's identity across tries (its rounded parameters): indices change as splits land."""
    return {tuple(np.round(np.concatenate([[a.kinds[i]], a.translation[i], a.scale[i]]), 6))}


def _evaluate(a, points, seed):
    return evaluate(a, Layout.of(a.kinds, seed), points)


def _worth(a, ev, cost, gap_weight):
    return ev.score + total(cost, len(a)) + gap_weight * farthest(ev)
