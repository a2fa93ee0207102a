"""A deterministic two-sided score of an assembly against a point cloud, with correspondences.

The score is the Chamfer distance of §2 of the design notes (unsquared, both directions
summed) with two changes that make it usable inside an optimizer:

* input -> union: the exact distance from each input point to the union's surface,
  min over primitives of the signed distance (exact outside the union; inside it is the
  depth in the deepest primitive, a lower bound that is exact unless that exit is buried);
* union -> input: a fixed quadrature on each primitive's canonical surface (the same
  canonical points every call, weighted by their world area), kept where the point is on
  the outer surface of the union (nudged along its normal it is in no other primitive,
  as in ``sampling.covered``), each taking the distance to its nearest input point.

Because the quadrature points are fixed, comparing two nearby assemblies does not suffer
from resampling noise: a step is accepted only if it really lowers the score.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import progress
from .distance import closest, contains, norm3, signed_distance
from .primitives import CUBOID, CYLINDER, ELLIPSOID, Assembly
from .sampling import CONTACT_EPS

SAMPLE_BUDGET = 3000  # quadrature points over the whole assembly
MIN_PER_PRIMITIVE, MAX_PER_PRIMITIVE = 48, 192
_NN_PAIRS = 262_144  # point pairs per brute-force nearest-neighbour block (1 MB: stays in cache)


def nearest(a, b, exact=True):
    """Nearest point of ``b`` for each point of ``a``, brute force in blocks of bounded memory.

    (k, 3), (m, 3) -> index (k,), distance (k,).  NumPy only: metrics.nearest falls back to it.
    exact=False may pick, among neighbours equally near up to float32 rounding (~1e-7 of
    the squared size), another than the nearest (the scores do not care; ~2x faster).
    """
    a = np.asarray(a, dtype=np.float64).reshape(-1, 3)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 3)
    idx = np.zeros(len(a), dtype=np.int64)
    if len(a) == 0 or len(b) == 0:
        return idx, np.full(len(a), np.inf)
    # |a - b|^2 - |a|^2 = [a, 1] . [-2 b, |b|^2] as one float32 product: ~4x faster than
    # float64 with temporaries, and this runs in every score evaluation.  With ``exact``,
    # rows whose float32 minimum is within rounding of another entry are settled in float64.
    c = b.mean(0)
    bc, ac = b - c, a - c
    B = np.concatenate([-2.0 * bc.T, (bc * bc).sum(1)[None]]).astype(np.float32)
    A = np.ones((len(a), 4), dtype=np.float32)
    A[:, :3] = ac
    reach = np.sqrt((ac * ac).sum(1).max()) + np.sqrt((bc * bc).sum(1).max())
    tol = 32.0 * np.finfo(np.float32).eps * reach * reach
    step = max(1, _NN_PAIRS // len(b))
    for i in range(0, len(a), step):
        d2 = A[i : i + step] @ B
        j = np.argmin(d2, axis=1)
        if not exact:
            idx[i : i + step] = j
            continue
        close = d2 <= (d2[np.arange(len(j)), j] + tol)[:, None]
        tied = np.flatnonzero(np.count_nonzero(close, axis=1) > 1)
        if len(tied):
            r, k = np.nonzero(close[tied])
            e = ac[i + tied[r]] - bc[k]
            true_d2 = (e * e).sum(1)
            order = np.lexsort((true_d2, r))  # per row, the exactly nearest candidate first
            first = np.flatnonzero(np.r_[True, r[order][1:] != r[order][:-1]])
            j[tied[r[order][first]]] = k[order][first]
        idx[i : i + step] = j
    d = a - b[idx]
    return idx, np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2 + d[:, 2] ** 2)


# ----------------------------------------------------------------------------- quadrature
def _fibonacci_sphere(k, rng):
    i = np.arange(k) + rng.random()
    z = 1.0 - 2.0 * i / k
    phi = i * np.pi * (3.0 - np.sqrt(5.0))
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], 1)


def _stratified_square(k, rng):
    """k points in [-1, 1]^2, one per cell of a near-square grid, jittered."""
    g = int(np.ceil(np.sqrt(k)))
    cells = np.stack(np.meshgrid(np.arange(g), np.arange(g), indexing="ij"), -1).reshape(-1, 2)
    cells = cells[rng.permutation(len(cells))[:k]]
    return (cells + rng.random((k, 2))) / g * 2.0 - 1.0


def _box_pattern(per, rng):
    f = max(4, int(round(per / 6)))
    q, nc = [], []
    for axis in range(3):
        for side in (-1.0, 1.0):
            uv = _stratified_square(f, rng)
            p = np.insert(uv, axis, side, axis=1)
            q.append(p), nc.append(np.tile(np.eye(3)[axis] * side, (f, 1)))
    return np.concatenate(q), np.concatenate(nc)


def _cylinder_pattern(per, rng):
    lateral, cap = max(16, int(round(per * 0.6))), max(8, int(round(per * 0.2)))
    uv = _stratified_square(lateral, rng)
    th = (uv[:, 0] + 1.0) * np.pi
    side = np.stack([np.cos(th), np.sin(th), uv[:, 1]], 1)
    side_n = np.stack([np.cos(th), np.sin(th), 0 * th], 1)
    caps, caps_n = [], []
    for z in (-1.0, 1.0):
        d = _stratified_square(cap, rng)
        r, a = np.sqrt((d[:, 0] + 1) / 2), (d[:, 1] + 1) * np.pi  # area-uniform on the disc
        caps.append(np.stack([r * np.cos(a), r * np.sin(a), np.full(cap, z)], 1))
        caps_n.append(np.tile([0.0, 0.0, z], (cap, 1)))
    return np.concatenate([side] + caps), np.concatenate([side_n] + caps_n)


def _ellipsoid_pattern(per, rng):
    q = _fibonacci_sphere(max(24, per), rng)
    return q, q.copy()


_PATTERNS = {CUBOID: _box_pattern, CYLINDER: _cylinder_pattern, ELLIPSOID: _ellipsoid_pattern}


def area_weights(kinds, scale, q, nc):
    """World area carried by each quadrature point (before dividing by the pattern size)."""
    sx, sy, sz = scale[:, 0], scale[:, 1], scale[:, 2]
    prod = sx * sy * sz
    axis = np.argmax(np.abs(nc), axis=1)
    box = 4.0 * prod / np.take_along_axis(scale, axis[:, None], 1)[:, 0]
    cap = np.abs(nc[:, 2]) > 0.5
    cyl = np.where(cap, np.pi * sx * sy, 4.0 * np.pi * sz * np.hypot(sx * q[:, 1], sy * q[:, 0]))
    ell = 4.0 * np.pi * prod * np.linalg.norm(q / scale, axis=1)
    return np.where(kinds == CUBOID, box, np.where(kinds == CYLINDER, cyl, ell))


@dataclass
class Layout:
    """Which canonical quadrature point belongs to which primitive (depends on kinds only).

    owner (K,) int;  q (K, 3) canonical points;  nc (K, 3) canonical normals;
    count (K,) points in the owner's pattern (the area weight divides by it)
    """

    owner: np.ndarray
    q: np.ndarray
    nc: np.ndarray
    count: np.ndarray

    @staticmethod
    def of(kinds, seed=0, budget=SAMPLE_BUDGET):
        """The layout for these kinds; cached (read-only arrays): building one costs about as
        much as a score evaluation, and every optimizer run and trial needs one."""
        return _cached_layout(tuple(int(k) for k in np.asarray(kinds).reshape(-1)), int(seed), int(budget))

    @staticmethod
    def build(kinds, seed=0, budget=SAMPLE_BUDGET):
        kinds = np.asarray(kinds)
        per = per_primitive(len(kinds), budget)
        rng = np.random.default_rng(seed)
        patterns = {k: fn(per, rng) for k, fn in _PATTERNS.items()}
        owner, q, nc, count = [], [], [], []
        for i, k in enumerate(kinds):
            pq, pn = patterns[int(k)]
            owner.append(np.full(len(pq), i)), q.append(pq), nc.append(pn), count.append(np.full(len(pq), len(pq)))
        if not owner:
            z = np.zeros((0, 3))
            return Layout(np.zeros(0, dtype=np.int64), z, z, np.zeros(0))
        return Layout(np.concatenate(owner), np.concatenate(q), np.concatenate(nc), np.concatenate(count))

    def without(self, i):
        """The layout after removing primitive i (owners above i shift down)."""
        keep = self.owner != i
        owner = self.owner[keep]
        return Layout(owner - (owner > i), self.q[keep], self.nc[keep], self.count[keep])


def per_primitive(n, budget=SAMPLE_BUDGET):
    """The pattern size each primitive of an n-primitive layout is drawn with."""
    return int(np.clip(budget // max(1, n), MIN_PER_PRIMITIVE, MAX_PER_PRIMITIVE))


@lru_cache(maxsize=256)
def _cached_layout(kinds, seed, budget):
    layout = Layout.build(np.array(kinds, dtype=np.int64), seed, budget)
    for v in vars(layout).values():
        v.flags.writeable = False  # shared between calls
    return layout


# ----------------------------------------------------------------------------- evaluation
@dataclass
class Evaluation:
    """Score and everything a Gauss-Newton step or a pruning test needs.

    score : float, input->union + union->input
    x, normal : (K, 3) world quadrature points and unit normals
    weight : (K,) world area per point;  cover : (K, n) bool, nudged point inside primitive j
    (owner excluded);  outer : (K,) bool;  nn, nn_dist : (K,) nearest input point
    sd : (m, n) signed distances of the input to each primitive (see ``signed_distance``'s
    ``exact``);  own : (m,) argmin
    owner : (K,) the primitive each quadrature point lies on
    """

    score: float
    forward: float
    backward: float
    x: np.ndarray
    normal: np.ndarray
    weight: np.ndarray
    cover: np.ndarray
    outer: np.ndarray
    nn: np.ndarray
    nn_dist: np.ndarray
    sd: np.ndarray
    own: np.ndarray
    owner: np.ndarray


def evaluate(assembly: Assembly, layout: Layout, points, all_samples=False) -> Evaluation:
    """Score ``assembly`` against ``points`` (m, 3).

    With ``all_samples`` the nearest input point is found for buried quadrature points
    too, and every signed distance is exact (pruning needs both: removing a primitive
    uncovers what it buried and hands its points to the second-nearest primitive).
    """
    progress.check()
    o = layout.owner
    x, normal, weight = quadrature(assembly, layout)
    cover = contains(assembly, x + CONTACT_EPS * normal)  # (K, n)
    cover[np.arange(len(o)), o] = False
    outer = ~cover.any(1)

    nn = np.zeros(len(o), dtype=np.int64)
    nn_dist = np.zeros(len(o))
    rows = np.arange(len(o)) if all_samples else np.flatnonzero(outer)
    if len(rows):
        nn[rows], nn_dist[rows] = nearest(x[rows], points, exact=False)

    sd = signed_distance(assembly, points, exact=all_samples)  # (m, n)
    own = np.argmin(sd, axis=1)
    forward = float(np.abs(sd[np.arange(len(sd)), own]).mean())
    w = weight[outer]
    backward = float((w * nn_dist[outer]).sum() / w.sum()) if w.sum() > 0 else 0.0
    return Evaluation(forward + backward, forward, backward, x, normal, weight, cover, outer, nn, nn_dist, sd, own, o)


def quadrature(assembly: Assembly, layout: Layout):
    """World quadrature points, unit normals and area weights (K,) of the layout's pattern."""
    o = layout.owner
    R = assembly.rotations()[o]  # (K, 3, 3)
    s = assembly.scale[o]
    x = assembly.translation[o] + np.einsum("kij,kj->ki", R, layout.q * s)
    normal = np.einsum("kij,kj->ki", R, layout.nc / s)
    normal /= np.maximum(norm3(normal), 1e-12)[:, None]
    return x, normal, area_weights(assembly.kinds[o], s, layout.q, layout.nc) / layout.count


def score(assembly: Assembly, points, seed=0) -> float:
    """Two-sided score of ``assembly`` against ``points`` (lower is better)."""
    if len(assembly) == 0:
        return float("inf")
    return evaluate(assembly, Layout.of(assembly.kinds, seed), np.asarray(points, dtype=np.float64)).score


def score_and_gap(assembly: Assembly, points, seed=0) -> tuple[float, float]:
    """(score, farthest) from one evaluation: the mean fit and the Hausdorff estimate."""
    if len(assembly) == 0:
        return float("inf"), float("inf")
    ev = evaluate(assembly, Layout.of(assembly.kinds, seed), np.asarray(points, dtype=np.float64))
    return ev.score, farthest(ev)


def removal_scores(ev: Evaluation):
    """Score after removing each primitive alone, from one evaluation.  -> (n,) float.

    Needs ``evaluate(..., all_samples=True)``.  Input side: the best other primitive takes
    over (best and second-best signed distance per point).  Union side: the removed
    primitive's outer points go; points it alone covered come out.
    """
    m, n = ev.sd.shape
    if n < 2:
        return np.full(n, np.inf)
    part = np.partition(ev.sd, 1, axis=1)
    first, second = np.abs(part[:, 0]), np.abs(part[:, 1])
    forward = ev.forward + np.bincount(ev.own, weights=second - first, minlength=n) / m

    wd = ev.weight * ev.nn_dist
    outer = ev.outer
    num = (wd * outer).sum() - np.bincount(ev.owner, weights=wd * outer, minlength=n)
    den = (ev.weight * outer).sum() - np.bincount(ev.owner, weights=ev.weight * outer, minlength=n)
    single = ev.cover.sum(1) == 1
    num = num + (ev.cover[single] * wd[single, None]).sum(0)
    den = den + (ev.cover[single] * ev.weight[single, None]).sum(0)
    backward = np.where(den > 0, num / np.maximum(den, 1e-300), np.inf)
    return forward + backward


def largest_gap(ev: Evaluation) -> float:
    """The largest distance from an input point outside the union to it (0 when all are in)."""
    return float(np.max(ev.sd[np.arange(len(ev.sd)), ev.own], initial=0.0))


def farthest(ev: Evaluation) -> float:
    """A quadrature estimate of the Hausdorff distance: the larger of ``largest_gap`` and the
    farthest outer-surface point's distance to the input (a missed leg or a slab over nothing,
    which the mean-based score barely sees)."""
    return max(largest_gap(ev), float(np.max(ev.nn_dist[ev.outer], initial=0.0)))


def removal_gaps(ev: Evaluation):
    """``largest_gap`` after removing each primitive alone, from one evaluation.  -> (n,) float.

    Needs ``evaluate(..., all_samples=True)``.  A point's distance becomes its second-best
    signed distance only where the removed primitive owned it, and first <= second, so the
    gap is the larger of today's and the worst second-best among the removed one's points.
    """
    m, n = ev.sd.shape
    if n < 2:
        return np.full(n, np.inf)
    second = np.partition(ev.sd, 1, axis=1)[:, 1]
    worst = np.zeros(n)
    np.maximum.at(worst, ev.own, second)
    return np.maximum(worst, largest_gap(ev))


def group_removals(ev: Evaluation, groups):
    """(score, largest_gap) after removing each group of primitives (column tuples of one or
    two; each group must leave a primitive), from one evaluation.  -> (g,) float, (g,) float

    Needs ``evaluate(..., all_samples=True)``; gives what ``drop`` on each member would,
    without building the evaluations.  Input side: a point's distance becomes the best of
    its three nearest primitives outside the group.  Union side: the group's quadrature
    points go, and a point it alone covered comes out.
    """
    m, n = ev.sd.shape
    member = np.zeros((n, len(groups)), dtype=bool)
    for j, g in enumerate(groups):
        member[list(g), j] = True
    k = min(3, n)
    idx = np.argpartition(ev.sd, k - 1, axis=1)[:, :k] if n > k else np.tile(np.arange(n), (m, 1))
    val = np.take_along_axis(ev.sd, idx, axis=1)
    order = np.argsort(val, axis=1, kind="stable")
    idx, val = np.take_along_axis(idx, order, axis=1), np.take_along_axis(val, order, axis=1)
    first = np.argmax(~member[idx], axis=1)  # (m, g): the nearest primitive outside each group
    best = np.take_along_axis(val, first, axis=1)
    forward = np.abs(best).mean(0)
    gaps = np.maximum(best.max(0), 0.0)

    alive = ~member[ev.owner]  # (K, g)
    covers = ev.cover.sum(1)[:, None] - ev.cover.astype(np.int64) @ member.astype(np.int64)
    outer = alive & (covers == 0)
    wd = ev.weight * ev.nn_dist
    num, den = wd @ outer, ev.weight @ outer
    backward = np.where(den > 0, num / np.maximum(den, 1e-300), 0.0)
    return forward + backward, gaps


def closest_on_owner(assembly: Assembly, points, own):
    """For each input point, the closest point on its owning primitive.

    returns sdf (m,);  v (m, 3) closest point relative to the owner's centre (world axes);
    normal (m, 3) world;  c, nl (m, 3) closest point and normal in the owner's local frame
    """
    R = assembly.rotations()[own]
    u = np.einsum("mji,mj->mi", R, points - assembly.translation[own])
    sdf, c, nl = closest(assembly.kinds[own], assembly.scale[own], u)
    return sdf, np.einsum("mij,mj->mi", R, c), np.einsum("mij,mj->mi", R, nl), c, nl


def drop(ev: Evaluation, layout: Layout, i) -> tuple[Evaluation, Layout]:
    """The evaluation and layout after removing primitive i, updated without recomputing.

    Nothing about the other primitives changes, so only rows and columns go away; the
    union side's outer set is re-derived from the remaining coverage.
    """
    keep = layout.owner != i
    cols = np.delete(np.arange(ev.sd.shape[1]), i)
    cover = ev.cover[keep][:, cols]
    outer = ~cover.any(1)
    sd = ev.sd[:, cols]
    own = np.argmin(sd, axis=1)
    forward = float(np.abs(sd[np.arange(len(sd)), own]).mean())
    w, d = ev.weight[keep], ev.nn_dist[keep]
    backward = float((w * d)[outer].sum() / w[outer].sum()) if w[outer].sum() > 0 else 0.0
    layout = layout.without(i)
    out = Evaluation(forward + backward, forward, backward, ev.x[keep], ev.normal[keep], w, cover, outer,
                     ev.nn[keep], d, sd, own, layout.owner)
    return out, layout
