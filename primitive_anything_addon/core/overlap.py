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

Two pieces of one thin bar, end to end, become one as well (``join_pieces``): a 1 mm rod that
the decoder laid out as 16 collinear boxes.  Refinement merges such pairs too, but five per call
and none with a plane, so a chain of them outlasts it; and rows.py counts the pieces as a row,
so the choice prices them as structure.  Pieces side by side (pickets, keys, stacked drawers)
are structure, and stay: only pieces longest along the line between them join, and only thin
ones.  Wider pieces end to end (a train's wagons, a tower's tiers) are parts: joining them cost
the tuning objects RI and fit.
"""
from __future__ import annotations

import numpy as np

from .distance import volumes
from .primitives import CYLINDER, ELLIPSOID, Assembly, exact_bounds, inside_canonical
from .refine import MERGE_GAP, aligned, frame_extents, spanning
from .symmetry import mirror_partners, onto_plane, reflect

SAME = 0.9  # one solid: each primitive holds this share of the other's volume
PROBES = 1024  # random points in a primitive's volume, to measure that share
NEAR = 0.1  # ... measured only where the two bounding boxes agree within this share of their size
HELD = 0.97  # a primitive another holds this share of is buried in it
THIN = 0.04  # model frame: pieces of a bar are at most this wide (1/40 of the object: a rod, a cable, a rail);
# wider ones end to end are parts (a train's wagons, a tower's tiers), which the decoder gets right
ELONGATED = 1.5  # ... each this many times longer along the line between them than across
# ... and alike across it: widths and centres within ACROSS[0] of the wider plus ACROSS[1] (model frame:
# refinement's noise, about the whole width of a 1 mm rod a metre long)
ACROSS = (0.1, 0.003)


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


def join_pieces(a: Assembly, plane=None):
    """``a`` with every two pieces of a thin bar, end to end, replaced by one bar: pieces of one
    kind (boxes, or cylinders along their axis), aligned (``refine.aligned``) and meeting within
    refinement's ``MERGE_GAP``, at most ``THIN`` wide, each at least ``ELONGATED`` times longer
    along the line between their centres than across it, and alike across it (``ACROSS``); the
    closest first and chains in turn, until none is left.  With ``plane`` (``a`` symmetric
    about it) a pair joins with its mirror image's pair, or centred on the plane when it is its
    own image.

    -> (assembly, joins made).  The same assembly object when there is nothing to do.
    """
    out, joins = a, 0
    while len(out) >= 2:
        pair = _joinable(out, plane)
        if pair is None:
            break
        out, made = pair
        joins += made
    return out, joins


def _bar(a: Assembly, i, j, R=None, host=True):
    """The one bar that pieces i and j of ``a`` make, in the longer one's frame, or None.
    R: ``a``'s rotations if at hand; host: whether i may hand the frame to j when j is the
    longer (once)."""
    R = a.rotations() if R is None else R
    if a.kinds[i] != a.kinds[j] or a.kinds[i] == ELLIPSOID or not aligned(R[i], R[j], a.kinds[i]):
        return None
    axes, (lo_i, up_i), (lo_j, up_j) = frame_extents(a, i, j)
    k = int(np.argmax(np.abs(axes @ (a.translation[j] - a.translation[i]))))  # the line between them
    if a.kinds[i] == CYLINDER and k != 2:
        return None  # cylinders side by side, or end to end across their axis, are no cylinder
    if max(lo_i[k], lo_j[k]) - min(up_i[k], up_j[k]) > MERGE_GAP:
        return None
    length_i, length_j = up_i[k] - lo_i[k], up_j[k] - lo_j[k]
    if length_j > length_i and host:
        return _bar(a, j, i, R, host=False)
    wi, wj = np.delete(up_i - lo_i, k), np.delete(up_j - lo_j, k)
    if max(wi.max(), wj.max()) > THIN or min(length_i / wi.max(), length_j / wj.max()) < ELONGATED:
        return None  # parts, side by side, or not bars
    ci, cj = np.delete(up_i + lo_i, k) / 2, np.delete(up_j + lo_j, k) / 2
    slack = ACROSS[0] * np.maximum(wi, wj) + ACROSS[1]
    if np.any(np.abs(wi - wj) > slack) or np.any(np.abs(ci - cj) > slack):
        return None  # one bar does not go on as the other
    # Across, the bar is the pieces' average by length: a bounding box of two long thin
    # pieces turned a milliradian apart is wider than either.
    share = length_j / (length_i + length_j)
    lo, up = np.empty(3), np.empty(3)
    lo[k], up[k] = min(lo_i[k], lo_j[k]), max(up_i[k], up_j[k])
    centre, width = (1 - share) * ci + share * cj, (1 - share) * wi + share * wj
    rest = [m for m in range(3) if m != k]
    lo[rest], up[rest] = centre - width / 2, centre + width / 2
    return spanning(a, i, axes, lo, up)


def _joinable(a: Assembly, plane):
    """The first of ``a``'s pairs that joins, made: -> (assembly, joins) or None."""
    partner, R = None, a.rotations()
    for i, j in _pairs_by_distance(a):
        bar = _bar(a, i, j, R)
        if bar is None:
            continue
        if plane is None:
            return _replaced(a, [i, j], bar), 1
        partner = mirror_partners(a, plane) if partner is None else partner
        pi, pj = int(partner[i]), int(partner[j])
        if pi < 0 or pj < 0:
            continue
        if {pi, pj} == {i, j}:  # the pair is its own image: one bar on the plane, exactly
            return _replaced(a, [i, j], onto_plane(bar, plane)[0]), 1
        if len({i, j, pi, pj}) == 3:  # a piece on the plane meets one and its image: all three join
            image = ({pi, pj} - {i, j}).pop()
            whole = _bar(Assembly.concatenate([bar, a.subset([image])]), 0, 1)
            if whole is None:
                continue
            return _replaced(a, [i, j, image], onto_plane(whole, plane)[0]), 2
        return _replaced(a, [i, j, pi, pj], Assembly.concatenate([bar, reflect(bar, plane)])), 2
    return None


def _pairs_by_distance(a: Assembly):
    """Pairs (i < j) whose bounding boxes lie within ``MERGE_GAP``, the closest centres first."""
    lo, hi = exact_bounds(a)
    apart = np.maximum(lo[:, None] - hi[None], lo[None] - hi[:, None]).max(-1)
    i, j = np.nonzero(np.triu(apart <= MERGE_GAP, 1))
    d = np.linalg.norm(a.translation[i] - a.translation[j], axis=1)
    order = np.argsort(d, kind="stable")
    return zip(i[order].tolist(), j[order].tolist())


def _replaced(a: Assembly, drop, new: Assembly) -> Assembly:
    return Assembly.concatenate([a.subset([k for k in range(len(a)) if k not in drop]), new])
