"""Distances from points to primitive surfaces, closest points, and support functions.

Everything works in a primitive's *local* frame in world units: u = R^T (p - t), so the
shape is the canonical one stretched by its half-extents s.

Cuboids are exact in closed form.  Elliptical cross-sections and ellipsoids solve the
one-dimensional root problem for the closest point by bisection (vectorised, a few dozen
steps), so every kind is exact to far below the sampling noise of any score.
"""
from __future__ import annotations

import numpy as np

from .primitives import CUBOID, CYLINDER, ELLIPSOID, MIN_SCALE, Assembly

_TINY = 1e-12
_BISECTION_STEPS = 16  # log-bracket halvings: distance error < 2e-5 on [0.02, 0.6] shapes


def local_points(assembly: Assembly, points):
    """Points in every primitive's local frame, world units.  (m, 3) -> (m, n, 3)."""
    R = assembly.rotations()  # (n, 3, 3)
    n = len(R)
    # u = R^T (p - t) for all pairs as one (m, 3) @ (3, 3n) product: an einsum over the
    # (m, n, 3) differences is ~30x slower and this runs in every score evaluation.
    u = np.asarray(points, dtype=np.float64).reshape(-1, 3) @ R.transpose(1, 0, 2).reshape(3, 3 * n)
    u = u.reshape(-1, n, 3)
    u -= np.einsum("nj,nji->ni", assembly.translation, R)[None]
    return u


def norm3(v):
    """Euclidean norm over the last axis (length 2 or 3): ~7x faster than np.linalg.norm there."""
    sq = v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1]
    if v.shape[-1] == 3:
        sq += v[..., 2] * v[..., 2]
    return np.sqrt(sq)


def box_sdf(u, s):
    """Exact signed distance to boxes of half-extents s, elementwise over (..., 3)."""
    q = np.abs(u) - s
    inside = np.minimum(np.maximum(np.maximum(q[..., 0], q[..., 1]), q[..., 2]), 0.0)
    np.maximum(q, 0.0, out=q)
    return norm3(q) + inside


def contains(assembly: Assembly, points):
    """Inside-or-on test of every point against every primitive, as ``Assembly.contains``
    (margin 0) but ~5x faster (it runs in every score evaluation).  (m, 3) -> (m, n) bool."""
    q = local_points(assembly, points)
    q /= np.maximum(assembly.scale, MIN_SCALE)[None]
    x2, y2, z2 = q[..., 0] ** 2, q[..., 1] ** 2, q[..., 2] ** 2
    radial = x2 + y2
    k = assembly.kinds[None]
    box = np.maximum(np.maximum(x2, y2), z2) <= 1.0
    cyl = (radial <= 1.0) & (z2 <= 1.0)
    ell = radial + z2 <= 1.0
    return np.where(k == CUBOID, box, np.where(k == CYLINDER, cyl, ell))


def _onto_ellipse(c, s):
    """Radially rescale points onto |c / s| = 1 (removes the bisection's last rounding)."""
    k = norm3(c / s)
    return c / np.maximum(k, _TINY)[:, None]


def _ellipse_projection(v, s, steps=_BISECTION_STEPS):
    """Closest point on the ellipse / ellipsoid |x / s| = 1 and the signed distance to it.

    The closest point is x_i = s_i^2 v_i / (tau + s_i^2) for the unique root tau > -min(s^2)
    of sum_i (s_i v_i / (tau + s_i^2))^2 = 1 (the root is the largest one, which is the
    nearest point both inside and outside; Eberly, "Distance from a point to an ellipse").
    The function is decreasing in tau, so plain bisection converges safely.
    v (k, d), s (k, d) -> sdf (k,), closest point (k, d), outward unit normal at it (k, d)
    """
    s2 = s * s
    pole = s2.min(-1)
    # Bisect on y = log(tau + min s^2): the root can sit arbitrarily close to the pole
    # (points near the centre), where a linear bracket would need ~40 halvings.
    lo = np.log(1e-12 * s2.max(-1))
    hi = np.log(s.max(-1) * norm3(v) + pole + 1e-12)
    sv = [np.ascontiguousarray(x) for x in (s * v).T]  # per component: no small-axis reductions
    s2c = [np.ascontiguousarray(x) for x in s2.T]
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        base = np.exp(mid) - pole
        f = sum((a / (base + b)) ** 2 for a, b in zip(sv, s2c))
        above = f > 1.0
        lo = np.where(above, mid, lo)
        hi = np.where(above, hi, mid)
    tau = np.exp(0.5 * (lo + hi)) - pole
    c = _onto_ellipse(s2 * v / (tau[:, None] + s2), s)
    inside = norm3(v / s) < 1.0
    sdf = np.where(inside, -1.0, 1.0) * norm3(v - c)
    n = c / s2
    n /= np.maximum(norm3(n), _TINY)[:, None]
    return sdf, c, n


def _box(u, s):
    q = np.abs(u) - s
    sdf = box_sdf(u, s)
    c = np.clip(u, -s, s)
    k = np.argmax(q, axis=-1)  # nearest face when inside
    rows = np.arange(len(u))
    face = np.zeros_like(u)
    face[rows, k] = np.where(u[rows, k] >= 0, 1.0, -1.0)
    inner = sdf <= 0
    c[inner, k[inner]] = face[inner, k[inner]] * s[inner, k[inner]]
    return sdf, c, face


def _cylinder(u, s):
    v, z = u[:, :2], u[:, 2]
    dr, cr, nr = _ellipse_projection(v, s[:, :2])
    dz = np.abs(z) - s[:, 2]
    outside = np.hypot(np.maximum(dr, 0.0), np.maximum(dz, 0.0))
    inside = np.minimum(np.maximum(dr, dz), 0.0)
    sdf = outside + inside
    zs = np.where(z >= 0, 1.0, -1.0)
    lateral = (dr > 0) | ((sdf <= 0) & (dr >= dz))  # closest point's radial part lies on the rim
    cap = (dz > 0) | ((sdf <= 0) & (dz > dr))
    c = np.empty_like(u)
    c[:, :2] = np.where(lateral[:, None], cr, v)
    c[:, 2] = np.where(cap, zs * s[:, 2], np.clip(z, -s[:, 2], s[:, 2]))
    face = np.where(cap[:, None], np.stack([0 * z, 0 * z, zs], 1), np.concatenate([nr, 0 * z[:, None]], 1))
    return sdf, c, face


def _ellipsoid(u, s):
    return _ellipse_projection(u, s)


def closest(kinds, scale, u):
    """Signed distance, closest surface point and outward direction, in local frames.

    kinds (k,) int; scale (k, 3) half-extents; u (k, 3) local points (world units)
    returns sdf (k,) (negative inside), c (k, 3) closest point on the surface, and
    normal (k, 3): the unit direction along which the distance grows at u (u - c over its
    length outside, the face normal inside or on the surface).
    """
    kinds = np.asarray(kinds)
    s = np.maximum(np.asarray(scale, dtype=np.float64), MIN_SCALE)
    u = np.asarray(u, dtype=np.float64)
    sdf, c, face = np.zeros(len(u)), np.zeros_like(u), np.zeros_like(u)
    for kind, fn in ((CUBOID, _box), (CYLINDER, _cylinder), (ELLIPSOID, _ellipsoid)):
        idx = np.flatnonzero(kinds == kind)
        if len(idx):
            sdf[idx], c[idx], face[idx] = fn(u[idx], s[idx])
    gap = u - c
    length = norm3(gap)
    out = (sdf > 0) & (length > 1e-9)
    normal = np.where(out[:, None], gap / np.maximum(length, _TINY)[:, None], face)
    normal /= np.maximum(norm3(normal), _TINY)[:, None]
    return sdf, c, normal


def _radial_bounds(u, s):
    """Bounds on the signed distance to the ellipse / ellipsoid |x / s| = 1 from its level k = |u / s|.

    kE + |k - 1| min(s) B lies inside E (k < 1) or inside kE (k > 1), and u / k is on the
    surface, so (k - 1) min(s) <= sdf <= (1 - 1 / k) |u| (both negative inside).
    u, s (..., d) -> lower, upper (...)
    """
    k = np.maximum(norm3(u / s), _TINY)
    lo = (k - 1.0) * s.min(-1)
    hi = (1.0 - 1.0 / k) * norm3(u)
    return np.minimum(lo, hi), hi


def _curved_bounds(kind, u, s):
    """Cheap lower and upper bounds on a cylinder's or ellipsoid's signed distance.  (m, k) each."""
    if kind == ELLIPSOID:
        return _radial_bounds(u, s)
    lo, hi = _radial_bounds(u[..., :2], s[..., :2])
    dz = np.abs(u[..., 2]) - s[..., 2]

    def combine(dr):  # the cylinder's sdf is non-decreasing in the radial distance
        return np.hypot(np.maximum(dr, 0.0), np.maximum(dz, 0.0)) + np.minimum(np.maximum(dr, dz), 0.0)

    return combine(lo), combine(hi)


def signed_distance(assembly: Assembly, points, exact=True, bound=None):
    """(m, n) signed distance of every point to every primitive's surface (negative inside).

    With ``exact=False`` the curved primitives are only solved where they could be the
    nearest one: a pair whose cheap lower bound (``_curved_bounds``) already exceeds the
    row's best upper bound gets that lower bound instead (so every row's minimum and argmin
    stay exact; the other entries do not).  ``bound`` (m,): each row's distance to other
    primitives, known already; with ``exact=False`` only min(bound, row) is then exact.
    """
    points = np.asarray(points, dtype=np.float64)
    out = np.empty((len(points), len(assembly)))
    curved = []
    best = np.full(len(points), np.inf) if bound is None else np.array(bound, dtype=np.float64)
    for kind in sorted(np.unique(assembly.kinds)):
        cols = np.flatnonzero(assembly.kinds == kind)
        sub = assembly.subset(cols)
        u = local_points(sub, points)  # (m, k, 3)
        s = np.maximum(sub.scale, MIN_SCALE)[None]
        if kind == CUBOID:  # closed form, no closest point needed
            d = box_sdf(u, s)
            out[:, cols] = d
            best = np.minimum(best, d.min(1))
            continue
        s = np.broadcast_to(s, u.shape)
        lo, hi = (None, None) if exact else _curved_bounds(kind, u, s)
        if hi is not None:
            best = np.minimum(best, hi.min(1))
        curved.append((kind, cols, u, s, lo))
    for kind, cols, u, s, lo in curved:
        if exact:
            todo = np.ones(u.shape[:2], dtype=bool)
            d = np.empty(u.shape[:2])
        else:
            todo = lo <= best[:, None]
            d = lo
        if todo.any():
            sdf, _, _ = closest(np.full(int(todo.sum()), kind), s[todo], u[todo])
            d[todo] = sdf
        out[:, cols] = d
    return out


def support(assembly: Assembly, direction):
    """Support function h(d) = max over the solid of d . (x - t), per primitive.

    direction : (3,) or (n, 3) world directions (unit)
    returns (n,) float: how far each primitive reaches from its centre along d
    """
    d = np.broadcast_to(np.asarray(direction, dtype=np.float64), assembly.translation.shape)
    local = np.einsum("nji,nj->ni", assembly.rotations(), d)  # R^T d
    ls = local * assembly.scale
    box = np.abs(ls).sum(-1)
    cyl = np.abs(ls[:, 2]) + np.linalg.norm(ls[:, :2], axis=-1)
    ell = np.linalg.norm(ls, axis=-1)
    k = assembly.kinds
    return np.where(k == CUBOID, box, np.where(k == CYLINDER, cyl, ell))


def volumes(assembly: Assembly):
    """(n,) solid volumes."""
    p = np.prod(assembly.scale, axis=-1)
    k = assembly.kinds
    return np.where(k == CUBOID, 8.0 * p, np.where(k == CYLINDER, 2.0 * np.pi * p, 4.0 / 3.0 * np.pi * p))
