"""Scores of core.metrics on hand-computed cases.

Run: .venv/bin/python -m pytest -q tests/test_metrics.py
"""
import doctest
import itertools

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from primitive_anything_addon.core import metrics
from primitive_anything_addon.core.metrics import (
    chamfer,
    contingency,
    emd,
    hausdorff,
    nearest,
    nearest_primitive,
    occupied_voxels,
    rand_index,
    score,
    segmentation_covering,
    segmentation_scores,
    variation_of_information,
    visible_surface_points,
    voxel_iou,
)
from primitive_anything_addon.core.normalize import apply, normalization_matrix
from primitive_anything_addon.core.primitives import CUBOID, CYLINDER, ELLIPSOID, Assembly
from primitive_anything_addon.core.sampling import sample_mesh_surface, sample_primitives, sample_union_surface


def grid(spacing=1.0, n=4):
    """(n^3, 3) lattice points: nearest neighbours are unambiguous for shifts < spacing / 2."""
    r = np.arange(n) * spacing
    return np.stack(np.meshgrid(r, r, r, indexing="ij"), -1).reshape(-1, 3)


def test_module_doctest():
    result = doctest.testmod(metrics)
    assert result.attempted > 0 and result.failed == 0


# ---- Point-cloud distances --------------------------------------------------------------


def test_identical_clouds_score_zero():
    p = np.random.default_rng(0).uniform(-0.8, 0.8, (1000, 3))  # EMD uses all 1,000
    assert chamfer(p, p) == 0.0
    assert hausdorff(p, p) == 0.0
    assert emd(p, p[::-1].copy(), seed=1) == pytest.approx(0.0, abs=1e-12)  # order does not matter
    assert voxel_iou(p, p) == 1.0


def test_shifted_cloud_gives_the_shift():
    a = grid()
    shift = np.array([0.06, 0.08, 0.0])  # length 0.1
    b = a + shift
    assert chamfer(a, b) == pytest.approx(0.2)  # 0.1 each way, both directions summed
    assert hausdorff(a, b) == pytest.approx(0.1)
    assert emd(a, b, seed=0) == pytest.approx(0.1)


def test_one_way_terms_by_hand():
    a = np.array([[0.0, 0, 0]])
    b = np.array([[0.0, 0, 0], [1.0, 0, 0], [3.0, 0, 0]])
    # a -> b: 0;  b -> a: mean(0, 1, 3) = 4/3
    assert chamfer(a, b) == pytest.approx(4 / 3)
    assert chamfer(b, a) == pytest.approx(4 / 3)
    assert hausdorff(a, b) == pytest.approx(3.0)


def test_emd_is_one_to_one():
    # Nearest neighbours would pair both of b's points with a[0]; a matching cannot.
    a = np.array([[0.0, 0, 0], [10.0, 0, 0]])
    b = np.array([[0.0, 0, 0], [0.5, 0, 0]])
    assert emd(a, b) == pytest.approx((0.0 + 9.5) / 2)
    assert chamfer(a, b) < emd(a, b) * 2


def test_emd_subsamples_and_is_seeded():
    rng = np.random.default_rng(2)
    a, b = rng.uniform(size=(3000, 3)), rng.uniform(size=(2500, 3))
    assert emd(a, b, seed=5) == emd(a, b, seed=5)
    assert emd(a, b, seed=5) != emd(a, b, seed=6)
    assert emd(a[:10], b, count=1000) > 0  # a small cloud caps the subset size


def test_nearest_numpy_fallback_matches_kdtree():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(3000, 3)), rng.normal(size=(1700, 3))
    i_np, d_np = metrics.brute_force_nearest(a, b)  # fit.nearest, the fallback without SciPy
    d_kd, i_kd = cKDTree(b).query(a)
    np.testing.assert_allclose(d_np, d_kd, atol=1e-12)
    np.testing.assert_array_equal(i_np, i_kd)
    d, i = nearest(a, b)
    np.testing.assert_allclose(d, d_kd)


def test_bad_clouds_raise():
    with pytest.raises(ValueError, match="non-empty"):
        chamfer(np.zeros((0, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"\(n, 3\)"):
        hausdorff(np.zeros((4, 2)), np.zeros((4, 3)))


# ---- Voxel IoU --------------------------------------------------------------------------


def test_voxel_iou_by_hand():
    step = 1.6 / 32
    c = -0.8 + step / 2  # the first voxel's centre
    a = np.array([[c, c, c], [c + step, c, c]])  # two voxels
    b = np.array([[c, c, c], [c + 0.1 * step, c, c]])  # one voxel, twice
    assert voxel_iou(a, b) == pytest.approx(0.5)
    assert voxel_iou(a, a + [0.0, 0.0, 3 * step]) == 0.0


def test_voxels_drop_outside_points_and_keep_the_upper_face():
    assert len(occupied_voxels([[0.9, 0.0, 0.0], [-0.81, 0.0, 0.0]])) == 0
    assert occupied_voxels([[0.8, 0.8, 0.8]]).tolist() == [32**3 - 1]
    assert occupied_voxels([[-0.8, -0.8, -0.8]]).tolist() == [0]
    assert voxel_iou([[2.0, 0, 0]], [[3.0, 0, 0]]) == 0.0  # nothing to compare


# ---- Segmentation -----------------------------------------------------------------------


def brute_force_rand_index(a, b):
    pairs = list(itertools.combinations(range(len(a)), 2))
    return np.mean([(a[i] == a[j]) == (b[i] == b[j]) for i, j in pairs])


def brute_force_voi(a, b):
    """H(A|B) + H(B|A) in bits from explicit conditional distributions."""
    a, b = np.asarray(a), np.asarray(b)

    def conditional_entropy(x, given):
        h = 0.0
        for g in np.unique(given):
            sub = x[given == g]
            p = np.unique(sub, return_counts=True)[1] / len(sub)
            h += len(sub) / len(x) * -(p * np.log2(p)).sum()
        return h

    return conditional_entropy(a, b) + conditional_entropy(b, a)


def test_identical_labelings():
    a = np.array([3, 3, 1, 1, 1, 7])
    relabelled = np.array([0, 0, 5, 5, 5, 2])  # same partition, other names
    for b in (a, relabelled):
        assert rand_index(a, b) == 1.0
        assert variation_of_information(a, b) == 0.0
        assert segmentation_covering(a, b) == 1.0


def test_two_halves_against_one_region():
    a = [0, 0, 1, 1]
    b = [0, 0, 0, 0]
    assert rand_index(a, b) == pytest.approx(2 / 6)  # only the two within-half pairs agree
    assert variation_of_information(a, b) == pytest.approx(1.0)  # one bit: which half
    assert segmentation_covering(a, b) == pytest.approx(0.5)  # each half has IoU 2/4
    assert segmentation_covering(b, a) == pytest.approx(0.5)  # the whole has IoU 2/4 at best


def test_covering_is_not_symmetric():
    true = [0, 0, 0, 0, 1, 1]
    pred = [0, 0, 1, 1, 2, 2]
    # true region {0..3}: best IoU 2/4; {4, 5}: 1.  (4 * 0.5 + 2 * 1) / 6
    assert segmentation_covering(true, pred) == pytest.approx(4 / 6)
    # pred regions {0,1}: 2/4, {2,3}: 2/4, {4,5}: 1.  (2 * 0.5 + 2 * 0.5 + 2 * 1) / 6
    assert segmentation_covering(pred, true) == pytest.approx(4 / 6)
    true, pred = [0, 0, 0, 1], [0, 1, 2, 3]
    assert segmentation_covering(true, pred) == pytest.approx((3 * 1 / 3 + 1) / 4)
    assert segmentation_covering(pred, true) == pytest.approx((3 * 1 / 3 + 1) / 4)
    assert segmentation_covering([0, 0, 1, 1], [0, 0, 0, 1]) == pytest.approx((2 * 2 / 3 + 2 * 1 / 2) / 4)
    assert segmentation_covering([0, 0, 0, 1], [0, 0, 1, 1]) == pytest.approx((3 * 2 / 3 + 1 * 1 / 2) / 4)


def test_random_labelings_against_brute_force():
    rng = np.random.default_rng(4)
    for _ in range(5):
        a, b = rng.integers(0, 4, 60), rng.integers(0, 3, 60)
        assert rand_index(a, b) == pytest.approx(brute_force_rand_index(a, b))
        assert variation_of_information(a, b) == pytest.approx(brute_force_voi(a, b))
        assert variation_of_information(a, b) == pytest.approx(variation_of_information(b, a))


def test_contingency_and_bad_labelings():
    np.testing.assert_array_equal(contingency([5, 5, 9], [1, 2, 2]), [[1, 1], [0, 1]])
    with pytest.raises(ValueError, match="equal length"):
        rand_index([0, 1], [0, 1, 2])
    assert rand_index([4], [2]) == 1.0


def separated_parts():
    """Three primitives far apart: every surface point has one obviously nearest part."""
    return Assembly(
        [CUBOID, CYLINDER, ELLIPSOID],
        [[-0.5, 0, 0], [0, 0.5, 0], [0.5, 0, 0.2]],
        [[0, 0, 0], [0.3, 0, 0], [0, 0.2, 0.4]],
        [[0.2, 0.1, 0.1], [0.1, 0.1, 0.2], [0.15, 0.1, 0.05]],
    )


def test_nearest_primitive_labels_separated_parts():
    a = separated_parts()
    p, _, owner = sample_primitives(a, 3000, seed=5)
    np.testing.assert_array_equal(nearest_primitive(p, a, seed=6), owner)


def test_nearest_primitive_reaches_a_tiny_part():
    a = Assembly([CUBOID, CUBOID], [[0, 0, 0], [0.7, 0, 0]], np.zeros((2, 3)), [[0.5, 0.5, 0.5], [0.01, 0.01, 0.01]])
    assert nearest_primitive([[0.7, 0.0, 0.012]], a)[0] == 1


def test_segmentation_scores_of_the_truth_and_of_a_merge():
    a = separated_parts()
    p, _, owner = sample_primitives(a, 3000, seed=7)
    perfect = segmentation_scores(p, owner, a.subset([2, 0, 1]), seed=8)  # order is irrelevant
    assert perfect == {"rand_index": 1.0, "variation_of_information": 0.0, "segmentation_covering": 1.0}
    merged = segmentation_scores(p, np.where(owner == 2, 0, owner), a, seed=8)
    assert merged["rand_index"] < 1.0 and merged["variation_of_information"] > 0.0
    assert merged["segmentation_covering"] < 1.0


# ---- Visible surface and score ----------------------------------------------------------


def overlapping_boxes_mesh():
    """A 2 x 2 x 2 box, a 1 x 1 x 1 box poking out of its +x face, a box buried in the middle."""
    big = trimesh.creation.box(extents=(2, 2, 2))
    side = trimesh.creation.box(extents=(1, 1, 1))
    side.apply_translation([0.9, 0, 0])
    buried = trimesh.creation.box(extents=(0.5, 0.5, 0.5))
    mesh = trimesh.util.concatenate([big, side, buried])
    parts = Assembly([CUBOID] * 3, [[0, 0, 0], [0.9, 0, 0], [0, 0, 0]], np.zeros((3, 3)),
                     [[1, 1, 1], [0.5, 0.5, 0.5], [0.25, 0.25, 0.25]])
    return mesh, parts


def test_visible_points_skip_buried_faces():
    mesh, parts = overlapping_boxes_mesh()
    p, n = visible_surface_points(mesh.vertices, mesh.faces, 5000, seed=9)
    assert p.shape == (5000, 3) and n.shape == (5000, 3)
    assert not parts.contains(p, margin=-1e-3).any()  # nothing strictly inside any part
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
    assert np.any(np.abs(p[:, 0] - 1.4) < 1e-9)  # the poking box's outer face is kept


def test_visible_points_far_from_the_origin():
    # Embree works in float32: the rays' start offset must grow with the coordinates.
    mesh, parts = overlapping_boxes_mesh()
    shift = np.array([1000.0, -2000.0, 500.0])
    p, _ = visible_surface_points(mesh.vertices + shift, mesh.faces, 3000, seed=9)
    assert not parts.contains(p - shift, margin=-1e-3).any()
    assert np.any(np.abs(p[:, 0] - shift[0] - 1.4) < 1e-6)


def test_visibility_of_open_closed_and_buried_surfaces():
    directions = metrics.random_directions(64, seed=10)
    quad = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]])
    p, n = sample_mesh_surface(quad.vertices, quad.faces, 500, seed=10)
    assert metrics.visible_from_outside(quad, p, n, directions).all()  # seen from both sides
    assert metrics.visible_from_outside(quad, p, -n, directions).all()
    mesh, _ = overlapping_boxes_mesh()
    p, n = sample_mesh_surface(mesh.vertices, mesh.faces, 4000, seed=11)
    seen = metrics.visible_from_outside(mesh, p, n, directions)
    buried = np.abs(p).max(1) <= 0.25 + 1e-9  # on the small box in the middle
    assert buried.sum() > 50 and not seen[buried].any()
    outer = np.abs(np.abs(p[:, 1:]).max(1) - 1) < 1e-9  # the big box's four side faces
    assert seen[outer].all()


def test_visible_points_are_seeded():
    mesh, _ = overlapping_boxes_mesh()
    first = visible_surface_points(mesh.vertices, mesh.faces, 300, seed=11)
    again = visible_surface_points(mesh.vertices, mesh.faces, 300, seed=11)
    np.testing.assert_array_equal(first[0], again[0])


def normalized_chair():
    a = Assembly(
        [CUBOID, CYLINDER, CYLINDER, CUBOID],
        [[0, 0, 0.35], [-0.3, -0.3, 0.15], [0.3, 0.3, 0.15], [0, 0.37, 0.6]],
        np.zeros((4, 3)),
        [[0.4, 0.4, 0.05], [0.05, 0.05, 0.15], [0.05, 0.05, 0.15], [0.4, 0.03, 0.2]],
    )
    p = sample_union_surface(a, 10_000, seed=12)[0]
    return a.transformed(normalization_matrix(p)), apply(normalization_matrix(p), p)


def test_score_of_the_truth_is_at_the_sampling_floor():
    a, reference = normalized_chair()
    s = score(reference, a, seed=13)
    assert set(s) == {"chamfer", "hausdorff", "emd", "voxel_iou"}
    assert all(isinstance(v, float) for v in s.values())
    # Measured: chamfer 0.031, hausdorff 0.054, emd 0.08-0.10, voxel IoU 0.86 (sampling noise).
    assert s["chamfer"] < 0.04 and s["hausdorff"] < 0.08 and s["voxel_iou"] > 0.8 and s["emd"] < 0.12
    assert score(reference, a, seed=13) == s  # seeded


def test_score_degrades_when_the_prediction_moves():
    a, reference = normalized_chair()
    moved = a.copy()
    moved.translation += [0.0, 0.0, 0.1]
    good, bad = score(reference, a, seed=14), score(reference, moved, seed=14)
    assert bad["chamfer"] > good["chamfer"] + 0.05  # measured 0.118 against 0.031
    assert bad["voxel_iou"] < good["voxel_iou"]
    with pytest.raises(ValueError, match="empty"):
        score(reference, Assembly())
