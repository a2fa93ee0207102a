"""Two primitives that are one solid: keep one; and a primitive inside another goes.

The searches after decoding move, prune and merge primitives one at a time, or a mirror pair at
a time.  A pair can end up as the same solid twice: a square box across the mirror plane, turned
a little, is paired with its image, and a change of kind then makes both the same round
cylinder (a torus's disc).  Its members cannot be pruned one by one (that would break the
symmetry) nor together (that uncovers the part), so the answer keeps a primitive that adds
nothing, and an artist finds a second object under the first.  Here such a pair becomes one
primitive on the plane; without a plane, the later of two equal primitives goes.  A primitive
that another holds whole (a thin disc sunk in a bottle's body, a block inside a block) adds
nothing to the union either, and goes too (with a plane, with its mirror image).
"""
from __future__ import annotations

import numpy as np

from .distance import volumes
from .primitives import Assembly, exact_bounds, inside_canonical
from .symmetry import mirror_partners, onto_plane

SAME = 0.9  # one solid: each primitive holds this share of the other's volume
PROBES = 1024  # random points in a primitive's volume, to measure that share
NEAR = 0.1  # ... measured only where the two bounding boxes agree within this share of their size
HELD = 0.97  # a primitive another holds this share of is buried in it


def _inside_points(one: Assembly, rng):
    """Random points in a single primitive's volume (rejection from its canonical cube)."""
    q = rng.uniform(-1.0, 1.0, size=(2 * PROBES, 3))
    q = q[inside_canonical(q, one.kinds[0])][:PROBES]
    M = one.matrices()[0]
    return q @ M[:3, :3].T + M[:3, 3]


def same_solid(a: Assembly, b: Assembly, rng) -> bool:
    """Whether single primitives a and b hold SAME of each other's volume."""
    return bool(b.contains(_inside_points(a, rng))[:, 0].mean() >= SAME
                and a.contains(_inside_points(b, rng))[:, 0].mean() >= SAME)


def collapse_duplicates(a: Assembly, plane=None, seed=0):
    """``a`` with every primitive that is the same solid as another removed (with ``plane``, a
    mirror pair that is one solid becomes one primitive centred on the plane), and every one
    that another holds whole (``buried``).

    -> (assembly, primitives removed).  The same assembly object when there is nothing to do.
    """
    n = len(a)
    if n < 2:
        return a, 0
    lo, hi = exact_bounds(a)
    size = (hi - lo).max(1)
    rng = np.random.default_rng([seed, 0xD0B1])
    partner = mirror_partners(a, plane) if plane is not None else None
    # the pairs worth measuring, all at once: one kind, bounding boxes that agree
    near = NEAR * np.maximum(size[:, None], size[None])
    apart = np.maximum(np.abs(lo[:, None] - lo[None]).max(-1), np.abs(hi[:, None] - hi[None]).max(-1))
    close = np.triu((a.kinds[:, None] == a.kinds[None]) & (apart <= near), 1)
    out, gone = a.copy(), set()
    for i, j in np.argwhere(close):  # row by row, as i < j
        if i in gone or j in gone:
            continue
        one, other = a.subset([i]), a.subset([j])
        if not same_solid(one, other, rng):
            continue
        if partner is None or (partner[i] == i and partner[j] == j):
            gone.add(j)
        elif partner[i] == j:
            centred = onto_plane(one, plane)[0]
            if same_solid(centred, one, rng) and same_solid(centred, other, rng):
                out.translation[i], out.rotation[i], out.scale[i] = centred.translation[0], centred.rotation[0], centred.scale[0]
                gone.add(j)
    gone |= buried(out, partner, gone, rng)
    if not gone:
        return a, 0
    return out.subset([k for k in range(n) if k not in gone]), len(gone)


def buried(a: Assembly, partner=None, gone=frozenset(), rng=None):
    """Indices of primitives that another one (not in ``gone``) holds HELD of, smallest first so
    that a holder is never removed after what it holds; with ``partner`` (mirror_partners) a
    primitive goes only with its mirror image, which its holder's image holds in a symmetric
    answer.  -> set of indices."""
    rng = np.random.default_rng(0) if rng is None else rng
    n = len(a)
    alive = np.array([k not in gone for k in range(n)])
    if alive.sum() < 2:
        return set()
    # only where k's bounding box lies (nearly) in j's can j hold HELD of k
    lo, hi = exact_bounds(a)
    slack = NEAR * (hi - lo).max(1, keepdims=True)
    nests = ((lo[:, None] >= lo[None] - slack[:, None]) & (hi[:, None] <= hi[None] + slack[:, None])).all(-1)
    np.fill_diagonal(nests, False)
    share = np.zeros((n, n))
    for k in np.flatnonzero(nests.any(1) & alive):
        cols = np.flatnonzero(nests[k])
        share[k, cols] = a.subset(cols).contains(_inside_points(a.subset([k]), rng)).mean(0)
    out = set()
    for k in np.argsort(volumes(a), kind="stable"):
        holders = alive & (share[k] >= HELD)
        if not alive[k] or not holders.any():
            continue
        j = -1 if partner is None else int(partner[k])
        if j >= 0 and j != k:
            if holders[j] or not alive[j]:
                continue  # held by its own image (on the plane): fusing pairs is not this step's
            out |= {int(k), j}
            alive[[k, j]] = False
        else:
            out.add(int(k))
            alive[k] = False
    return out
