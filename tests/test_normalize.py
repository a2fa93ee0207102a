"""The model frame of core.normalize: centre 0, longest side 1.6, and back.

Run: .venv/bin/python -m pytest -q tests/test_normalize.py
"""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from primitive_anything_addon.core.normalize import (TARGET_EXTENT, apply, apply_normals, normalization_matrix, turned_frame,
                                                     upright_turn)
from primitive_anything_addon.core.primitives import Assembly


def cloud(seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, (500, 3)) * [30.0, 5.0, 2.0] + [100.0, -40.0, 7.0]


def test_bbox_centred_with_longest_side_1_6():
    p = apply(normalization_matrix(cloud()), cloud())
    lo, hi = p.min(0), p.max(0)
    np.testing.assert_allclose((lo + hi) / 2, 0.0, atol=1e-12)
    assert np.isclose((hi - lo).max(), TARGET_EXTENT)
    assert TARGET_EXTENT == 1.6


def test_uniform_scale_no_rotation():
    M = normalization_matrix(cloud())
    k = M[0, 0]
    np.testing.assert_allclose(M[:3, :3], k * np.eye(3))
    np.testing.assert_allclose(M[3], [0, 0, 0, 1])


def test_inverse_returns_user_coordinates():
    p = cloud(1)
    M = normalization_matrix(p)
    np.testing.assert_allclose(apply(np.linalg.inv(M), apply(M, p)), p, atol=1e-10)


def test_custom_target():
    p = apply(normalization_matrix(cloud(), target=2.0), cloud())
    assert np.isclose((p.max(0) - p.min(0)).max(), 2.0)


def test_normals_keep_direction_and_unit_length():
    rng = np.random.default_rng(2)
    n = rng.normal(size=(100, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    M = normalization_matrix(cloud())
    np.testing.assert_allclose(apply_normals(M, n), n, atol=1e-12)  # pure scale: unchanged
    R = np.eye(4)
    R[:3, :3] = 3.0 * Rotation.random(random_state=3).as_matrix()
    out = apply_normals(R, n)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0)
    np.testing.assert_allclose(out, n @ R[:3, :3].T / 3.0, atol=1e-12)


def test_assembly_follows_the_frame():
    a = Assembly([0], [[100.0, -40.0, 7.0]], [[0.1, 0.2, 0.3]], [[30.0, 5.0, 2.0]])
    M = normalization_matrix(cloud())
    b = a.transformed(M)
    np.testing.assert_allclose(b.translation, apply(M, a.translation), atol=1e-12)
    np.testing.assert_allclose(b.scale, a.scale * M[0, 0])
    np.testing.assert_allclose(b.rotations(), a.rotations(), atol=1e-12)


@pytest.mark.parametrize(
    "points,message",
    [
        (np.zeros((0, 3)), "no points"),
        (np.zeros((4, 2)), "no points"),
        (np.array([[0.0, 0.0, np.nan], [1.0, 1.0, 1.0]]), "NaN"),
        (np.array([[0.0, 0.0, np.inf], [1.0, 1.0, 1.0]]), "NaN"),
        (np.ones((5, 3)) * 3.0, "zero size"),
    ],
)
def test_rejects_bad_input(points, message):
    with pytest.raises(ValueError, match=message):
        normalization_matrix(points)


def test_flat_geometry_is_fine():
    # A plane has zero thickness but a size: it must normalize.
    p = np.c_[np.random.default_rng(4).uniform(0, 1, (50, 2)), np.zeros(50)]
    q = apply(normalization_matrix(p), p)
    np.testing.assert_allclose(q[:, 2], 0.0)


def turned_normals(turn_deg, count=4000, seed=4):
    """Unit normals of a box's surface (its six faces by area, 1 x 0.6 x 0.4) turned about z."""
    rng = np.random.default_rng(seed)
    areas = np.array([0.24, 0.24, 0.4, 0.4, 0.6, 0.6])
    axes = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    n = axes[rng.choice(6, count, p=areas / areas.sum())]
    return n @ Rotation.from_euler("z", turn_deg, degrees=True).as_matrix().T


@pytest.mark.parametrize("turn", [30.0, -12.0, 44.0, 60.0])
def test_a_turned_box_is_turned_back_square(turn):
    back = np.degrees(upright_turn(turned_normals(turn)))
    square = (turn + back + 45.0) % 90.0 - 45.0  # what is left, up to the frame's quarter turns
    assert abs(square) < 1e-6 and abs(back) <= 45.0  # the smallest turn that does it


def test_a_square_box_or_a_round_shape_is_left_as_it_is():
    assert upright_turn(turned_normals(0.0)) == 0.0
    assert upright_turn(turned_normals(1.0)) == 0.0  # within the snap: noise on a square object
    phi = np.random.default_rng(5).uniform(0, 2 * np.pi, 5000)  # a cylinder's side, all headings
    assert upright_turn(np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], 1)) == 0.0
    assert upright_turn(np.tile([0.0, 0.0, 1.0], (10, 1))) == 0.0  # no upright face at all


def test_the_turned_frame_is_a_model_frame_of_the_turned_vertices():
    v = cloud(6)
    M = normalization_matrix(v)
    T = turned_frame(apply(M, v), np.radians(25.0))
    p = apply(T @ M, v)
    lo, hi = p.min(0), p.max(0)
    np.testing.assert_allclose((lo + hi) / 2, 0.0, atol=1e-12)
    assert np.isclose((hi - lo).max(), TARGET_EXTENT)
    R = T[:3, :3] / np.cbrt(np.linalg.det(T[:3, :3]))  # a similarity: a turn about z, scaled
    np.testing.assert_allclose(R, Rotation.from_euler("z", 25.0, degrees=True).as_matrix(), atol=1e-12)
