"""Solidifying: thin plates that outline one part become solid primitives, where that pays.

The fit score sees only surfaces, so a part can be matched face by face: completion and the
board answer cover an armchair's arm with a plate per face and its seat with a dozen
patches.  That fits, but it is not how a person blocks a shape out, it multiplies the parts
(each truth part cut into several predicted ones, which the segmentation scores count
against it) and plates a thousandth of the object thick are awkward to edit.

    from primitive_anything_addon.core.solidify import solidify
    solid, kept = solidify(assembly, points, normals, cost=3e-4)      # model frame

Each try takes the largest plate not yet tried, with the plates whose bounding boxes touch
its own (and those inside their common box: a box's far face), and fits the input points
they own afresh as a cluster (completion's ``fit_cluster``: one primitive per part of its
``volume_split``, so an arm and the seat beside it come out as two).  A refit into plates
only is dropped: boards side by side, a fence's pickets, are the parts, not faces of one.
The whole answer settles a few steps and what the new primitives made useless is pruned;
the change is kept when the count falls and the worth post-processing chooses by falls
(split.py's search, the same measure).  With a mirror plane the group is closed under the
mirror and the new primitives come out exactly symmetric.
"""
from __future__ import annotations

import numpy as np

from .canonical import canonicalize
from .complete import MIN_CLUSTER_POINTS, fit_cluster, settle
from .distance import support
from .fit import Layout, evaluate
from .primitives import Assembly
from .split import improve, pair_cloud
from .symmetry import mirror_partners, reflect, symmetrize

THIN = 0.02  # a plate is thinner than this (model frame: 1.25% of the longest side) ...
FLAT = 0.25  # ... and than this share of its middle extent
NEAR = 0.02  # plates whose bounding boxes come this close are one group
TRIES = 6  # groups tried per answer, the largest plate's first
DEPTH = 2  # levels of cuts of a group's points (an arm beside a seat: one)


def solidify(a, points, normals=None, *, mirror=None, cost=0.0, gap_weight=0.0, max_primitives=64, seed=0,
             tries=None, snap=None):
    """Replace groups of touching plates in ``a`` by solid primitives fitted to their points.

    Arguments as ``split.split``.  -> (Assembly, groups replaced); ``a`` itself when none paid.
    """
    if not plates(a).any():
        return a, 0

    def attempt(a, i, ev):
        return solidify_group(a, i, points, normals, mirror=mirror, cost=cost, seed=seed, ev=ev)

    return improve(a, points, _order, attempt, cost=cost, gap_weight=gap_weight, max_primitives=max_primitives,
                   seed=seed, tries=TRIES if tries is None else tries, snap=snap)


def plates(a: Assembly):
    """(n,) bool: the primitives thin for the object and flat for themselves."""
    s = np.sort(a.scale, axis=1)
    return (2.0 * s[:, 0] < THIN) & (s[:, 0] < FLAT * s[:, 1])


def bounds(a: Assembly):
    """World axis-aligned bounding boxes (lo, up), each (n, 3)."""
    axes = np.eye(3)
    up = np.stack([support(a, e) for e in axes], 1)
    lo = np.stack([support(a, -e) for e in axes], 1)
    return a.translation - lo, a.translation + up


def group_of(a: Assembly, i):
    """Plate ``i``, the plates whose bounding boxes come within ``NEAR`` of its own, and the plates
    inside those plates' common bounding box (a box's far face touches its sides, not the first)."""
    mask, (lo, up) = plates(a), bounds(a)
    near = np.flatnonzero(np.all((lo <= up[i] + NEAR) & (up >= lo[i] - NEAR), axis=1) & mask)
    inside = np.all((lo >= lo[near].min(0) - NEAR) & (up <= up[near].max(0) + NEAR), axis=1) & mask
    return np.union1d(near, np.flatnonzero(inside))


def solidify_group(a, i, points, normals=None, *, mirror=None, cost=0.0, seed=0, ev=None):
    """``a`` with plate ``i``'s group replaced by primitives fitted to the points it owns,
    settled and pruned; None when that does not lower the count.

    ev : ``a``'s evaluation on ``points`` (fit.evaluate) if already at hand
    """
    ev = evaluate(a, Layout.of(a.kinds, seed), points) if ev is None else ev
    group = mine = group_of(a, i)
    across = False
    if mirror is not None:
        partner = mirror_partners(a, mirror)
        if (partner[group] < 0).any():
            return None  # not symmetric after all: leave it
        images = np.unique(partner[group])
        group = np.union1d(group, images)
        across = bool(np.intersect1d(mine, images).size)
        if across:  # on the plane: fitted to both halves as one
            mine = images = group
    own = np.isin(ev.own, mine)
    if own.sum() < 2 * MIN_CLUSTER_POINTS:
        return None
    p, n = pair_cloud(points, normals, own, None if mirror is None else np.isin(ev.own, images), mirror)
    pieces = fit_cluster(p, n, DEPTH, seed=seed, mirror=mirror)
    if mirror is not None:
        pieces = symmetrize(pieces, mirror) if across else Assembly.concatenate([pieces, reflect(pieces, mirror)])
    if plates(pieces).all():
        return None  # boards side by side (a fence's pickets): one wider board would not be their solid
    rest = a.subset(np.setdiff1d(np.arange(len(a)), group))
    out = canonicalize(settle(rest, pieces, points, normals, mirror=mirror, cost=cost, seed=seed))
    return out if len(out) < len(a) else None


def _order(a, ev):
    """Plate indices, the largest (by its two larger extents) first."""
    mask = plates(a)
    s = np.sort(a.scale, axis=1)
    area = s[:, 1] * s[:, 2]
    return [int(k) for k in np.argsort(-area, kind="stable") if mask[k]]
