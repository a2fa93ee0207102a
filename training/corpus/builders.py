"""Part helpers: block an object out of cubes, cylinders and spheres the way a person does.

A family builder appends primitives to a ``Parts`` in metres, z up, the object standing
on z = 0 and roughly centred on the z axis.  Sizes are full dimensions (what a tape
measure reads); ``Parts`` stores half-extents, the schema's scale.

    p = Parts()
    p.box((0, 0, 0.45), (0.45, 0.45, 0.04))           # seat
    with p.mirror(0), p.mirror(1):                    # four legs from one
        p.box((0.2, 0.2, 0.215), (0.04, 0.04, 0.43))
    p.assembly()                                       # -> core Assembly, 5 primitives

Mirroring copies a primitive to the other side of a plane instead of placing it twice by
hand, so symmetric objects are exactly symmetric.  Everything here is plain Python on
small lists: a builder adds at most a few hundred primitives, and numpy's per-call cost
would dominate.
"""
from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable

import numpy as np

from primitive_anything_addon.core.primitives import CUBOID, CYLINDER, ELLIPSOID, Assembly

ZERO = (0.0, 0.0, 0.0)


def rod_euler(p0, p1):
    """Euler 'XYZ' angles turning the canonical z axis onto the direction p0 -> p1.

    R = Rz(yaw) @ Ry(pitch): the primitive's local y axis stays horizontal, which is how
    a beam or a limb is usually laid.
    """
    dx, dy, dz = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    if length < 1e-12:
        return ZERO, 0.0
    pitch = math.acos(max(-1.0, min(1.0, dz / length)))
    yaw = math.atan2(dy, dx) if dx * dx + dy * dy > 1e-18 else 0.0
    return (0.0, pitch, yaw), length


# Euler sign flips that mirror a rotation across the plane normal to an axis:
# F R F with F = diag(-1, 1, 1) is Rz(-c) Ry(-b) Rx(a), and so on for y and z.
_MIRROR_EULER = {0: (1, -1, -1), 1: (-1, 1, -1), 2: (-1, -1, 1)}


class Parts:
    """A growing list of primitives (kind, centre, half-extents, Euler 'XYZ')."""

    __slots__ = ("kinds", "centers", "halves", "eulers")

    def __init__(self):
        self.kinds: list[int] = []
        self.centers: list[tuple] = []
        self.halves: list[tuple] = []
        self.eulers: list[tuple] = []

    def __len__(self):
        return len(self.kinds)

    # -- single primitives -------------------------------------------------------------
    def add(self, kind, center, half, euler=ZERO):
        """Append one primitive with half-extents ``half``; returns its index."""
        self.kinds.append(kind)
        self.centers.append((float(center[0]), float(center[1]), float(center[2])))
        self.halves.append((abs(float(half[0])), abs(float(half[1])), abs(float(half[2]))))
        self.eulers.append((float(euler[0]), float(euler[1]), float(euler[2])))
        return len(self.kinds) - 1

    def box(self, center, size, euler=ZERO):
        """Cuboid of full dimensions ``size`` (x, y, z) centred at ``center``."""
        return self.add(CUBOID, center, (size[0] / 2, size[1] / 2, size[2] / 2), euler)

    def cyl(self, center, radius, height, euler=ZERO):
        """Cylinder along local z; ``radius`` a float or (rx, ry) for an elliptical one."""
        rx, ry = (radius, radius) if np.isscalar(radius) else radius
        return self.add(CYLINDER, center, (rx, ry, height / 2), euler)

    def ball(self, center, size, euler=ZERO):
        """Ellipsoid of full diameters ``size``; a float makes a sphere."""
        if np.isscalar(size):
            size = (size, size, size)
        return self.add(ELLIPSOID, center, (size[0] / 2, size[1] / 2, size[2] / 2), euler)

    def column(self, center, radius, height, round_=True, euler=ZERO):
        """An upright post: a cylinder of ``radius`` or, with ``round_`` False, a square box."""
        if round_:
            return self.cyl(center, radius, height, euler)
        return self.box(center, (2 * radius, 2 * radius, height), euler)

    def rod(self, p0, p1, width, kind=CYLINDER, depth=None):
        """A primitive spanning p0 -> p1 (legs, beams, limbs, handles).

        width : diameter (cylinder, ellipsoid) or cross-section side (cuboid, with an
        optional different ``depth`` along the horizontal local y axis).
        """
        euler, length = rod_euler(p0, p1)
        center = ((p0[0] + p1[0]) / 2, (p0[1] + p1[1]) / 2, (p0[2] + p1[2]) / 2)
        d = width if depth is None else depth
        return self.add(kind, center, (width / 2, d / 2, length / 2), euler)

    def hrod(self, center, length, width, yaw=0.0, kind=CYLINDER):
        """A horizontal rod of ``length`` along the direction ``yaw`` (axles, rails, logs)."""
        c, s = math.cos(yaw) * length / 2, math.sin(yaw) * length / 2
        return self.rod((center[0] - c, center[1] - s, center[2]), (center[0] + c, center[1] + s, center[2]), width, kind)

    # -- groups --------------------------------------------------------------------------
    def extend(self, other: "Parts"):
        self.kinds += other.kinds
        self.centers += other.centers
        self.halves += other.halves
        self.eulers += other.eulers
        return self

    def mirror_from(self, start, axis=0, about=0.0):
        """Append mirror images (across the plane x_axis = about) of primitives start..end."""
        fx, fy, fz = _MIRROR_EULER[axis]
        for i in range(start, len(self.kinds)):
            c = list(self.centers[i])
            c[axis] = 2 * about - c[axis]
            e = self.eulers[i]
            self.add(self.kinds[i], c, self.halves[i], (fx * e[0], fy * e[1], fz * e[2]))

    @contextmanager
    def mirror(self, axis=0, about=0.0, enabled=True):
        """Everything added inside the block is also added mirrored across x_axis = about.

        Nest two blocks for four-fold symmetry (table legs); the inner copies are mirrored
        again by the outer block.
        """
        start = len(self.kinds)
        yield self
        if enabled:
            self.mirror_from(start, axis, about)

    def moved(self, offset=ZERO, yaw=0.0, scale=1.0, start=0):
        """Primitives start..end rotated by ``yaw`` about z, scaled, then shifted, in place.

        Rz(yaw) @ Rz(c) Ry(b) Rx(a) = Rz(c + yaw) Ry(b) Rx(a), so only the z angle changes.
        """
        cy, sy = math.cos(yaw), math.sin(yaw)
        for i in range(start, len(self.kinds)):
            x, y, z = self.centers[i]
            self.centers[i] = (
                scale * (cy * x - sy * y) + offset[0],
                scale * (sy * x + cy * y) + offset[1],
                scale * z + offset[2],
            )
            h = self.halves[i]
            self.halves[i] = (h[0] * scale, h[1] * scale, h[2] * scale)
            e = self.eulers[i]
            self.eulers[i] = (e[0], e[1], e[2] + yaw)
        return self

    def assembly(self) -> Assembly:
        return Assembly(
            np.array(self.kinds, dtype=np.int64),
            np.array(self.centers, dtype=np.float64).reshape(-1, 3),
            np.array(self.eulers, dtype=np.float64).reshape(-1, 3),
            np.array(self.halves, dtype=np.float64).reshape(-1, 3),
        )


# -- common sub-assemblies ------------------------------------------------------------------
def legs4(p: Parts, half_x, half_y, height, width, kind=CUBOID, z0=0.0, splay=0.0):
    """Four legs at (+-half_x, +-half_y) from z0 to z0 + height, optionally splayed outwards."""
    with p.mirror(0), p.mirror(1):
        top = (half_x, half_y, z0 + height)
        foot = (half_x + splay, half_y + splay, z0)
        if kind == CYLINDER or splay:
            p.rod(foot, top, width, kind)
        else:
            p.box((half_x, half_y, z0 + height / 2), (width, width, height))


def handle_bar(p: Parts, center, length, thick, axis=0, standoff=0.02, facing=1.0):
    """A pull handle along ``axis`` (0 = x, 2 = z) standing proud of a face normal to -y.

    ``facing`` -1 puts it on a face normal to +y.
    """
    size = [thick, thick, thick]
    size[axis] = length
    c = (center[0], center[1] - facing * (standoff + thick / 2), center[2])
    p.box(c, size)


@dataclass(frozen=True)
class Family:
    """A generator of one kind of object.

    name : registry key;  group : furniture, household, ...;  build : (rng, budget) -> Parts;
    sizes : (lo, hi) primitive counts it can reach (the sampler picks families whose range
    holds the wanted count);  weight : relative frequency among the families that can.
    """

    name: str
    group: str
    build: Callable[[np.random.Generator, int], Parts]
    sizes: tuple
    weight: float = 1.0


FAMILIES: dict[str, Family] = {}


def family(group, sizes, weight=1.0):
    """Decorator registering ``build(rng, budget) -> Parts`` under its function name."""

    def register(build):
        name = build.__name__.strip("_")
        if name in FAMILIES:
            raise ValueError(f"family {name!r} registered twice")
        FAMILIES[name] = Family(name, group, build, tuple(sizes), float(weight))
        return build

    return register


# Neighbouring repeats closer than two translation bins (2 x 2/128 of the 1.6-wide frame)
# would quantize onto the same token row.
TOKEN_PITCH = 2 * (2.0 / 128) / 1.6


def resolvable(length, extent):
    """How many evenly spaced repeats along ``length`` the tokens can still tell apart,
    for an object whose longest side is ``extent``."""
    return int(length / max(extent, 1e-9) / TOKEN_PITCH)


def fit(budget, base, per, lo, hi):
    """How many repeats of a ``per``-primitive element bring ``base`` primitives near budget."""
    return int(max(lo, min(hi, round((budget - base) / max(per, 1)))))
