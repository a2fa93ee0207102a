"""Ambiguity-free parameters: one (rotation, scale) per solid.

A box rotated by 90 degrees about z with its x and y half-extents swapped is the same
solid.  Left alone, a model would have to learn an arbitrary choice between such twins
(the paper's ablation: this matters more than anything else).  For each kind we list
the rotations G that map its canonical shape onto itself; (R, s) and (R @ G, s permuted
by G) give the same solid.  Among those we keep the one whose Euler vector has the
smallest L1 norm, breaking ties by a fixed lexicographic rule.
"""
from __future__ import annotations

import itertools

import numpy as np

from .primitives import CUBOID, CYLINDER, ELLIPSOID, Assembly, euler_to_matrix, matrix_to_euler

TIE_DECIMALS = 6  # Euler norms closer than 1e-6 rad are ties


def _signed_permutation_rotations():
    """The 24 proper rotations of the cube: signed permutation matrices with det +1."""
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            G = np.zeros((3, 3))
            G[perm, range(3)] = signs  # column j is +-e_perm[j]
            if np.linalg.det(G) > 0:
                out.append(G)
    return np.array(out)


def _cylinder_rotations():
    """The 8 rotations keeping the canonical cylinder: Rz(k*90) x {I, Rx(180)}."""
    out = []
    for k in range(4):
        Rz = np.round(euler_to_matrix([0.0, 0.0, k * np.pi / 2]))
        for flip in (False, True):
            Rx = np.diag([1.0, -1.0, -1.0]) if flip else np.eye(3)
            out.append(Rz @ Rx)
    return np.array(out)


SYMMETRY_GROUPS = {
    CUBOID: _signed_permutation_rotations(),
    CYLINDER: _cylinder_rotations(),
    ELLIPSOID: _signed_permutation_rotations(),
}


def _permuted_scale(scale, G):
    """Scale after re-expressing diag(s) through G: s'_j = s_i where G maps axis j to axis i.

    R diag(s) = (R G) (G^T diag(s) G) and G^T diag(s) G = diag(|G|^T s) for signed permutations.
    scale (n, 3), G (k, 3, 3) -> (n, k, 3)
    """
    return np.einsum("kij,ni->nkj", np.abs(G), scale)


def canonicalize(assembly: Assembly) -> Assembly:
    """The equivalent assembly with ambiguity-free (rotation, scale) per primitive."""
    out = assembly.copy()
    R = assembly.rotations()
    for kind, G in SYMMETRY_GROUPS.items():
        idx = np.flatnonzero(assembly.kinds == kind)
        if len(idx) == 0:
            continue
        RG = np.einsum("nab,kbc->nkac", R[idx], G)  # (n, k, 3, 3)
        euler = matrix_to_euler(RG)  # (n, k, 3)
        # Keys, least significant first for lexsort: prefer small |r| then positive z, y, x.
        norm = np.round(np.abs(euler).sum(-1), TIE_DECIMALS)
        e = np.round(euler, TIE_DECIMALS)
        best = np.lexsort((-e[..., 0], -e[..., 1], -e[..., 2], norm), axis=-1)[:, 0]
        rows = np.arange(len(idx))
        out.rotation[idx] = euler[rows, best]
        out.scale[idx] = _permuted_scale(assembly.scale[idx], G)[rows, best]
    return out
