"""overlap.py: two primitives that are one solid become one."""
import numpy as np

from primitive_anything_addon.core.overlap import collapse_duplicates
from primitive_anything_addon.core.primitives import Assembly
from primitive_anything_addon.core.symmetry import Mirror, asymmetry, reflect

X = Mirror(np.array([1.0, 0.0, 0.0]), 0.0)


def test_the_later_of_two_equal_primitives_goes():
    box = Assembly([0], [[0.1, 0.2, 0.0]], [[0.0, 0.0, 0.3]], [[0.4, 0.2, 0.1]])
    other = Assembly([0], [[0.6, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[0.1, 0.1, 0.1]])
    same = box.copy()
    same.rotation[0, 2] += np.pi  # the same box, its axes the other way round
    out, gone = collapse_duplicates(Assembly.concatenate([box, other, same]))
    assert gone == 1 and len(out) == 2
    np.testing.assert_allclose(out.translation, [box.translation[0], other.translation[0]])


def test_a_mirror_pair_that_is_one_disc_becomes_one_on_the_plane():
    # a round disc across the plane, turned and tilted a little, and its mirror image: what a
    # square box's mirror pair becomes when both turn into cylinders (a torus's middle)
    disc = Assembly([1], [[0.012, 0.0, 0.0]], [[0.02, 0.02, 0.18]], [[0.79, 0.79, 0.13]])
    leg = Assembly([0], [[0.5, 0.0, -0.5]], [[0.0, 0.0, 0.0]], [[0.05, 0.05, 0.3]])
    pair = Assembly.concatenate([disc, reflect(disc, X), leg, reflect(leg, X)])
    assert asymmetry(pair, X) < 1e-9
    out, gone = collapse_duplicates(pair, X)
    assert gone == 1 and len(out) == 3
    assert asymmetry(out, X) < 1e-6  # still exactly symmetric: the disc is its own image
    assert abs(out.translation[0, 0]) < 1e-9


def test_primitives_that_only_overlap_stay():
    a = Assembly([0, 0], [[0.0, 0.0, 0.0], [0.15, 0.0, 0.0]], np.zeros((2, 3)), [[0.5, 0.3, 0.2]] * 2)
    out, gone = collapse_duplicates(a)
    assert gone == 0 and out is a
    ball = Assembly([2], [[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[0.5, 0.5, 0.5]])
    box = Assembly([0], [[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[0.45, 0.45, 0.45]])
    assert collapse_duplicates(Assembly.concatenate([ball, box]))[1] == 0  # each sticks out of the other


def test_a_primitive_inside_another_goes():
    body = Assembly([1], [[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[0.3, 0.3, 0.6]])
    core = Assembly([1], [[0.0, 0.0, 0.15]], [[0.0, 0.0, 0.0]], [[0.29, 0.29, 0.3]])  # the same axis, shorter
    lid = Assembly([0], [[0.0, 0.0, 0.7]], [[0.0, 0.0, 0.0]], [[0.2, 0.2, 0.15]])  # half out of the body
    out, gone = collapse_duplicates(Assembly.concatenate([core, body, lid]))
    assert gone == 1 and len(out) == 2
    np.testing.assert_allclose(out.scale, [body.scale[0], lid.scale[0]])


def test_a_mirror_pair_sunk_in_a_body_goes_with_its_image():
    body = Assembly([1], [[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[0.4, 0.4, 0.6]])
    disc = Assembly([1], [[0.15, 0.0, 0.3]], [[0.0, 0.4, 0.0]], [[0.1, 0.1, 0.01]])
    arm = Assembly([0], [[0.5, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[0.2, 0.05, 0.05]])  # it sticks out
    pair = Assembly.concatenate([body, disc, reflect(disc, X), arm, reflect(arm, X)])
    assert asymmetry(pair, X) < 1e-9
    out, gone = collapse_duplicates(pair, X)
    assert gone == 2 and len(out) == 3
    assert asymmetry(out, X) < 1e-9
