"""Contact snapping: parts that nearly touch end up touching, without growing into each other.

The paper names "gaps between adjacent primitives" as a limitation of discretized output:
a leg stops 0.01 below the seat.  For every primitive A and every flat face of a larger
primitive B (cuboid faces, cylinder caps), if A lies beyond that face's plane by a gap
0 < g <= tolerance and A's extent overlaps the face sideways, A's side facing B is
extended onto the plane: along the local axis of A that is most parallel to the face
normal (within ``angle``) that half-extent grows and the centre shifts, so the far side of
A stays where it was.  A part with no such axis is moved instead.  A snap is skipped if
the region it sweeps is inside a third primitive, so nothing grows into anything.

Larger primitives are settled first, so a part never snaps to something that moves later.

Given the input's inside (``inside``), wider gaps close too, up to ``INSIDE_TOLERANCE``,
where the slab a side's extension sweeps (within the part's own section) is all inside the
input: there a gap is a hole in the blockout, never a space the input has.  Such an end is
pushed past the face by its own tilt, so that none of it is left bare inside the shape.
"""
from __future__ import annotations

import numpy as np

from . import progress
from .distance import support, volumes
from .primitives import CUBOID, CYLINDER, Assembly
from .symmetry import enforce, mirror_partners

TOLERANCE = 0.02  # model frame (longest side 1.6): largest gap that is closed
# ... and the largest closed where what the snap sweeps lies inside the input (``inside``):
# a gap there is a hole in the blockout, and the faces it bares are inside the shape (a
# bottle's neck stopping short of its body bares the body's cap, 0.19 from the bottle).
INSIDE_TOLERANCE = 0.2
ANGLE = np.radians(10.0)  # A's axis must be this parallel to B's face normal to extend
TOUCHING = 1e-9  # gaps below this already touch
_SWEEP = 5  # swept-region check: a grid of this many points a side, at 3 depths


def flat_faces(a: Assembly, i):
    """Outward unit normals and plane offsets of primitive i's flat faces.  -> (f, 3), (f,)"""
    R = a.rotations()[i]
    axes = range(3) if a.kinds[i] == CUBOID else (2,) if a.kinds[i] == CYLINDER else ()
    normals, offsets = [], []
    for k in axes:
        for side in (-1.0, 1.0):
            m = side * R[:, k]
            normals.append(m)
            offsets.append(m @ a.translation[i] + a.scale[i, k])
    return np.reshape(normals, (-1, 3)), np.asarray(offsets, dtype=np.float64)


def _overlaps_face(a: Assembly, i, j, m):
    """Does primitive i's shadow on the plane of j's face (normal m) overlap that face?"""
    R = a.rotations()[j]
    rel = a.translation[i] - a.translation[j]
    for k in range(3):
        axis = R[:, k]
        if abs(axis @ m) > 0.5:
            continue  # the face's own normal axis
        reach = a.scale[j, k] + float(support(a.subset([i]), axis)[0])
        if abs(rel @ axis) >= reach - 1e-9:
            return False
    return True


def _gap(a: Assembly, i, m, offset):
    """Distance from the plane m . x = offset to primitive i, positive when i is beyond it."""
    return float(a.translation[i] @ m - support(a.subset([i]), m)[0] - offset)


def _extend(a: Assembly, i, k, direction, amount):
    """Grow primitive i's half-extent k by amount / 2 on the side ``direction`` (+-1)."""
    a.scale[i, k] += 0.5 * amount
    a.translation[i] += direction * 0.5 * amount * a.rotations()[i][:, k]


def _grid(count=_SWEEP, inset=0.999):
    g = np.linspace(-inset, inset, count)
    return np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)


def _inside_others(a: Assembly, points, skip):
    """(others,) bool: which primitives not in ``skip`` strictly contain any of the points."""
    others = np.array([o for o in range(len(a)) if o not in skip], dtype=np.int64)
    if len(others) == 0 or len(points) == 0:
        return np.zeros(0, dtype=bool)
    return a.subset(others).contains(points, margin=-1e-6).any(0)


def _slab(before: Assembly, i, k, direction, amount, within=False):
    """Points through the slab that extending i's side (k, direction) by ``amount`` sweeps
    (``within``: only those inside i's own section, a cylinder's disc rather than its square)."""
    uv = _grid()
    if within and before.kinds[i] != CUBOID:
        uv = uv[(uv * uv).sum(1) <= 1.0]
    uv = uv * np.delete(before.scale[i], k)
    depth = before.scale[i, k] + amount * np.array([0.25, 0.5, 0.75])
    q = np.zeros((len(depth), len(uv), 3))
    q[..., [c for c in range(3) if c != k]] = uv[None]
    q[..., k] = direction * depth[:, None]
    return before.translation[i] + q.reshape(-1, 3) @ before.rotations()[i].T


def _spread(a: Assembly, i, k, m):
    """How far primitive i's end face (across axis k) reaches along m either side of its centre."""
    R = a.rotations()[i]
    if a.kinds[i] == CUBOID:
        return float(sum(a.scale[i, c] * abs(R[:, c] @ m) for c in range(3) if c != k))
    return float(np.max(np.delete(a.scale[i], k)) * np.sqrt(max(0.0, 1.0 - (R[:, k] @ m) ** 2)))


def _slab_is_free(before: Assembly, i, j, k, direction, amount):
    """Is the slab that extending i's side (k, direction) by ``amount`` sweeps empty of
    every primitive other than i and j?"""
    return not _inside_others(before, _slab(before, i, k, direction, amount), (i, j)).any()


def _move_is_free(before: Assembly, after: Assembly, i, j):
    """Does moving i make it overlap a primitive (other than j) that it did not overlap?"""
    g = np.linspace(-0.999, 0.999, _SWEEP)
    cube = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    inner = [x.translation[i] + (cube * x.scale[i]) @ x.rotations()[i].T for x in (before, after)]
    return not np.any(_inside_others(after, inner[1], (i, j)) & ~_inside_others(before, inner[0], (i, j)))


def snap_contacts(assembly: Assembly, tolerance=TOLERANCE, angle=ANGLE, mirror=None, inside=None,
                  inside_tolerance=INSIDE_TOLERANCE) -> Assembly:
    """Close gaps of at most ``tolerance`` between primitives and the flat faces of larger ones.

    assembly : Assembly (any frame; ``tolerance`` is in its units)
    mirror : symmetry.Mirror or None; mirror pairs of the input stay exact pairs
    inside : None, or (k, 3) points -> (k,) bool, the input's inside (volume.Solid.contains):
        a gap of up to ``inside_tolerance`` is closed too when a side's extension sweeps only
        the input's inside (never by moving a part)
    returns a new Assembly with the same primitives, some extended or moved to touch
    """
    if mirror is not None:
        partner = mirror_partners(assembly, mirror)
        return enforce(snap_contacts(assembly, tolerance, angle, inside=inside, inside_tolerance=inside_tolerance),
                       mirror, partner)
    reach = max(tolerance, inside_tolerance) if inside is not None else tolerance
    a = assembly.copy()
    order = np.argsort(-volumes(a), kind="stable")
    cos_limit = np.cos(angle)
    for rank, i in enumerate(order[1:], start=1):
        progress.check()
        # Closest snap per moving side of i: key (axis k, direction) -> (gap, m, offset, j)
        best = {}
        radius = np.linalg.norm(a.scale, axis=1)  # bounding spheres of every kind
        near = np.linalg.norm(a.translation - a.translation[i], axis=1) <= radius + radius[i] + reach
        for j in order[:rank]:
            if not near[j]:
                continue
            normals, offsets = flat_faces(a, j)
            for m, off in zip(normals, offsets):
                g = _gap(a, i, m, off)
                if not TOUCHING < g <= reach or not _overlaps_face(a, i, j, m):
                    continue
                cos = a.rotations()[i].T @ m  # i's axes . face normal
                k = int(np.argmax(np.abs(cos)))
                key = (k, -np.sign(cos[k])) if abs(cos[k]) >= cos_limit else ("move",)
                if g > tolerance and (key[0] == "move" or
                                      not inside(_slab(a, i, k, key[1], g / abs(cos[k]), within=True)).all()):
                    continue  # a wide gap is closed only through the input's inside
                if key not in best or g < best[key][0]:
                    best[key] = (g, m, off, int(j))
        moved = [key for key in best if key[0] != "move"] or [key for key in best]
        for key in moved:
            g, m, off, j = best[key]
            before = a.copy()
            if key[0] == "move":
                a.translation[i] -= g * m
                if not _move_is_free(before, a, i, j):
                    a = before
                continue
            k, direction = key
            for _ in range(3):  # exact in one step for flat sides; curved ones converge
                cos = abs(float(a.rotations()[i][:, k] @ m))
                _extend(a, i, k, direction, _gap(a, i, m, off) / cos)
            if g > tolerance:  # through the inside: the whole end goes in, so no face is left bare
                _extend(a, i, k, direction, 2.0 * _spread(a, i, k, m) / cos)
            if not _slab_is_free(before, i, j, k, direction, 2.0 * (a.scale[i, k] - before.scale[i, k])):
                a = before
    return a

