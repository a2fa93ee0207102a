"""Property tests of the ambiguity-free parameters in core.canonical.

Run: .venv/bin/python -m pytest -q tests/test_canonical.py
"""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from primitive_anything_addon.core.canonical import SYMMETRY_GROUPS, _permuted_scale, canonicalize
from primitive_anything_addon.core.primitives import (
    CUBOID,
    CYLINDER,
    ELLIPSOID,
    Assembly,
    inside_canonical,
    matrix_to_euler,
)

N_PRIMITIVES = 3000  # per property; a few seconds on 2 cores
POINTS_EACH = 64


def random_assembly(seed, n=N_PRIMITIVES, kind=None):
    rng = np.random.default_rng(seed)
    kinds = rng.integers(0, 3, n) if kind is None else np.full(n, kind)
    euler = Rotation.random(n, random_state=seed).as_euler("xyz")
    return Assembly(kinds, rng.uniform(-1, 1, (n, 3)), euler, rng.uniform(0.05, 1, (n, 3)))


def inside_own(assembly, points):
    """Inside test of points (n, k, 3) against their own primitive only -> (n, k) bool."""
    R = assembly.rotations()  # (n, 3, 3)
    d = points - assembly.translation[:, None, :]
    q = np.einsum("nji,nkj->nki", R, d) / assembly.scale[:, None, :]  # R^T d / s
    return inside_canonical(q, assembly.kinds[:, None])


def points_around(assembly, seed):
    """(n, k, 3) world points spread over each primitive's box grown by 30%: about half inside."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.3, 1.3, (len(assembly), POINTS_EACH, 3)) * assembly.scale[:, None, :]
    return np.einsum("nij,nkj->nki", assembly.rotations(), q) + assembly.translation[:, None, :]


def variant(assembly, G):
    """The same solid re-expressed through the symmetry G: rotation R @ G, scale permuted."""
    R = assembly.rotations() @ G
    scale = _permuted_scale(assembly.scale, G[None])[:, 0]
    return Assembly(assembly.kinds, assembly.translation, matrix_to_euler(R), scale)


# ---- The symmetry groups themselves --------------------------------------------------


@pytest.mark.parametrize("kind,size", [(CUBOID, 24), (CYLINDER, 8), (ELLIPSOID, 24)])
def test_groups_are_proper_rotation_groups(kind, size):
    G = SYMMETRY_GROUPS[kind]
    assert G.shape == (size, 3, 3)
    np.testing.assert_allclose(np.linalg.det(G), 1.0)
    np.testing.assert_allclose(np.einsum("kji,kjl->kil", G, G), np.broadcast_to(np.eye(3), G.shape), atol=1e-12)
    flat = {tuple(np.round(g).astype(int).ravel()) for g in G}
    assert len(flat) == size  # no duplicates
    products = {tuple(np.round(a @ b).astype(int).ravel()) for a in G for b in G}
    assert products == flat  # closed under composition


@pytest.mark.parametrize("kind", [CUBOID, CYLINDER, ELLIPSOID])
def test_groups_map_the_canonical_shape_onto_itself(kind):
    q = np.random.default_rng(0).uniform(-1.2, 1.2, (4000, 3))
    inside = inside_canonical(q, kind)
    for G in SYMMETRY_GROUPS[kind]:
        np.testing.assert_array_equal(inside_canonical(q @ G.T, kind), inside)


def test_cylinder_group_keeps_the_axis():
    for G in SYMMETRY_GROUPS[CYLINDER]:
        assert abs(abs(G[2, 2]) - 1.0) < 1e-12  # z stays the axis: no cap becomes a side


# ---- canonicalize -------------------------------------------------------------------


def test_solid_unchanged():
    a = random_assembly(1)
    c = canonicalize(a)
    p = points_around(a, 2)
    inside = inside_own(a, p)
    assert 0.2 < inside.mean() < 0.8  # the test points probe both sides
    np.testing.assert_array_equal(inside_own(c, p), inside)
    np.testing.assert_array_equal(c.kinds, a.kinds)
    np.testing.assert_array_equal(c.translation, a.translation)


def test_world_matrix_columns_are_a_signed_permutation_of_the_original():
    # Same solid, stated without sampling: R' diag(s') = R diag(s) G for some G in the group.
    a = random_assembly(3, 500)
    c = canonicalize(a)
    A = a.rotations() * a.scale[:, None, :]
    B = c.rotations() * c.scale[:, None, :]
    G = np.einsum("nji,njk->nik", A, B) / (a.scale[:, :, None] ** 2)  # A^T B = diag(s^2) G
    np.testing.assert_allclose(np.abs(G).sum(1), 1.0, atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(G), 1.0, atol=1e-9)


def test_idempotent():
    c = canonicalize(random_assembly(4))
    cc = canonicalize(c)
    np.testing.assert_allclose(cc.rotation, c.rotation, atol=1e-9)
    np.testing.assert_allclose(cc.scale, c.scale, atol=1e-12)


@pytest.mark.parametrize("kind", [CUBOID, CYLINDER, ELLIPSOID])
def test_all_symmetric_variants_give_the_same_parameters(kind):
    a = random_assembly(5 + kind, 1000, kind=kind)
    c = canonicalize(a)
    for G in SYMMETRY_GROUPS[kind]:
        cv = canonicalize(variant(a, G))
        np.testing.assert_allclose(cv.rotation, c.rotation, atol=1e-9)
        np.testing.assert_allclose(cv.scale, c.scale, atol=1e-12)


def test_canonical_euler_has_the_smallest_norm_among_variants():
    a = random_assembly(8, 500)
    norm = np.abs(canonicalize(a).rotation).sum(1)
    for kind, group in SYMMETRY_GROUPS.items():
        idx = a.kinds == kind
        for G in group:
            other = np.abs(matrix_to_euler(a.subset(idx).rotations() @ G)).sum(1)
            assert np.all(norm[idx] <= other + 1e-6)


@pytest.mark.parametrize("kind", [CUBOID, CYLINDER, ELLIPSOID])
def test_quarter_turns_become_unrotated(kind):
    # A box turned by a symmetry rotation is an axis-aligned box: expect zero rotation and
    # the half-extents swapped accordingly, exactly the ties real (axis-aligned) data hits.
    s = np.array([0.1, 0.2, 0.3])
    for G in SYMMETRY_GROUPS[kind]:
        a = Assembly([kind], [[0, 0, 0]], [matrix_to_euler(G)], [s])
        c = canonicalize(a)
        np.testing.assert_allclose(c.rotation[0], 0.0, atol=1e-9)
        np.testing.assert_allclose(c.scale[0], np.abs(G) @ s, atol=1e-12)


def test_canonical_angles_stay_in_range():
    c = canonicalize(random_assembly(9))
    assert np.all(np.abs(c.rotation[:, 1]) <= np.pi / 2 + 1e-12)
    assert np.all(np.abs(c.rotation[:, [0, 2]]) <= np.pi + 1e-12)


def test_does_not_modify_input_and_handles_empty():
    a = random_assembly(10, 20)
    before = a.copy()
    canonicalize(a)
    np.testing.assert_array_equal(a.rotation, before.rotation)
    np.testing.assert_array_equal(a.scale, before.scale)
    assert len(canonicalize(Assembly())) == 0
