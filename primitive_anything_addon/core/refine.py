"""Refinement after decoding: fit every primitive's continuous parameters to the input.

The decoder's answer is quantized (2-degree, 1/64-unit bins) and sometimes slightly off;
a few Levenberg-Marquardt steps on the two-sided score of ``fit`` remove most of that:

    from primitive_anything_addon.core.refine import refine
    better = refine(assembly, points, normals)     # model frame, NumPy only

Each step, per primitive, solves a 9x9 system for (translation, a small rotation about the
primitive's own centre, log-scale) from two kinds of correspondences:

* input -> union: each input point, its owning primitive (smallest signed distance) and
  the closest point on that primitive's surface: residual = signed distance, moving the
  closest point (its canonical coordinates held) along the surface normal;
* union -> input: each quadrature point on the union's *outer* surface and its nearest
  input point: point-to-plane on the input normal plus a little point-to-point.

Residuals are reweighted by 1 / |distance| (IRLS for the unsquared Chamfer distance) and
each side is normalized like a mean, so both directions count as in the score.  A step is
kept only if the deterministic score falls; otherwise the damping grows and the step is
retried, so the score never gets worse.  Rotations are updated as small axis-angle turns
composed on the left (no gimbal lock while optimizing) and written back as Blender 'XYZ'
Euler angles; the result is canonicalized.

Then, optionally: pruning drops primitives whose removal costs less than ``tolerance``
(buried ones, duplicates) or than ``cost`` each, and merging replaces two aligned,
overlapping or abutting primitives of one kind by their common bounding primitive when
that costs as little (pruning and merging draw on one ``tolerance`` budget), followed by a
short polish.  ``cost`` prices each primitive in score units: the result minimizes
score + cost * count, so a part that barely improves the fit is not worth keeping.
"""
from __future__ import annotations

import numpy as np

from .canonical import SYMMETRY_GROUPS, canonicalize
from .distance import support, volumes
from .fit import Layout, closest_on_owner, drop, evaluate, largest_gap, removal_gaps, removal_scores
from .primitives import Assembly, matrix_to_euler
from .symmetry import enforce, mirror_partners, symmetrize

ITERATIONS = 10  # Levenberg-Marquardt steps at strength 1
POLISH_ITERATIONS = 3  # after pruning or merging changed the assembly
RETRIES = 3  # damping increases per step before giving up
L1_FLOOR = 0.01  # IRLS: residuals below this length count quadratically
POINT_WEIGHT = 0.3  # share of point-to-point in the union -> input residual (with normals)
TOLERANCE = 5e-4  # score increase allowed for pruning + merging together, at strength 1
PRIMITIVE_COST = 1e-3  # score increase one primitive fewer is worth, at strength 1
GAP_GUARD = 0.07  # model frame: pruning never leaves an input point farther than this outside
# (a thin leg's few points barely move the mean-based score, but losing it is what
# Hausdorff and the eye punish)
MAX_TURN = 0.3  # rad per step
MAX_LOG_SCALE = 0.3  # per step, i.e. a factor 1.35
MAX_SHIFT = 0.3  # per step, relative to the primitive's largest half-extent (+ MIN_SHIFT)
MIN_SHIFT = 0.02
SCALE_RANGE = (1e-3, 2.0)  # half-extents stay within this in the model frame
MAX_POINTS = 4096  # larger inputs are subsampled (with ``seed``)
MERGE_TURN = np.radians(10.0)  # primitives aligned within this may merge
MERGE_VOLUME = 1.15  # merged volume at most this times the two volumes' sum
MERGE_GAP = 0.02  # abutting means: extents along each axis overlap or are this close
MERGE_CANDIDATES = 6  # tried per round, least wasteful first
CONVERGED = 1e-4  # stop when a step gains less than this fraction of the score
_DAMPING = (1e-3, 1e-5, 1e4)  # start, floor, ceiling


def refine(assembly: Assembly, points, normals=None, strength=1.0, seed=0, prune=True, merge=True,
           *, tolerance=TOLERANCE, cost=PRIMITIVE_COST, mirror=None) -> Assembly:
    """Fit an assembly to input surface points; returns a new, canonical Assembly.

    assembly : Assembly in the model frame
    points : (m, 3) float, samples of the input's outer surface (model frame)
    normals : (m, 3) float or None, their unit normals (sign does not matter)
    strength : float >= 0; scales the number of steps and the pruning budget (0: no change)
    seed : int, the quadrature pattern and the subsampling of large inputs
    prune, merge : bool, allow dropping useless primitives and merging near-duplicates
    tolerance : float, total score increase allowed for pruning and merging at strength 1
    cost : float, score increase allowed per primitive removed (pruned or merged) at strength 1
    mirror : symmetry.Mirror or None; if given the result is exactly symmetric about it
        (the input is symmetrized first, every step keeps mirror pairs paired; pruning and
        merging are off, since they act on single primitives)
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(assembly) == 0 or len(points) == 0 or strength <= 0:
        return canonicalize(assembly)
    points, normals = subsample(points, normals, seed)
    normals = _unit(normals) if normals is not None else None

    a = starting_point(assembly, mirror)
    keep_mirror = None
    if mirror is not None:
        keep_mirror = (mirror, mirror_partners(a, mirror))
        prune = merge = False
    a, score = optimize(a, points, normals, int(np.ceil(ITERATIONS * strength)), seed, keep_mirror)
    budget = score + tolerance * strength
    changed = False
    if prune and len(a) > 1:
        a, removed = prune_primitives(a, points, budget, seed, cost * strength)
        changed |= removed > 0
    if merge and len(a) > 1:
        a, merged = merge_primitives(a, points, budget, seed, cost=cost * strength)
        changed |= merged > 0
    if changed:
        a, _ = optimize(a, points, normals, int(np.ceil(POLISH_ITERATIONS * strength)), seed)
    return canonicalize(a)


# ----------------------------------------------------------------------------- optimizer
def starting_point(assembly: Assembly, mirror=None) -> Assembly:
    """What refine starts from: the scales clipped to SCALE_RANGE and, with a mirror, the
    assembly symmetrized about it (mirror images added where a part has no partner)."""
    a = assembly.copy()
    a.scale = np.clip(a.scale, *SCALE_RANGE)
    return symmetrize(a, mirror) if mirror is not None else a


def optimize(a: Assembly, points, normals, iterations, seed=0, keep_mirror=None):
    """Levenberg-Marquardt on the deterministic score.  -> (assembly, score).

    keep_mirror : (Mirror, partner indices) or None; each step is re-symmetrized.
    """
    layout = Layout.of(a.kinds, seed)
    ev = evaluate(a, layout, points)
    lam = _DAMPING[0]
    for _ in range(iterations):
        H, g = normal_equations(a, ev, points, normals)
        for _ in range(RETRIES):
            cand = apply_step(a, solve_step(a, H, g, lam))
            if keep_mirror is not None:
                cand = enforce(cand, *keep_mirror)
            cev = evaluate(cand, layout, points)
            if cev.score < ev.score:
                break
            lam = min(lam * 8.0, _DAMPING[2])
        else:
            break  # no damping helped: at a (local) optimum of the score
        gain = ev.score - cev.score
        a, ev, lam = cand, cev, max(lam * 0.3, _DAMPING[1])
        if gain < CONVERGED * ev.score:
            break
    return a, ev.score


def normal_equations(a: Assembly, ev, points, normals):
    """Per-primitive Gauss-Newton system.  -> H (n, 9, 9), g (n, 9).

    Parameters per primitive: translation (3), left rotation increment (3), log-scale (3).
    """
    n, m = len(a), len(points)
    # input -> union: r = sdf = nrm . (p - c(theta)), c = t + R diag(s) q with q held.
    sdf, v, nrm, c, nl = closest_on_owner(a, points, ev.own)
    J = -np.concatenate([nrm, np.cross(v, nrm), nl * c], axis=1)  # (m, 9)
    w = 1.0 / (m * np.maximum(np.abs(sdf), L1_FLOOR))
    H = _group_sum(w[:, None, None] * J[:, :, None] * J[:, None, :], ev.own, n)
    g = _group_sum((w * sdf)[:, None] * J, ev.own, n)

    # union -> input, on the outer quadrature points only.
    k = np.flatnonzero(ev.outer)
    if len(k) == 0:
        return H, g
    o = ev.owner[k]
    R = a.rotations()[o]
    x = ev.x[k]
    vk = x - a.translation[o]
    sq = np.einsum("kji,kj->ki", R, vk)  # = diag(s) q, the local position
    e = x - points[ev.nn[k]]
    area = ev.weight[k]
    wk = area / area.sum() / np.maximum(np.linalg.norm(e, axis=1), L1_FLOOR)
    Jpp = np.concatenate([np.broadcast_to(np.eye(3), (len(k), 3, 3)), -_skew(vk), R * sq[:, None, :]], axis=2)
    beta2 = 1.0 if normals is None else POINT_WEIGHT ** 2
    Hk = beta2 * np.einsum("kai,kaj->kij", Jpp, Jpp)
    gk = beta2 * np.einsum("kai,ka->ki", Jpp, e)
    if normals is not None:
        N = normals[ev.nn[k]]
        Jpl = np.einsum("ka,kai->ki", N, Jpp)  # = [N, v x N, (R^T N) * s q]
        rpl = (N * e).sum(1)
        Hk = Hk + Jpl[:, :, None] * Jpl[:, None, :]
        gk = gk + rpl[:, None] * Jpl
    H += _group_sum(wk[:, None, None] * Hk, o, n)
    g += _group_sum(wk[:, None] * gk, o, n)
    return H, g


def solve_step(a: Assembly, H, g, lam):
    """Damped solve per primitive, each step clipped to a trust region.  -> (n, 9)."""
    diag = np.diagonal(H, axis1=1, axis2=2)
    ridge = 1e-6 * diag.mean(1, keepdims=True) + 1e-12
    A = H + lam * (np.eye(9)[None] * (diag + ridge)[:, :, None]) + 1e-12 * np.eye(9)[None]
    delta = -np.linalg.solve(A, g[..., None])[..., 0]
    limit_t = MAX_SHIFT * a.scale.max(1) + MIN_SHIFT
    ratio = np.maximum.reduce([
        np.linalg.norm(delta[:, :3], axis=1) / limit_t,
        np.linalg.norm(delta[:, 3:6], axis=1) / MAX_TURN,
        np.abs(delta[:, 6:]).max(1) / MAX_LOG_SCALE,
    ])
    return delta / np.maximum(ratio, 1.0)[:, None]


def apply_step(a: Assembly, delta):
    """t += dt;  R = exp([dw]x) R;  s *= exp(dlog s)."""
    R = rodrigues(delta[:, 3:6]) @ a.rotations()
    s = np.clip(a.scale * np.exp(delta[:, 6:]), *SCALE_RANGE)
    return Assembly(a.kinds.copy(), a.translation + delta[:, :3], matrix_to_euler(R), s)


def rodrigues(w):
    """(n, 3) axis-angle vectors -> (n, 3, 3) rotation matrices."""
    theta = np.linalg.norm(w, axis=1)
    K = _skew(w / np.maximum(theta, 1e-300)[:, None])
    st, ct = np.sin(theta)[:, None, None], (1.0 - np.cos(theta))[:, None, None]
    return np.eye(3)[None] + st * K + ct * (K @ K)


def _skew(v):
    z = np.zeros(len(v))
    return np.stack([
        np.stack([z, -v[:, 2], v[:, 1]], 1),
        np.stack([v[:, 2], z, -v[:, 0]], 1),
        np.stack([-v[:, 1], v[:, 0], z], 1),
    ], 1)


def _group_sum(values, owner, n):
    """Sum rows of ``values`` (k, ...) by ``owner`` (k,) into (n, ...)."""
    flat = values.reshape(len(values), -1)
    width = flat.shape[1]
    idx = (owner[:, None] * width + np.arange(width)[None]).reshape(-1)
    out = np.bincount(idx, weights=flat.reshape(-1), minlength=n * width)
    return out.reshape((n,) + values.shape[1:])


def subsample(points, normals, seed, limit=MAX_POINTS):
    """At most ``limit`` of the samples (and their normals, which may be None), drawn with
    ``seed``: the fits need the shape, not the density."""
    if len(points) <= limit:
        return points, normals
    pick = np.random.default_rng(seed).choice(len(points), limit, replace=False)
    return points[pick], None if normals is None else np.asarray(normals)[pick]


def _unit(v):
    v = np.asarray(v, dtype=np.float64).reshape(-1, 3)
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)


# ----------------------------------------------------------------------------- prune / merge
def prune_primitives(a: Assembly, points, budget, seed=0, cost=0.0, guard=GAP_GUARD):
    """Greedily drop the primitive whose removal costs least while the score stays <= budget
    or rises by at most ``cost`` per removal, and no input point ends up farther than
    ``guard`` outside the union (unless one already was that far: then no farther).

    -> (assembly, number removed)
    """
    layout = Layout.of(a.kinds, seed)
    ev = evaluate(a, layout, points, all_samples=True)
    keep = np.arange(len(a))
    while len(keep) > 1:
        after = removal_scores(ev)
        after[removal_gaps(ev) > max(guard, largest_gap(ev))] = np.inf
        i = int(np.argmin(after))
        if not after[i] <= max(budget, ev.score + cost):
            break
        ev, layout = drop(ev, layout, i)
        keep = np.delete(keep, i)
    return a.subset(keep), len(a) - len(keep)


def merge_candidates(a: Assembly):
    """Pairs of one kind, aligned up to symmetry, whose common bounding primitive wastes little.

    -> list of (waste ratio, i, j, merged single-primitive Assembly), least waste first
    """
    out = []
    R = a.rotations()
    vol = volumes(a)
    for i in range(len(a)):
        for j in range(i + 1, len(a)):
            if a.kinds[j] != a.kinds[i] or not aligned(R[i], R[j], a.kinds[i]):
                continue
            axes, (lo_i, up_i), (lo_j, up_j) = frame_extents(a, i, j)
            if np.any(np.maximum(lo_j - up_i, lo_i - up_j) > MERGE_GAP):  # apart along an axis
                continue
            merged = spanning(a, i, axes, np.minimum(lo_i, lo_j), np.maximum(up_i, up_j))
            ratio = float(volumes(merged)[0] / (vol[i] + vol[j]))
            if ratio <= MERGE_VOLUME:
                out.append((ratio, i, j, merged))
    out.sort(key=lambda c: c[0])
    return out


def aligned(Ri, Rj, kind, turn=MERGE_TURN) -> bool:
    """Whether two primitives of ``kind`` turned by Ri and Rj are aligned within ``turn`` (rad),
    up to the shape's symmetries: the best alignment of j's frame with i's, the largest trace."""
    tr = np.einsum("ab,kbc,ac->k", Ri.T @ Rj, SYMMETRY_GROUPS[int(kind)], np.eye(3))
    return bool(np.arccos(np.clip((tr.max() - 1.0) / 2.0, -1.0, 1.0)) <= turn)


def frame_extents(a: Assembly, host, other):
    """Along ``host``'s local axes: the extents of ``host`` and of ``other``.

    -> (axes, (lo, up) of host, (lo, up) of other); axes (3, 3), rows: the host's local axes
    in world coordinates; lo, up (3,) along them
    """
    axes = a.subset([host]).rotations()[0].T
    ch, co = axes @ a.translation[host], axes @ a.translation[other]
    ho = support(a.subset([other] * 3), axes)
    return axes, (ch - a.scale[host], ch + a.scale[host]), (co - ho, co + ho)


def spanning(a: Assembly, host, axes, lo, up) -> Assembly:
    """The primitive of ``host``'s kind and rotation spanning lo..up along ``axes`` (one-primitive)."""
    return Assembly([a.kinds[host]], [axes.T @ ((lo + up) / 2)], [a.rotation[host]], [(up - lo) / 2])


def best_replacement(a: Assembly, options, points, seed, allowed):
    """Of ``a`` with the primitives ``drop`` replaced by ``new``, for each (drop, new) in
    ``options``: the best-scoring one that scores at most ``allowed(primitives saved)``.

    -> (score, assembly) or None (merging and fusion share this)
    """
    best = None
    for drop, new in options:
        cand = Assembly.concatenate([a.subset(np.setdiff1d(np.arange(len(a)), drop)), new])
        sc = evaluate(cand, Layout.of(cand.kinds, seed), points).score
        if sc <= allowed(len(a) - len(cand)) and (best is None or sc < best[0]):
            best = (sc, cand)
    return best


def merge_primitives(a: Assembly, points, budget, seed=0, rounds=5, cost=0.0):
    """Replace pairs by their bounding primitive while the score stays <= budget or rises by
    at most ``cost`` per merge.

    -> (assembly, number of merges)
    """
    merges = 0
    current = None
    for _ in range(rounds):
        candidates = merge_candidates(a)[:MERGE_CANDIDATES]
        if not candidates:
            break
        if current is None and cost > 0:
            current = evaluate(a, Layout.of(a.kinds, seed), points).score
        limit = budget if current is None else max(budget, current + cost)
        best = best_replacement(a, [([i, j], merged) for _, i, j, merged in candidates], points, seed,
                                lambda saved: limit)
        if best is None:
            break
        (current, a), merges = best, merges + 1
    return a, merges
