"""Splitting: one primitive over two parts becomes two, mirror pairs stay exact, a good fit is left alone.

    .venv/bin/python -m pytest -q tests/test_split.py
"""
import numpy as np

from primitive_anything_addon.core.primitives import Assembly
from primitive_anything_addon.core.split import split, split_one
from primitive_anything_addon.core.symmetry import Mirror, asymmetry

from shapes import chamfer, cloud  # tests/shapes.py

COST = 3e-4  # refine.PRIMITIVE_COST at the default Detail


def ell():
    """A slab and a post standing on one end of it: an L whose bounding box is mostly air."""
    return Assembly([0, 0], [[0, 0, -0.5], [0.5, 0, 0.1]], np.zeros((2, 3)), [[0.6, 0.3, 0.08], [0.1, 0.3, 0.5]])


def gate():
    """A beam on two posts, symmetric about x = 0."""
    return Assembly([0, 0, 0], [[0, 0, 0.5], [-0.5, 0, -0.1], [0.5, 0, -0.1]], np.zeros((3, 3)),
                    [[0.6, 0.1, 0.1], [0.1, 0.1, 0.5], [0.1, 0.1, 0.5]])


def bounding_box(a):
    lo, hi = (a.translation - a.scale).min(0), (a.translation + a.scale).max(0)
    return Assembly([0], [(lo + hi) / 2], [[0, 0, 0]], [(hi - lo) / 2])


def test_a_box_over_an_l_becomes_its_two_arms():
    truth = ell()
    pts, nrm = cloud(truth, 3000, 3)
    ref = cloud(truth, 4000, 8)[0]
    start = bounding_box(truth)
    out, kept = split(start, pts, nrm, cost=COST)
    assert kept >= 1 and len(out) == 2
    assert chamfer(out, ref) < 0.5 * chamfer(start, ref)
    for t in truth.translation:  # each arm has a primitive near its centre
        assert np.linalg.norm(out.translation - t, axis=1).min() < 0.06


def test_a_good_fit_is_left_alone():
    truth = ell()
    pts, nrm = cloud(truth, 3000, 3)
    out, kept = split(truth, pts, nrm, cost=COST)
    assert kept == 0 and out is truth


def test_mirror_pairs_split_together_and_stay_exact():
    truth = gate()
    plane = Mirror(np.array([1.0, 0.0, 0.0]), 0.0)
    pts, nrm = cloud(truth, 3000, 3)
    ref = cloud(truth, 4000, 8)[0]
    # one box over each half of the gate (half the beam and a post): a mirror pair to split
    halves = [bounding_box(Assembly([0, 0], [[s * 0.3, 0, 0.5], [s * 0.5, 0, -0.1]], np.zeros((2, 3)),
                                     [[0.3, 0.1, 0.1], [0.1, 0.1, 0.5]])) for s in (-1, 1)]
    start = Assembly.concatenate(halves)
    assert asymmetry(start, plane) < 1e-9
    out, kept = split(start, pts, nrm, mirror=plane, cost=COST)
    assert kept >= 1 and len(out) > len(start)
    assert asymmetry(out, plane) < 1e-6
    assert chamfer(out, ref) < 0.6 * chamfer(start, ref)


def test_points_that_do_not_split_give_none():
    truth = Assembly([0], [[0, 0, 0]], [[0, 0, 0]], [[0.4, 0.3, 0.2]])
    pts, nrm = cloud(truth, 3000, 3)
    assert split_one(truth, 0, pts, nrm, cost=COST) is None


def test_the_size_limit_holds():
    truth = ell()
    pts, nrm = cloud(truth, 3000, 3)
    out, kept = split(bounding_box(truth), pts, nrm, cost=COST, max_primitives=1)
    assert kept == 0 and len(out) == 1
