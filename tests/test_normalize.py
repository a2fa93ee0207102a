"""The model frame of core.normalize: centre 0, longest side 1.6, and back.

Run: .venv/bin/python -m pytest -q tests/test_normalize.py
"""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from primitive_anything_addon.core.normalize import TARGET_EXTENT, apply, apply_normals, normalization_matrix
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
