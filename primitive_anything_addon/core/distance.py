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
    d = np.asarray(points, dtype=np.float64)[:, None, :] - assembly.translation[None]  # (m, n, 3)
    return np.einsum("nji,mnj->mni", R, d)


def _onto_ellipse(c, s):
    """Radially rescale points onto |c / s| = 1 (removes the bisection's last rounding)."""
    k = np.linalg.norm(c / s, axis=-1)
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
    hi = np.log(s.max(-1) * np.linalg.norm(v, axis=-1) + pole + 1e-12)
    sv = s * v
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        f = ((sv / ((np.exp(mid) - pole)[:, None] + s2)) ** 2).sum(-1)
        above = f > 1.0
        lo = np.where(above, mid, lo)
        hi = np.where(above, hi, mid)
    tau = np.exp(0.5 * (lo + hi)) - pole
    c = _onto_ellipse(s2 * v / (tau[:, None] + s2), s)
    inside = ((v / s) ** 2).sum(-1) < 1.0
    sdf = np.where(inside, -1.0, 1.0) * np.linalg.norm(v - c, axis=-1)
    n = c / s2
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), _TINY)
    return sdf, c, n


def _box(u, s):
    q = np.abs(u) - s
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    inside = np.minimum(q.max(-1), 0.0)
    sdf = outside + inside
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
    length = np.linalg.norm(gap, axis=-1)
    out = (sdf > 0) & (length > 1e-9)
    normal = np.where(out[:, None], gap / np.maximum(length, _TINY)[:, None], face)
    normal /= np.maximum(np.linalg.norm(normal, axis=-1, keepdims=True), _TINY)
    return sdf, c, normal


def signed_distance(assembly: Assembly, points, exact=True):
    """(m, n) signed distance of every point to every primitive's surface (negative inside).

    With ``exact=False`` the curved primitives are only solved where they could be the
    nearest one: a pair whose bounding-sphere bound |u| - radius already exceeds the row's
    best cuboid distance gets that bound instead (a lower bound, so every row's minimum and
    argmin stay exact; the other entries do not).
    """
    points = np.asarray(points, dtype=np.float64)
    out = np.empty((len(points), len(assembly)))
    best = np.full(len(points), np.inf)
    for kind in sorted(np.unique(assembly.kinds)):  # cuboids first: they set ``best`` cheaply
        cols = np.flatnonzero(assembly.kinds == kind)
        sub = assembly.subset(cols)
        u = local_points(sub, points)  # (m, k, 3)
        s = np.maximum(sub.scale, MIN_SCALE)[None]
        if kind == CUBOID:  # closed form, no closest point needed
            q = np.abs(u) - s
            d = np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(-1), 0.0)
            out[:, cols] = d
            best = np.minimum(best, d.min(1))
            continue
        if kind == CYLINDER:
            radius = np.hypot(s[..., :2].max(-1), s[..., 2])
        else:
            radius = s.max(-1)
        bound = np.linalg.norm(u, axis=-1) - radius  # (m, k)
        todo = np.ones(bound.shape, dtype=bool) if exact else bound <= np.maximum(best, 0.0)[:, None]
        d = bound.copy()
        if todo.any():
            sdf, _, _ = closest(np.full(int(todo.sum()), kind), np.broadcast_to(s, u.shape)[todo], u[todo])
            d[todo] = sdf
        out[:, cols] = d
        best = np.minimum(best, d.min(1))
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
