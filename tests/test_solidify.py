"""Solidifying: plates on a solid's faces become one solid, real boards stay, mirror pairs stay exact.

    .venv/bin/python -m pytest -q tests/test_solidify.py
"""
import numpy as np

from primitive_anything_addon.core.primitives import Assembly
from primitive_anything_addon.core.solidify import group_of, plates, solidify, solidify_group
from primitive_anything_addon.core.split import _evaluate
from primitive_anything_addon.core.symmetry import Mirror, asymmetry

from shapes import chamfer, cloud  # tests/shapes.py

COST = 3e-4  # refine.PRIMITIVE_COST at the default Detail
SKIN = 0.004  # half-thickness of the plates (model frame)


def shell(centre, half):
    """Six plates on the faces of the box (centre, half extents): a solid matched face by face."""
    centre, half = np.asarray(centre, float), np.asarray(half, float)
    t, s = [], []
    for k in range(3):
        for sign in (-1, 1):
            c = centre.copy()
            c[k] += sign * (half[k] - SKIN)
            h = half.copy()
            h[k] = SKIN
            t.append(c), s.append(h)
    return Assembly(np.zeros(6, int), t, np.zeros((6, 3)), s)


def test_plates_are_thin_and_flat():
    a = Assembly([0, 0, 0], [[0, 0, 0]] * 3, np.zeros((3, 3)),
                 [[0.3, 0.2, SKIN], [0.3, 0.2, 0.1], [SKIN, SKIN, 0.3]])
    assert plates(a).tolist() == [True, False, False]  # a board; a block; a rod is not flat


def test_a_box_matched_face_by_face_becomes_one_solid():
    truth = Assembly([0], [[0.1, 0, 0]], [[0, 0, 0]], [[0.4, 0.3, 0.2]])
    pts, nrm = cloud(truth, 3000, 3)
    ref = cloud(truth, 4000, 8)[0]
    start = shell(truth.translation[0], truth.scale[0])
    assert len(group_of(start, 0)) == 6  # the faces touch at the edges
    out, kept = solidify(start, pts, nrm, cost=COST)
    assert kept >= 1 and len(out) == 1 and not plates(out).any()
    assert np.allclose(np.sort(out.scale[0]), np.sort(truth.scale[0]), atol=0.03)
    assert chamfer(out, ref) < 1.2 * chamfer(start, ref) + 0.005


def test_a_real_board_is_left_alone():
    truth = Assembly([0], [[0, 0, 0]], [[0, 0, 0]], [[0.6, 0.4, SKIN]])
    pts, nrm = cloud(truth, 3000, 3)
    out, kept = solidify(truth, pts, nrm, cost=COST)
    assert kept == 0 and out is truth
    assert solidify_group(truth, 0, pts, nrm, cost=COST, ev=_evaluate(truth, pts, 0)) is None


def test_boards_side_by_side_stay_boards():
    x = np.linspace(-0.5, 0.5, 6)  # a fence's pickets, 0.01 apart: each refit is a wider board
    truth = Assembly(np.zeros(6, int), np.c_[x, np.zeros((6, 2))], np.zeros((6, 3)), [[0.095, SKIN, 0.4]] * 6)
    pts, nrm = cloud(truth, 3000, 3)
    assert len(group_of(truth, 2)) == 3  # a picket and its two neighbours
    out, kept = solidify(truth, pts, nrm, cost=COST)
    assert kept == 0 and out is truth


def test_mirror_pairs_solidify_together_and_stay_exact():
    plane = Mirror(np.array([1.0, 0.0, 0.0]), 0.0)
    truth = Assembly([0, 0], [[-0.4, 0, 0], [0.4, 0, 0]], np.zeros((2, 3)), [[0.2, 0.3, 0.25]] * 2)
    pts, nrm = cloud(truth, 3000, 3)
    start = Assembly.concatenate([shell(t, s) for t, s in zip(truth.translation, truth.scale)])
    assert asymmetry(start, plane) < 1e-9
    out, kept = solidify(start, pts, nrm, mirror=plane, cost=COST)
    assert kept >= 1 and len(out) == 2
    assert asymmetry(out, plane) < 1e-6


def test_without_plates_nothing_is_tried():
    truth = Assembly([0, 1], [[0, 0, 0], [0.5, 0, 0]], np.zeros((2, 3)), [[0.2, 0.2, 0.2], [0.1, 0.1, 0.3]])
    pts, nrm = cloud(truth, 1000, 3)
    out, kept = solidify(truth, pts, nrm, cost=COST)
    assert kept == 0 and out is truth
