"""Pose an object and bring it into the tokenizer's frame.

Objects are built upright (z up); most samples only turn about z, as scanned and modelled
objects usually stand, and a few get an arbitrary orientation.  The frame is the exact
bounding box of the union (from the primitives' analytic bounds, the same box a mesh of
the assembly would have): centre at 0, longest side 1.6 (core.normalize).
"""
from __future__ import annotations

import math

import numpy as np

from primitive_anything_addon.core.normalize import normalization_matrix
from primitive_anything_addon.core.primitives import Assembly, exact_bounds
from primitive_anything_addon.core.tokenizer import SCALE_RANGE, SCALE_STEP

ARBITRARY_P = 0.12  # share of samples in an arbitrary orientation rather than upright
# A half-extent must stay inside the last scale bin or it would be clipped on encoding; a
# part lying along the frame's diagonal can reach 0.8 * sqrt(3) > 1.
SCALE_LIMIT = SCALE_RANGE[1] - SCALE_STEP / 2
POSE_TRIES = 4


def rotation_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def random_rotation(rng):
    """A uniformly random rotation matrix (from a normalized Gaussian quaternion)."""
    w, x, y, z = rng.normal(size=4)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def normalizing(assembly: Assembly):
    """4x4 similarity (a uniform scale and a shift) that centres the assembly's exact bounds, longest side 1.6."""
    lo, hi = exact_bounds(assembly)
    return normalization_matrix(np.stack([lo.min(0), hi.max(0)]))


def normalized(assembly: Assembly, M=None) -> Assembly:
    """The assembly scaled and shifted so its exact bounds are centred, longest side 1.6
    (M: its ``normalizing`` matrix, when at hand)."""
    M = normalizing(assembly) if M is None else M
    k = M[0, 0]  # a uniform scale: the rotation is untouched
    return Assembly(assembly.kinds, assembly.translation * k + M[:3, 3], assembly.rotation, assembly.scale * k)


def rotated(assembly: Assembly, R) -> Assembly:
    M = np.eye(4)
    M[:3, :3] = R
    return assembly.transformed(M)


def pose(assembly: Assembly, rng, arbitrary_p=ARBITRARY_P):
    """A posed, normalized copy, or None when no tried pose keeps every scale encodable.

    Tries the drawn pose, then fresh turns about z; upright assemblies built from
    axis-aligned parts always pass at some turn.
    """
    arbitrary = rng.random() < arbitrary_p
    for attempt in range(POSE_TRIES):
        R = random_rotation(rng) if arbitrary and attempt == 0 else rotation_z(rng.uniform(0, 2 * math.pi))
        a = normalized(rotated(assembly, R))
        if a.scale.max() <= SCALE_LIMIT:
            return a
    a = normalized(assembly)  # unturned: the builder's own axes
    return a if a.scale.max() <= SCALE_LIMIT else None
