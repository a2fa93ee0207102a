"""Coverage completion: add primitives where no primitive is near the input.

An undertrained decoder often misses whole parts, and refinement only moves and prunes
what is there, so a region of the input can stay bare.  Completion fills it:

    from primitive_anything_addon.core.complete import complete
    fuller, info = complete(assembly, points, normals)                # model frame
    fuller, info = complete(assembly, points, normals, mirror=plane)  # stays exactly symmetric

First up to ``REPLACE`` times the worst primitive (its surface on average farther than ``gap``
from the input, the largest share of the union -> input score: a decoded box spanning a
whole U shape or a table's legs) is removed and its points are completed afresh (before the
rounds: filling the gaps around such a box leaves fragments that outlive it).  Then each
round:

1. uncovered points: farther than ``GAP`` outside the union (exact distances, distance.py);
2. clusters: their voxels (``VOXEL``), 26-connected.  With a mirror the uncovered points
   and their reflections are clustered together and only the clusters on the plane's
   positive side or across it are kept (the others are their mirror images);
3. each cluster with at least ``MIN_CLUSTER`` of the points (or ``MIN_FAR_POINTS`` when it
   reaches ``FAR_GAP`` from the union: a thin leg) is cut into parts where that
   saves bounding-box volume (``volume_split``: a table's top and legs, an L's arms; a ring
   round its hole, rings.py), and
   each part gets a primitive fitted to it alone: a small oriented box (principal axes,
   then turned to shrink it), then the best of box, cylinder and ellipsoid after a few
   Levenberg-Marquardt steps (a box unless another kind scores clearly better);
4. the new primitives (with a mirror: with their mirror images) are added, every primitive
   takes a few LM steps, and primitives (mirror groups) that do not pay for themselves
   are pruned.

Rounds stop at ``ROUNDS``, at ``max_primitives`` or when nothing is left uncovered.  Then
up to ``REPLACE_AFTER`` primitives reaching ``OVERHANG`` beyond the input (a box over two
legs and the air between them) are replaced likewise.  A replacement or round is kept only
if it lowers score + ``cost`` * count + ``GAP_WEIGHT`` * fit.farthest (the Hausdorff
estimate: a missed leg barely moves the mean).
Started from an empty assembly, completion builds an abstraction from the points alone
(postprocess.py lets that compete with the decoded one).
"""
from __future__ import annotations

import numpy as np

from . import rings
from .canonical import canonicalize
from .distance import signed_distance
from .fit import Layout, drop, evaluate, group_removals, largest_gap, score, score_and_gap
from .price import change
from .primitives import CUBOID, CYLINDER, ELLIPSOID, Assembly, matrix_to_euler
from .refine import GAP_GUARD, PRIMITIVE_COST, TOLERANCE, _unit, optimize, prune_primitives, subsample
from .symmetry import mirror_partners, symmetrize

GAP = 0.03  # model frame (longest side 1.6): an input point farther than this outside is uncovered
VOXEL = 0.05  # cluster grid; 26-connected voxels are one cluster
MIN_CLUSTER = 0.008  # fraction of the input points a cluster needs ...
MIN_CLUSTER_POINTS = 12  # ... and at least this many
ROUNDS = 4  # add-and-settle rounds at most
MAX_PRIMITIVES = 64  # the result's size limit (the pipeline passes its own)
FIT_STEPS = 6  # LM steps fitting one candidate to its cluster
SETTLE_STEPS = 4  # LM steps on the whole assembly after adding
PERCENTILE = 2.0  # extents from these percentiles of the projected cluster (outliers)
MIN_HALF = 0.01  # half-thickness floor of a new primitive (a cluster seen from one side is flat)
KIND_GAIN = 0.9  # a cylinder or ellipsoid replaces the box if it scores below this times the box
SPLIT_DEPTH = 3  # levels of cuts of a cluster (a table: top | legs, then pairs, then single legs)
SPLIT_VOLUME = 0.6  # cut when the two sides' boxes take at most this share of the whole's volume
RINGS = True  # a cluster with a hole through it is cut round the hole (rings.py) ...
RING_VOLUME = 0.8  # ... when the sectors' boxes take at most this share of its box's volume
SPLIT_POINTS = 1024  # a cluster is split on at most this many of its points
MIN_GAIN = 1e-3  # a round must lower the score by this fraction
FIT_POINTS = 256  # a cluster is fitted on at most this many of its points (drawn with ``seed``)
ORIENT_TURNS = 9  # angles tried per axis when shrinking the oriented box
# Worst-primitive replacements tried before and after the rounds.  Three rather than one: the
# decoded start decides which local minimum completion ends in (one replacement left a
# fandisk's coarser decoded answer at 20 boxes, CD 0.049; three bring it to 25, 0.036).  On the
# 160 tuning objects CD -0.0004 and IoU +0.006, on the 200 test objects SC +0.012, all beyond
# noise, for 12-30% more post-processing time (docs/experiments.md).
REPLACE = 3
MIN_FAR_POINTS = 5  # a cluster this far from the union ...
FAR_GAP = 0.06  # ... (model frame) is completed below MIN_CLUSTER
GAP_WEIGHT = 0.05  # replacements and rounds are judged on score + cost * count + this * fit.farthest
OVERHANG = 0.07  # a primitive whose outer surface reaches this far from 4096 input points is replaced ...
REPLACE_AFTER = 3  # ... after the rounds
MAX_POINTS = 4096  # larger inputs are subsampled (with ``seed``): the search needs shape, not density


def complete(assembly: Assembly, points, normals=None, *, mirror=None, max_primitives=MAX_PRIMITIVES,
             rounds=ROUNDS, replace=REPLACE, gap=GAP, tolerance=TOLERANCE, cost=PRIMITIVE_COST, seed=0):
    """Add primitives for the parts of the input that the assembly leaves uncovered.

    assembly : Assembly in the model frame (refined; may be empty)
    points : (m, 3) float, the input's outer-surface samples;  normals : (m, 3) or None
    mirror : symmetry.Mirror or None; the assembly must then be exactly symmetric about it
        and stays so (new primitives come with their mirror images)
    max_primitives : int, primitives are added only while the result stays within this many
    rounds, replace : int, add-and-settle rounds and worst-primitive replacements at most
    gap : float, distance outside the union beyond which a point counts as uncovered
    tolerance : float, score increase allowed for pruning after each round
    cost : float, what one primitive is worth in score: rounds and replacements are kept
        when they lower score + cost * count, and pruning removes what is worth less; or a
        price.Price (more parts than its cap cost more each)
    seed : int, the subsampling of large inputs and clusters, and the quadrature
    returns (Assembly, info) with info = {"rounds": rounds and replacements kept, "added":
    primitives added net (pruning may make it negative), "score": (before, after)}; the
    assembly is canonical, and unchanged when nothing lowered the score
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    a = canonicalize(assembly)
    start = score(a, points, seed) if len(points) else float("nan")
    info = {"rounds": 0, "added": 0, "score": (start, start)}
    if len(points) == 0:
        return a, info
    full = points
    points, normals = subsample(points, normals, seed, MAX_POINTS)
    normals = None if normals is None else _unit(normals)
    best = _worth(a, points, seed)
    settings = dict(mirror=mirror, tolerance=tolerance, cost=cost, seed=seed)
    # Replacements first: filling the gaps around a primitive that spans several parts
    # (a box over a table's legs) leaves fragments that outlive its replacement.
    a, best = _replace(a, best, points, normals, replace, info, max_primitives=max_primitives, gap=gap, **settings)
    for _ in range(rounds):
        new = propose(a, points, normals, mirror=mirror, room=max_primitives - len(a), gap=gap, seed=seed)
        if len(new) == 0:
            break
        cand = settle(a, new, points, normals, **settings)
        s = _worth(cand, points, seed)
        if not s + change(cost, len(cand), len(a)) < best * (1.0 - MIN_GAIN):
            break
        a, best = cand, s
        info["rounds"] += 1
    # The rounds can leave one box over two legs and the air between them (from nothing
    # there was nothing to replace before): those overhangs are rebuilt once more.
    a, best = _replace(a, best, points, normals, REPLACE_AFTER, info, max_primitives=max_primitives, gap=gap,
                       overhang_only=True, **settings)
    info["added"] = len(a) - len(assembly)
    if info["rounds"]:
        info["score"] = (start, score(a, full, seed))
    return a, info


def _replace(a, best, points, normals, tries, info, *, max_primitives, gap, cost, seed, overhang_only=False,
             **settings):
    """Up to ``tries`` worst-primitive replacements, each kept when it lowers the worth.  -> (a, best)"""
    skip = 0  # after a failed replacement the next worst primitive is tried
    for _ in range(tries):
        cand = replace_worst(a, points, normals, skip, max_primitives=max_primitives, gap=gap, cost=cost, seed=seed,
                             overhang_only=overhang_only, **settings)
        if cand is None:
            break
        s = _worth(cand, points, seed)
        if s + change(cost, len(cand), len(a)) < best * (1.0 - MIN_GAIN):
            a, best, skip = cand, s, 0
            info["rounds"] += 1
        else:
            skip += 1
    return a, best


def replace_worst(a: Assembly, points, normals=None, skip=0, *, mirror=None, max_primitives=MAX_PRIMITIVES,
                  gap=GAP, tolerance=TOLERANCE, cost=PRIMITIVE_COST, seed=0, overhang_only=False):
    """``a`` with its worst primitive (with a mirror: its mirror group) rebuilt by completion,
    or None when there is no such primitive or nothing to rebuild.

    Worst: of the primitives whose outer surface lies on average farther than ``gap``
    from the input (with ``overhang_only``: reaches farther than ``OVERHANG`` from it), the one adding most to the union -> input side of the score, ``skip``
    of them passed over.
    """
    if len(a) == 0:
        return None
    total, mean, reach = surface_excess(a, points, seed)
    # a perfect fit's surface is up to the sample spacing from the samples: sparser inputs
    # need a larger limit (the spacing goes as 1 / sqrt(count))
    limit = OVERHANG * max(1.0, np.sqrt(MAX_POINTS / len(points)))
    bad = np.flatnonzero(reach > limit if overhang_only else mean > gap)
    if len(bad) <= skip:
        return None
    i = int(bad[np.argsort(-total[bad], kind="stable")][skip])
    j = -1 if mirror is None else int(mirror_partners(a, mirror)[i])
    rest = a.subset(np.setdiff1d(np.arange(len(a)), [i, j]))
    new = propose(rest, points, normals, mirror=mirror, room=max_primitives - len(rest), gap=gap, seed=seed)
    if len(new) == 0:
        return None
    return settle(rest, new, points, normals, mirror=mirror, tolerance=tolerance, cost=cost, seed=seed)


def surface_excess(a: Assembly, points, seed=0):
    """Per primitive: its outer surface's area-weighted distance to the input, summed (its share
    of the union -> input score, unnormalized), averaged, and the largest.  -> (n,), (n,), (n,)"""
    ev = evaluate(a, Layout.of(a.kinds, seed), points)
    w = ev.weight * ev.outer
    total = np.bincount(ev.owner, weights=w * ev.nn_dist, minlength=len(a))
    area = np.bincount(ev.owner, weights=w, minlength=len(a))
    reach = np.zeros(len(a))
    np.maximum.at(reach, ev.owner, ev.nn_dist * ev.outer)
    return total, total / np.maximum(area, 1e-300), reach


# ----------------------------------------------------------------------------- proposals
def uncovered(assembly: Assembly, points, gap=GAP):
    """(m,) bool: points farther than ``gap`` outside every primitive."""
    return outside_distance(assembly, points) > gap


def outside_distance(assembly: Assembly, points):
    """(m,) each point's signed distance to the union (inf without primitives)."""
    if len(assembly) == 0:
        return np.full(len(points), np.inf)
    return signed_distance(assembly, points, exact=False).min(1)  # row minima are exact


def voxel_clusters(points, voxel=VOXEL):
    """Connected components of the occupied voxels (26-neighbourhood).  -> labels (m,) int, 0..k-1."""
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    cell = np.floor(np.asarray(points) / voxel).astype(np.int64)
    cell -= cell.min(0) - 1  # >= 1, so neighbours at -1 stay >= 0
    span = cell.max(0) + 2
    code = (cell[:, 0] * span[1] + cell[:, 1]) * span[2] + cell[:, 2]
    keys, inverse = np.unique(code, return_inverse=True)  # keys sorted
    inverse = inverse.reshape(-1)
    a, b = [], []
    for dx, dy, dz in _HALF_NEIGHBOURS:
        nb = keys + (dx * span[1] + dy) * span[2] + dz
        pos = np.minimum(np.searchsorted(keys, nb), len(keys) - 1)
        hit = keys[pos] == nb
        a.append(np.flatnonzero(hit)), b.append(pos[hit])
    a, b = np.concatenate(a), np.concatenate(b)
    label = np.arange(len(keys))
    while True:  # min-label propagation with pointer jumping
        new = label.copy()
        np.minimum.at(new, a, label[b])
        np.minimum.at(new, b, label[a])
        new = new[new]
        if np.array_equal(new, label):
            break
        label = new
    return np.unique(label, return_inverse=True)[1].reshape(-1)[inverse]


_HALF_NEIGHBOURS = [(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)
                    if (dx, dy, dz) > (0, 0, 0)]  # 13 offsets: each neighbour pair once


def propose(assembly: Assembly, points, normals=None, *, mirror=None, room=MAX_PRIMITIVES, gap=GAP, seed=0):
    """New primitives for the uncovered clusters, largest first, at most ``room`` of them.

    With a mirror the proposal is exactly symmetric on its own (pairs and self-symmetric
    primitives).  -> Assembly
    """
    dist = outside_distance(assembly, points)
    far = dist > gap
    min_size = max(MIN_CLUSTER_POINTS, MIN_CLUSTER * len(points))
    if room <= 0 or far.sum() < MIN_FAR_POINTS:
        return Assembly()
    p, dist = points[far], dist[far]
    n = None if normals is None else normals[far]
    if mirror is not None:
        p, dist = np.concatenate([p, mirror.reflect(p)]), np.concatenate([dist, dist])
        n = None if n is None else np.concatenate([n, n - 2.0 * (n @ mirror.normal)[:, None] * mirror.normal])
    labels = voxel_clusters(p)
    sizes = np.bincount(labels)
    reach = np.zeros(len(sizes))
    np.maximum.at(reach, labels, dist)
    # A thin leg has few points, but leaving it bare is the largest gap: far clusters count
    # from MIN_FAR_POINTS (fewer are noise)
    wanted = (sizes >= min_size) | ((sizes >= MIN_FAR_POINTS) & (reach > FAR_GAP))
    parts, used = [], 0
    for c in np.argsort(-sizes, kind="stable"):
        if not wanted[c]:
            continue
        rows = np.flatnonzero(labels == c)
        if mirror is not None and p[rows].mean(0) @ mirror.normal - mirror.offset < -0.25 * VOXEL:
            continue  # the mirror image of a cluster on the positive side
        for depth in range(SPLIT_DEPTH, -1, -1):  # fewer cuts when the parts would not fit
            part = fit_cluster(p[rows], None if n is None else n[rows], depth, seed=seed, mirror=mirror)
            if mirror is not None:
                part = symmetrize(part, mirror)
            if used + len(part) <= room:
                break
        if used + len(part) > room:
            continue
        parts.append(part)
        used += len(part)
    return Assembly.concatenate(parts)


# ----------------------------------------------------------------------------- fitting
def fit_cluster(points, normals=None, depth=SPLIT_DEPTH, seed=0, min_parts=1, mirror=None) -> Assembly:
    """Primitives fitted to a cluster: one per part of its ``volume_split``; empty, with nothing
    fitted, when it cuts into fewer than ``min_parts`` parts.  ``mirror``: the plane the parts
    will be made symmetric about (a ring's sectors are cut symmetric about it)."""
    rng = np.random.default_rng(seed)
    if len(points) > SPLIT_POINTS:
        pick = rng.choice(len(points), SPLIT_POINTS, replace=False)
        points, normals = points[pick], None if normals is None else normals[pick]
    cut = volume_split(points, depth, normals=normals, toward=None if mirror is None else mirror.normal)
    if len(cut) < min_parts:
        return Assembly()
    parts = []
    for rows in cut:
        if len(rows) > FIT_POINTS:
            rows = rng.choice(rows, FIT_POINTS, replace=False)
        p, n = points[rows], None if normals is None else normals[rows]
        parts.append(fit_primitive(p, n, *initial_guesses(p, seed), seed)[0])
    return Assembly.concatenate(parts)


def volume_split(points, depth=SPLIT_DEPTH, min_points=MIN_CLUSTER_POINTS, normals=None, toward=None):
    """Index arrays of a cluster's parts, from a tree of cuts ``depth`` levels deep, each cut the
    one whose two sides' bounding boxes take least volume; a subtree is kept where its parts'
    boxes take clearly less volume than its own box, else its points stay one part.

    Box volume is what one primitive per part wastes: a table's top and its legs, or an L's
    two arms, fill their own boxes far better than one box of the whole.  The tree looks
    ahead: cutting a table's top off saves little until the legs below are cut apart too.
    Unlike a fit score it needs no fitting to decide, so only the final parts are fitted.
    """
    _, R, _ = oriented_box(points)  # one frame for the whole tree: oriented boxes are not cheap
    n = None if normals is None else normals @ R
    # where a ring's sectors start: a mirror plane's normal, else the model axes (R's rows)
    directions = R if toward is None else np.vstack([np.asarray(toward, dtype=float) @ R, R])
    return _split((points - points.mean(0)) @ R, depth, min_points, directions, n)[0]


def _split(u, depth, min_points, directions, normals=None):
    """-> (index arrays, their boxes' total volume); normals (m, 3) in u's axes, or None (no rings)"""
    rows = np.arange(len(u))
    whole = _box_volume(u)
    if depth == 0:
        return [rows], whole
    # No cut across the box's axes saves a ring any volume: cut it round its hole instead
    ring = rings.sectors(u, normals, directions, min_points, most=4 * depth) if RINGS and normals is not None else None
    if ring is not None and ring[1] > RING_VOLUME * whole:
        ring = None
    side = best_cut(u, min_points)[0]
    parts, volume = [rows], whole
    if side is not None:
        cut, v = [], 0.0
        for s in (side, ~side):
            sub, w = _split(u[s], depth - 1, min_points, directions, None if normals is None else normals[s])
            cut += [rows[s][r] for r in sub]
            v += w
        if v <= SPLIT_VOLUME * whole:
            parts, volume = cut, v
    # as among the sectors themselves: fewer parts win within SLACK (a ring cut flat in two
    # halves and then round each takes a little less volume than the ring cut round)
    if ring is not None and (ring[1] < volume or (len(ring[0]) < len(parts) and ring[1] <= (1.0 + rings.SLACK) * volume)):
        return ring
    return parts, volume


def box_volume(extents):
    """(..., 3) box extents -> (...) volumes, each side at least 2 * MIN_HALF (a flat cluster);
    the measure of every cut of the tree, across the axes here and round a hole (rings.py)."""
    return np.prod(np.maximum(extents, 2.0 * MIN_HALF), axis=-1)


def _box_volume(u):
    return float(box_volume(u.max(0) - u.min(0)))


def best_cut(u, min_points=MIN_CLUSTER_POINTS):
    """The cut across one axis of ``u`` (m, 3) whose two sides' bounding boxes (same axes)
    have the least total volume, each side keeping ``min_points``.  -> (m,) bool or None, volume"""
    m = len(u)
    best = (None, np.inf)
    if m < 2 * min_points:
        return best
    for k in range(3):
        order = np.argsort(u[:, k], kind="stable")
        s = u[order]
        # sides of the cut after position i: s[: i + 1] and s[i + 1 :]
        left = np.maximum.accumulate(s, 0) - np.minimum.accumulate(s, 0)
        right = (np.maximum.accumulate(s[::-1], 0) - np.minimum.accumulate(s[::-1], 0))[::-1]
        total = box_volume(left[:-1]) + box_volume(right[1:])
        total[: min_points - 1] = np.inf
        total[m - min_points :] = np.inf
        i = int(np.argmin(total))
        if total[i] < best[1]:
            side = np.zeros(m, dtype=bool)
            side[order[: i + 1]] = True
            best = (side, float(total[i]))
    return best


def fit_primitive(points, normals, guesses, raw, seed=0):
    """The best single primitive from the starting guesses.  -> (Assembly of one, its score)

    The box and the better of the other two (if it starts no worse than the box) take a few
    LM steps on the cluster alone; the box is kept unless the other kind ends clearly better.
    """
    fit = optimize(guesses[0], points, normals, FIT_STEPS, seed)
    j = 1 + int(np.argmin(raw[1:]))
    if raw[j] <= raw[0]:
        other = optimize(guesses[j], points, normals, FIT_STEPS, seed)
        if other[1] < KIND_GAIN * fit[1]:
            return other
    return fit


def initial_guesses(points, seed=0):
    """A box, a cylinder and an ellipsoid from a cluster's oriented bounding box (the cylinder
    along the axis whose cross-section is the roundest) and their scores on it.  -> list, list"""
    centre, R, half = oriented_box(points)
    euler = matrix_to_euler(R)
    k = int(np.argmin([abs(np.log(half[(j + 1) % 3] / half[(j + 2) % 3])) for j in range(3)]))
    perm = [(k + 1) % 3, (k + 2) % 3, k]  # cyclic column order keeps det +1; axis k becomes local z
    guesses = [Assembly([CUBOID], [centre], [euler], [half]),
               Assembly([CYLINDER], [centre], [matrix_to_euler(R[:, perm])], [half[perm]]),
               Assembly([ELLIPSOID], [centre], [euler], [half])]
    return guesses, [score(g, points, seed) for g in guesses]


def oriented_box(points, turns=ORIENT_TURNS):
    """A cluster's robust, nearly minimal-volume oriented bounding box.

    Starts from the principal axes (largest spread first) or the model frame's, whichever
    box is smaller (sampling noise tilts the principal axes of a square table a few degrees,
    finer than the turns below), then turns about each axis in turn to the angle (of
    ``turns`` in [0, 90) degrees) with the smallest box, twice: the principal axes of a
    square slab or of an L are arbitrary or diagonal, the box's are not.
    Extents are percentiles of the projections (outliers), at least ``MIN_HALF``.
    -> centre (3,), proper rotation (3, 3) (columns: the box's axes), half-extents (3,)
    """
    c = points.mean(0)
    _, vecs = np.linalg.eigh(np.cov((points - c).T) if len(points) > 1 else np.eye(3))
    R = vecs[:, ::-1].copy()
    if np.linalg.det(R) < 0:
        R[:, 2] = -R[:, 2]
    starts = np.stack([R, np.eye(3)])
    u = np.einsum("md,tde->tme", points - c, starts)
    lo, hi = np.percentile(u, [PERCENTILE, 100.0 - PERCENTILE], axis=1)
    R = starts[int(np.argmin(np.prod(np.maximum(hi - lo, 2.0 * MIN_HALF), axis=1)))]
    angles = np.arange(turns) * (0.5 * np.pi / turns)
    cos, sin = np.cos(angles), np.sin(angles)
    for _ in range(2):
        for k in range(3):
            i, j = (k + 1) % 3, (k + 2) % 3
            turned = np.repeat(R[None], turns, 0)  # (t, 3, 3): rotate columns i, j about column k
            turned[:, :, i] = cos[:, None] * R[:, i] + sin[:, None] * R[:, j]
            turned[:, :, j] = -sin[:, None] * R[:, i] + cos[:, None] * R[:, j]
            u = np.einsum("md,tde->tme", points - c, turned)  # (t, m, 3)
            lo, hi = np.percentile(u, [PERCENTILE, 100.0 - PERCENTILE], axis=1)  # (t, 3) each
            volume = np.prod(np.maximum(hi - lo, 2.0 * MIN_HALF), axis=1)
            R = turned[int(np.argmin(volume))]
    u = (points - c) @ R
    lo, hi = np.percentile(u, [PERCENTILE, 100.0 - PERCENTILE], axis=0)
    return c + R @ ((lo + hi) / 2.0), R, np.maximum((hi - lo) / 2.0, MIN_HALF)


# ----------------------------------------------------------------------------- settling
def settle(a: Assembly, new: Assembly, points, normals=None, *, mirror=None, tolerance=TOLERANCE,
           cost=PRIMITIVE_COST, seed=0):
    """``a`` plus ``new``, a few LM steps on all, then pruning within ``tolerance`` (or ``cost``
    per primitive).

    Any primitive may be pruned (old ones the new ones made useless too); with a mirror,
    whole mirror groups are (single primitives would break pairs).
    """
    cand = Assembly.concatenate([a, new])
    keep = None if mirror is None else (mirror, mirror_partners(cand, mirror))
    cand, s = optimize(cand, points, normals, SETTLE_STEPS, seed, keep)
    if len(cand) < 2:
        return canonicalize(cand)
    cost = change(cost, len(cand), len(cand) - 1)  # a Price (price.py): what the last part costs
    if mirror is None:
        # no gap guard here: the worth of the rounds weighs the gaps (guarding settling too
        # kept fragments the new primitives made useless, measured worse)
        cand, _ = prune_primitives(cand, points, s + tolerance, seed, cost, guard=np.inf)
    else:
        groups = mirror_groups(keep[1], range(len(cand)))
        # Mirror groups are guarded: a pair of legs goes in one step and leaves the largest
        # gap (held-out objects: HD 0.105 -> 0.096, CD and IoU unchanged, EMD +5%).
        cand = prune_groups(cand, points, groups, s + tolerance, seed, cost, guard=GAP_GUARD)
    return canonicalize(cand)


def mirror_groups(partner, members):
    """The mirror groups of ``members``: (i,) alone or (i, its image), sorted, each once.
    partner : (n,) mirror_partners' answer, -1 where a primitive is unpaired (it is then alone)"""
    partner = np.where(partner >= 0, partner, np.arange(len(partner)))
    return sorted({tuple(sorted({int(i), int(partner[i])})) for i in members})


def prune_groups(a: Assembly, points, groups, budget, seed=0, cost=0.0, guard=None):
    """Greedily drop whole groups (index tuples) while the score stays <= budget or rises by at
    most ``cost`` per primitive dropped, and (with ``guard``) no input point ends up farther
    than ``guard`` outside the union (unless one already was: then no farther).  -> Assembly"""
    layout = Layout.of(a.kinds, seed)
    ev = evaluate(a, layout, points, all_samples=True)
    alive = list(range(len(a)))
    groups = list(groups)
    while groups:
        trials = [g for g in groups if len(alive) - len(g) >= 1]
        if not trials:
            break
        scores, gaps = group_removals(ev, [[alive.index(i) for i in g] for g in trials])
        worth = scores - cost * np.array([len(g) for g in trials])
        if guard is not None:
            worth[gaps > max(guard, largest_gap(ev))] = np.inf
        j = int(np.argmin(worth))
        if not np.isfinite(worth[j]) or not scores[j] <= max(budget, ev.score + cost * len(trials[j])):
            break
        g = trials[j]
        for pos in sorted((alive.index(i) for i in g), reverse=True):
            ev, layout = drop(ev, layout, pos)
        alive = [i for i in alive if i not in g]
        # groups may share a member (a mirror match that is not mutual): what is left of them stays
        groups = [h for h in (tuple(i for i in h if i not in g) for h in groups) if h]
    return a.subset(alive)


def _worth(a: Assembly, points, seed=0):
    """fit.score + GAP_WEIGHT * fit.farthest: a bare thin leg is worth filling and a box over
    two legs and the air between them worth splitting, though the mean barely sees either."""
    s, gap = score_and_gap(a, points, seed)
    return s + GAP_WEIGHT * gap
