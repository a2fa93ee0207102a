"""Fusion: two pieces of one part become one primitive; separate parts stay separate.

    .venv/bin/python -m pytest -q tests/test_fuse.py
"""
import numpy as np

from primitive_anything_addon.core.fit import score
from primitive_anything_addon.core.fuse import fuse
from primitive_anything_addon.core.primitives import CUBOID, CYLINDER, Assembly
from primitive_anything_addon.core.refine import PRIMITIVE_COST
from primitive_anything_addon.core.sampling import sample_union_surface
from primitive_anything_addon.core.symmetry import Mirror, asymmetry, mirror_partners

from shapes import chamfer  # tests/shapes.py

X_PLANE = Mirror(np.array([1.0, 0.0, 0.0]), 0.0)


def clouds(truth, count=3000, seed=4):
    pts, nrm, _ = sample_union_surface(truth, count, seed)
    ref, _, _ = sample_union_surface(truth, 4000, seed + 1)
    return pts, nrm, ref


def posts(z_lo=-0.6, z_hi=0.6):
    """Two square posts, mirror images about x = 0, on a plank."""
    h = (z_hi - z_lo) / 2
    return Assembly([0, 0, 0], [[0.4, 0, z_lo + h], [-0.4, 0, z_lo + h], [0, 0, z_lo - 0.05]], np.zeros((3, 3)),
                    [[0.05, 0.05, h], [0.05, 0.05, h], [0.5, 0.1, 0.05]])


def test_a_post_and_the_wider_stub_under_it_become_one_post():
    """Completion's patch: a cylinder stub, wider than the post, filling the post's foot."""
    truth = Assembly([0], [[0, 0, 0]], [[0, 0, 0]], [[0.05, 0.05, 0.6]])
    pts, nrm, ref = clouds(truth)
    pieces = Assembly([CUBOID, CYLINDER], [[0, 0, 0.15], [0, 0, -0.47]], np.zeros((2, 3)),
                      [[0.05, 0.05, 0.45], [0.062, 0.062, 0.13]])
    out, fused = fuse(pieces, pts, nrm, cost=PRIMITIVE_COST)
    assert fused == 1 and len(out) == 1 and out.kinds[0] == CUBOID
    assert np.allclose(np.sort(out.scale[0]), [0.05, 0.05, 0.6], atol=0.01)
    assert chamfer(out, ref) < chamfer(pieces, ref)


def test_mirror_pairs_fuse_with_their_images_and_stay_exact():
    truth = posts()
    pts, nrm, _ = clouds(truth)
    split = Assembly([0, 0, 0, 0, 0], [[0.4, 0, 0.2], [-0.4, 0, 0.2], [0.4, 0, -0.4], [-0.4, 0, -0.4], [0, 0, -0.65]],
                     np.zeros((5, 3)), [[0.05, 0.05, 0.4]] * 2 + [[0.05, 0.05, 0.2]] * 2 + [[0.5, 0.1, 0.05]])
    out, fused = fuse(split, pts, nrm, mirror=X_PLANE, cost=PRIMITIVE_COST)
    assert fused == 1 and len(out) == 3
    assert asymmetry(out, X_PLANE) < 1e-9 and (mirror_partners(out, X_PLANE) >= 0).all()


def test_a_leg_and_its_post_fuse_through_the_seat_between_them():
    """The seat fills the gap, so the one long piece wastes nothing outside the union."""
    truth = Assembly([0, 0], [[0.3, 0, 0], [0, 0, 0]], np.zeros((2, 3)), [[0.04, 0.04, 0.7], [0.4, 0.3, 0.05]])
    pts, nrm, ref = clouds(truth)
    split = Assembly([0, 0, 0], [[0.3, 0, -0.375], [0.3, 0, 0.375], [0, 0, 0]], np.zeros((3, 3)),
                     [[0.04, 0.04, 0.325], [0.04, 0.04, 0.325], [0.4, 0.3, 0.05]])
    out, fused = fuse(split, pts, nrm, cost=PRIMITIVE_COST)
    assert fused == 1 and len(out) == 2
    assert np.isclose(out.scale.max(), 0.7, atol=0.01)


def test_separate_parts_stay_separate():
    """Two legs with air between them, and a lamp-like stack of kinds that fits as it is."""
    legs = Assembly([0, 0], [[0.3, 0, 0], [-0.3, 0, 0]], np.zeros((2, 3)), [[0.04, 0.04, 0.5]] * 2)
    pts, nrm, _ = clouds(legs)
    out, fused = fuse(legs, pts, nrm, cost=PRIMITIVE_COST)
    assert fused == 0 and len(out) == 2
    lamp = Assembly([CYLINDER, CYLINDER, 2], [[0, 0, -0.5], [0, 0, -0.05], [0, 0, 0.45]], np.zeros((3, 3)),
                    [[0.3, 0.3, 0.05], [0.04, 0.04, 0.4], [0.3, 0.3, 0.2]])
    pts, nrm, _ = clouds(lamp)
    out, fused = fuse(lamp, pts, nrm, cost=PRIMITIVE_COST)
    assert fused == 0 and len(out) == 3


def test_a_fusion_must_pay_for_itself():
    """Without a price per primitive, a fusion that fits worse is refused; with the default
    price, one that saves two primitives for a little fit is taken."""
    truth = posts()
    pts, nrm, _ = clouds(truth)
    # Each post is two pieces with a slight step: one box over both fits a little worse.
    split = Assembly([0, 0, 0, 0, 0], [[0.4, 0, 0.2], [-0.4, 0, 0.2], [0.41, 0, -0.4], [-0.41, 0, -0.4],
                                       [0, 0, -0.65]],
                     np.zeros((5, 3)), [[0.05, 0.05, 0.4]] * 2 + [[0.05, 0.05, 0.2]] * 2 + [[0.5, 0.1, 0.05]])
    free, fused_free = fuse(split, pts, nrm, mirror=X_PLANE, cost=0.0)
    priced, fused_priced = fuse(split, pts, nrm, mirror=X_PLANE, cost=PRIMITIVE_COST)
    assert fused_priced == 1 and len(priced) == 3
    assert score(priced, pts) <= score(split, pts) + 2 * PRIMITIVE_COST
    assert fused_free == 0 or score(free, pts) <= score(split, pts)


def test_small_inputs_pass_through():
    one = Assembly([0], [[0, 0, 0]], [[0, 0, 0]], [[0.2, 0.2, 0.2]])
    pts, nrm, _ = clouds(one, 500)
    assert fuse(one, pts, nrm)[1] == 0
    assert fuse(Assembly(), pts, nrm)[1] == 0
    assert fuse(posts(), np.zeros((0, 3)))[1] == 0
