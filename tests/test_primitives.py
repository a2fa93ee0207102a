"""Rotation convention, world matrices and the inside test of core.primitives.

Run: .venv/bin/python -m pytest -q tests/test_primitives.py
"""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from primitive_anything_addon.core.primitives import (
    CUBOID,
    CYLINDER,
    ELLIPSOID,
    KINDS,
    Assembly,
    compose_matrix,
    decompose_matrix,
    euler_to_matrix,
    inside_canonical,
    kind_index,
    matrix_to_euler,
)


def random_euler(rng, n):
    """(n, 3) angles in Blender's principal range: x, z in [-pi, pi], y in [-pi/2, pi/2]."""
    return np.stack(
        [rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi / 2, np.pi / 2, n), rng.uniform(-np.pi, np.pi, n)], 1
    )


def random_assembly(rng, n):
    kinds, scale = rng.integers(0, 3, n), rng.uniform(0.05, 1, (n, 3))
    return Assembly(kinds, rng.uniform(-1, 1, (n, 3)), random_euler(rng, n), scale)


# ---- Euler convention -------------------------------------------------------------------


def test_euler_matches_scipy_extrinsic_xyz():
    # scipy's lowercase 'xyz' is extrinsic x, then y, then z: R = Rz @ Ry @ Rx, Blender's 'XYZ'.
    rng = np.random.default_rng(0)
    e = rng.uniform(-2 * np.pi, 2 * np.pi, (500, 3))
    np.testing.assert_allclose(euler_to_matrix(e), Rotation.from_euler("xyz", e).as_matrix(), atol=1e-12)


def test_euler_is_rz_ry_rx_product():
    x, y, z = 0.3, -0.7, 1.9
    Rx = Rotation.from_euler("x", x).as_matrix()
    Ry = Rotation.from_euler("y", y).as_matrix()
    Rz = Rotation.from_euler("z", z).as_matrix()
    np.testing.assert_allclose(euler_to_matrix([x, y, z]), Rz @ Ry @ Rx, atol=1e-12)


def test_euler_broadcasts_leading_dimensions():
    e = np.random.default_rng(1).normal(size=(4, 5, 3))
    R = euler_to_matrix(e)
    assert R.shape == (4, 5, 3, 3)
    np.testing.assert_allclose(R[2, 3], euler_to_matrix(e[2, 3]))


def test_matrix_to_euler_round_trip_random_rotations():
    R = Rotation.random(2000, random_state=2).as_matrix()
    e = matrix_to_euler(R)
    np.testing.assert_allclose(euler_to_matrix(e), R, atol=1e-10)
    assert np.all(np.abs(e[:, 1]) <= np.pi / 2 + 1e-12)
    assert np.all(np.abs(e[:, [0, 2]]) <= np.pi + 1e-12)


def test_matrix_to_euler_recovers_principal_angles():
    e = random_euler(np.random.default_rng(3), 2000) * 0.999  # stay off the range's edges
    np.testing.assert_allclose(matrix_to_euler(euler_to_matrix(e)), e, atol=1e-9)


@pytest.mark.parametrize("y", [np.pi / 2, -np.pi / 2])
def test_matrix_to_euler_gimbal_lock(y):
    rng = np.random.default_rng(4)
    n = 200
    e = np.stack([rng.uniform(-np.pi, np.pi, n), np.full(n, y), rng.uniform(-np.pi, np.pi, n)], 1)
    R = euler_to_matrix(e)
    back = matrix_to_euler(R)
    assert np.all(np.isfinite(back))
    np.testing.assert_allclose(back[:, 0], 0.0, atol=1e-12)  # the documented choice: x = 0
    np.testing.assert_allclose(back[:, 1], y, atol=1e-7)
    np.testing.assert_allclose(euler_to_matrix(back), R, atol=1e-9)


def test_matrix_to_euler_tolerates_rounding_past_one():
    R = euler_to_matrix([0.2, np.pi / 2, 0.1])
    R[2, 0] = -1.0 - 1e-15  # arcsin would be NaN without the clip
    assert np.all(np.isfinite(matrix_to_euler(R)))


# ---- World matrices ---------------------------------------------------------------------


def test_compose_matrix_is_t_r_diag_s():
    rng = np.random.default_rng(5)
    t, r, s = rng.normal(size=3), rng.normal(size=3), rng.uniform(0.1, 2, 3)
    M = compose_matrix(t, r, s)
    q = rng.normal(size=(50, 3))
    expected = (euler_to_matrix(r) @ (q * s).T).T + t
    got = (M @ np.c_[q, np.ones(50)].T).T
    np.testing.assert_allclose(got[:, :3], expected, atol=1e-12)
    np.testing.assert_allclose(got[:, 3], 1.0)


def test_decompose_inverts_compose():
    rng = np.random.default_rng(6)
    a = random_assembly(rng, 500)
    t, r, s = decompose_matrix(a.matrices())
    np.testing.assert_allclose(t, a.translation, atol=1e-12)
    np.testing.assert_allclose(s, a.scale, atol=1e-12)
    np.testing.assert_allclose(euler_to_matrix(r), a.rotations(), atol=1e-9)


def test_decompose_folds_reflection_into_same_solid():
    rng = np.random.default_rng(7)
    a = random_assembly(rng, 60)
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    M = a.matrices() @ mirror  # a mirrored canonical shape is the same symmetric solid
    t, r, s = decompose_matrix(M)
    b = Assembly(a.kinds, t, r, s)
    assert np.all(np.linalg.det(b.rotations()) > 0)
    p = rng.uniform(-2, 2, (3000, 3))
    np.testing.assert_array_equal(b.contains(p), a.contains(p))


# ---- Assembly ---------------------------------------------------------------------------


def test_assembly_shapes_and_defaults():
    empty = Assembly()
    assert len(empty) == 0 and empty.translation.shape == (0, 3)
    a = Assembly([1], [0, 0, 0], [0, 0, 0], [1, 2, 3])  # flat input is reshaped
    assert a.kinds.dtype == np.int64 and a.scale.shape == (1, 3)
    assert a.matrices().shape == (1, 4, 4)


def test_subset_copy_and_concatenate():
    a = random_assembly(np.random.default_rng(8), 5)
    c = a.copy()
    c.translation[0] += 1.0
    assert not np.allclose(c.translation[0], a.translation[0])  # a deep copy
    joined = Assembly.concatenate([a.subset([0, 1]), a.subset([2, 3, 4])])
    np.testing.assert_array_equal(joined.kinds, a.kinds)
    np.testing.assert_array_equal(joined.scale, a.scale)
    assert len(Assembly.concatenate([])) == 0


def test_transformed_moves_the_solid():
    rng = np.random.default_rng(9)
    a = random_assembly(rng, 20)
    M = np.eye(4)
    M[:3, :3] = 0.7 * Rotation.random(random_state=10).as_matrix()
    M[:3, 3] = [0.3, -0.2, 0.5]
    b = a.transformed(M)
    p = rng.uniform(-2, 2, (2000, 3))
    moved = p @ M[:3, :3].T + M[:3, 3]
    np.testing.assert_array_equal(b.contains(moved), a.contains(p))


def test_to_local_inverts_world_matrix():
    rng = np.random.default_rng(11)
    a = random_assembly(rng, 4)
    q = rng.uniform(-1, 1, (30, 3))
    world = np.einsum("nij,mj->mni", a.matrices(), np.c_[q, np.ones(30)])[..., :3]  # (m, n, 3)
    for i in range(len(a)):
        np.testing.assert_allclose(a.to_local(world[:, i])[:, i], q, atol=1e-10)


# ---- Inside test ------------------------------------------------------------------------


def test_inside_canonical_shapes():
    q = np.array(
        [
            [0.99, 0.99, 0.99],  # cube corner: only the cube
            [0.7, 0.7, 0.99],  # r^2 = 0.98 near a cap: cube and cylinder
            [0.5, 0.5, 0.5],  # everything
            [1.01, 0.0, 0.0],  # outside everything
            [1.0, 0.0, 0.0],  # on the surface counts as inside
        ]
    )
    expect = {
        CUBOID: [True, True, True, False, True],
        CYLINDER: [False, True, True, False, True],
        ELLIPSOID: [False, False, True, False, True],
    }
    for kind, want in expect.items():
        np.testing.assert_array_equal(inside_canonical(q, kind), want)


def test_contains_margin_grows_shape():
    a = Assembly([CUBOID], [[0, 0, 0]], [[0, 0, 0]], [[1, 1, 1]])
    p = np.array([[1.05, 0, 0]])
    assert not a.contains(p)[0, 0]
    assert a.contains(p, margin=0.1)[0, 0]


def test_contains_uses_rotation_and_scale():
    # A 2 x 0.2 x 0.2 bar turned 90 degrees about z lies along y.
    a = Assembly([CUBOID], [[0, 0, 0]], [[0, 0, np.pi / 2]], [[1.0, 0.1, 0.1]])
    assert a.contains(np.array([[0.0, 0.9, 0.0]]))[0, 0]
    assert not a.contains(np.array([[0.9, 0.0, 0.0]]))[0, 0]


def test_kind_index():
    assert [kind_index(k) for k in KINDS] == [0, 1, 2]
    with pytest.raises(ValueError, match="unknown primitive kind 'cone'"):
        kind_index("cone")
