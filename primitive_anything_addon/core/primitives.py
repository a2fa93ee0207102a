"""Primitive schema: the one source of truth for kinds, rotations and world matrices.

A primitive is (kind, translation t, rotation r, scale s) applied to a canonical shape
that fills [-1, 1]^3, exactly like Blender's defaults:

    cuboid     primitive_cube_add(size=2)
    cylinder   primitive_cylinder_add(radius=1, depth=2)   (elliptical once scaled, axis z)
    ellipsoid  primitive_uv_sphere_add(radius=1)

so that an object's scale equals the half-extents.  The world matrix is
T(t) @ R(r) @ diag(s).

Rotation convention (EULER_ORDER): Blender's rotation_mode 'XYZ', i.e. extrinsic
x, then y, then z:  R = Rz(r_z) @ Ry(r_y) @ Rx(r_x)  (scipy: Rotation.from_euler('xyz')).
Angles are radians; r_x, r_z in [-pi, pi], r_y in [-pi/2, pi/2].

An assembly is stored as a struct of arrays (``Assembly``) so that every operation over
many primitives stays vectorised.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

KINDS = ("cuboid", "cylinder", "ellipsoid")
KIND_INDEX = {name: i for i, name in enumerate(KINDS)}
CUBOID, CYLINDER, ELLIPSOID = 0, 1, 2

EULER_ORDER = "XYZ"  # Blender rotation_mode; R = Rz @ Ry @ Rx
MIN_SCALE = 1e-4  # half-extent floor: a zero scale has no volume and no inverse


def euler_to_matrix(euler):
    """Rotation matrices from Blender 'XYZ' Euler angles.

    euler : (..., 3) float, radians
    returns (..., 3, 3) float, R = Rz @ Ry @ Rx
    """
    e = np.asarray(euler, dtype=np.float64)
    cx, cy, cz = np.cos(e[..., 0]), np.cos(e[..., 1]), np.cos(e[..., 2])
    sx, sy, sz = np.sin(e[..., 0]), np.sin(e[..., 1]), np.sin(e[..., 2])
    R = np.empty(e.shape[:-1] + (3, 3))
    R[..., 0, 0] = cz * cy
    R[..., 0, 1] = cz * sy * sx - sz * cx
    R[..., 0, 2] = cz * sy * cx + sz * sx
    R[..., 1, 0] = sz * cy
    R[..., 1, 1] = sz * sy * sx + cz * cx
    R[..., 1, 2] = sz * sy * cx - cz * sx
    R[..., 2, 0] = -sy
    R[..., 2, 1] = cy * sx
    R[..., 2, 2] = cy * cx
    return R


def matrix_to_euler(R):
    """Inverse of ``euler_to_matrix`` for proper rotations.

    R : (..., 3, 3) float
    returns (..., 3) float radians; r_y in [-pi/2, pi/2].  At gimbal lock
    (|r_y| = pi/2) r_x is set to 0 and the whole turn goes to r_z.
    """
    R = np.asarray(R, dtype=np.float64)
    sy = np.clip(-R[..., 2, 0], -1.0, 1.0)
    y = np.arcsin(sy)
    cy = np.sqrt(R[..., 2, 1] ** 2 + R[..., 2, 2] ** 2)
    locked = cy < 1e-9
    x = np.where(locked, 0.0, np.arctan2(R[..., 2, 1], R[..., 2, 2]))
    z = np.where(locked, np.arctan2(-R[..., 0, 1], R[..., 1, 1]), np.arctan2(R[..., 1, 0], R[..., 0, 0]))
    return np.stack([x, y, z], axis=-1)


def compose_matrix(translation, rotation, scale):
    """World matrices T @ R @ diag(s).  (..., 3) x3 -> (..., 4, 4)."""
    t = np.asarray(translation, dtype=np.float64)
    R = euler_to_matrix(rotation)
    s = np.asarray(scale, dtype=np.float64)
    M = np.zeros(t.shape[:-1] + (4, 4))
    M[..., :3, :3] = R * s[..., None, :]
    M[..., :3, 3] = t
    M[..., 3, 3] = 1.0
    return M


def decompose_matrix(M):
    """(…, 4, 4) affine without shear -> translation, Euler rotation, positive scale.

    A reflection (negative determinant) is folded into the scale's sign and then into
    the rotation by a half turn; the canonical shapes are symmetric, so the solid is kept.
    """
    M = np.asarray(M, dtype=np.float64)
    t = M[..., :3, 3].copy()
    A = M[..., :3, :3]
    s = np.linalg.norm(A, axis=-2)
    R = A / np.maximum(s, 1e-12)[..., None, :]
    flip = np.linalg.det(R) < 0
    R = np.where(flip[..., None, None], R * np.array([1.0, 1.0, -1.0]), R)
    return t, matrix_to_euler(R), s


@dataclass
class Assembly:
    """A set of primitives as parallel arrays.

    kinds : (n,) int       index into KINDS
    translation : (n, 3) float
    rotation : (n, 3) float  Euler 'XYZ', radians
    scale : (n, 3) float     half-extents, > 0
    """

    kinds: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    translation: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    rotation: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    scale: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    def __post_init__(self):
        self.kinds = np.asarray(self.kinds, dtype=np.int64).reshape(-1)
        n = len(self.kinds)
        self.translation = np.asarray(self.translation, dtype=np.float64).reshape(n, 3)
        self.rotation = np.asarray(self.rotation, dtype=np.float64).reshape(n, 3)
        self.scale = np.asarray(self.scale, dtype=np.float64).reshape(n, 3)

    def __len__(self):
        return len(self.kinds)

    def subset(self, index):
        return Assembly(self.kinds[index], self.translation[index], self.rotation[index], self.scale[index])

    def copy(self):
        return self.subset(np.arange(len(self)))

    @staticmethod
    def concatenate(parts):
        parts = list(parts)
        if not parts:
            return Assembly()
        return Assembly(
            np.concatenate([p.kinds for p in parts]),
            np.concatenate([p.translation for p in parts]),
            np.concatenate([p.rotation for p in parts]),
            np.concatenate([p.scale for p in parts]),
        )

    def rotations(self):
        """(n, 3, 3) rotation matrices."""
        return euler_to_matrix(self.rotation)

    def matrices(self):
        """(n, 4, 4) world matrices, canonical shape -> world."""
        return compose_matrix(self.translation, self.rotation, self.scale)

    def transformed(self, M):
        """The assembly under a similarity transform M (4x4: rotation * uniform scale + shift)."""
        t, r, s = decompose_matrix(np.asarray(M, dtype=np.float64) @ self.matrices())
        return Assembly(self.kinds.copy(), t, r, s)

    def to_local(self, points):
        """Points in each primitive's canonical frame.  points (m, 3) -> (m, n, 3)."""
        R = self.rotations()  # (n, 3, 3)
        d = np.asarray(points, dtype=np.float64)[:, None, :] - self.translation[None]  # (m, n, 3)
        local = np.einsum("nji,mnj->mni", R, d)  # R^T d
        return local / np.maximum(self.scale, MIN_SCALE)[None]

    def contains(self, points, margin=0.0):
        """Inside-or-on test of every point against every primitive.

        points : (m, 3) float;  margin : float, grows each canonical shape by this fraction
        returns (m, n) bool
        """
        q = self.to_local(points)
        return inside_canonical(q, self.kinds[None, :], margin)


def inside_canonical(q, kinds, margin=0.0):
    """Canonical-frame inside test.  q (..., 3), kinds broadcastable to q[..., 0]."""
    lim = 1.0 + margin
    box = np.max(np.abs(q), axis=-1) <= lim
    radial = q[..., 0] ** 2 + q[..., 1] ** 2
    cyl = (radial <= lim * lim) & (np.abs(q[..., 2]) <= lim)
    ell = (radial + q[..., 2] ** 2) <= lim * lim
    return np.where(kinds == CUBOID, box, np.where(kinds == CYLINDER, cyl, ell))


def exact_bounds(assembly: Assembly, rotations=None):
    """Tight world-space axis-aligned bounds of each primitive.

    rotations : optional (n, 3, 3) float, ``assembly.rotations()`` when already at hand
    returns lo, hi : (n, 3) float
    A box reaches sum_j |R_ij| s_j along world axis i, an ellipsoid |R_i. * s|, and an
    elliptical cylinder its cap ellipse |(R_i0 s_0, R_i1 s_1)| plus its half-height |R_i2| s_2.
    """
    R = assembly.rotations() if rotations is None else rotations
    A = R * assembly.scale[:, None, :]  # (n, 3, 3) columns = scaled local axes
    box = np.abs(A).sum(-1)
    ell = np.sqrt((A * A).sum(-1))
    cyl = np.sqrt((A[..., :2] ** 2).sum(-1)) + np.abs(A[..., 2])
    k = assembly.kinds[:, None]
    half = np.where(k == CUBOID, box, np.where(k == CYLINDER, cyl, ell))
    return assembly.translation - half, assembly.translation + half


def kind_index(name):
    """'cuboid' -> 0, with a clear error for unknown names."""
    try:
        return KIND_INDEX[name]
    except KeyError:
        raise ValueError(f"unknown primitive kind {name!r}; expected one of {', '.join(KINDS)}") from None


def count_text(n, noun="primitive"):
    """'1 primitive', '5 primitives' (or another noun): for the messages users read."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"
