"""Token rows of core.tokenizer: bins, round-trip error bounds, ordering, the docstring.

Measured on 20,000 random primitives (seeded, see test_round_trip_error_bounds):
translation <= 1/128, scale <= 1/256, each angle <= 1 degree, and the reconstructed
rotation matrix within 2.07 degrees of the canonical one.  The first-order worst case is
sqrt(5) = 2.24 degrees: near gimbal lock the x and z errors (1 degree each) add up about
the same axis and the y error is orthogonal to them, so "within 2 degrees" is not a bound.

Run: .venv/bin/python -m pytest -q tests/test_tokenizer.py
"""
import doctest

import numpy as np
from scipy.spatial.transform import Rotation

from primitive_anything_addon.core import tokenizer
from primitive_anything_addon.core.canonical import canonicalize
from primitive_anything_addon.core.primitives import Assembly, euler_to_matrix
from primitive_anything_addon.core.tokenizer import (
    N_ROTATION,
    N_SCALE,
    N_TRANSLATION,
    ROTATION_STEP,
    SCALE_RANGE,
    TRANSLATION_RANGE,
    decode,
    dequantize,
    dequantize_angle,
    encode,
    encode_with_order,
    quantize,
    quantize_angle,
)

ROTATION_BOUND_DEG = np.degrees(np.sqrt(5) * ROTATION_STEP / 2)  # 2.236
SORT_COLUMNS = (9, 8, 7, 6, 5, 4, 0, 1, 2, 3)  # np.lexsort keys, least significant first


def random_assembly(seed, n):
    rng = np.random.default_rng(seed)
    euler = Rotation.random(n, random_state=seed).as_euler("xyz")
    return Assembly(rng.integers(0, 3, n), rng.uniform(-1, 1, (n, 3)), euler, rng.uniform(0.0, 1.0, (n, 3)))


def canonical_in_token_order(assembly):
    """The canonical assembly, rows put in the order encode() emits them."""
    c = canonicalize(assembly)
    rows = np.c_[
        c.kinds,
        quantize(c.translation, *TRANSLATION_RANGE, N_TRANSLATION),
        quantize_angle(c.rotation),
        quantize(c.scale, *SCALE_RANGE, N_SCALE),
    ]
    return c.subset(np.lexsort([rows[:, k] for k in SORT_COLUMNS]))


def geodesic_degrees(Ra, Rb):
    """Angle of Ra^T Rb, (n, 3, 3) x2 -> (n,) degrees."""
    cos = (np.einsum("nij,nij->n", Ra, Rb) - 1) / 2
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def test_docstring_example():
    result = doctest.testmod(tokenizer, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 2 and result.failed == 0


def test_round_trip_error_bounds():
    a = random_assembly(0, 20_000)
    c = canonical_in_token_order(a)
    d = decode(encode(a))
    np.testing.assert_array_equal(d.kinds, c.kinds)
    assert np.abs(d.translation - c.translation).max() <= 1 / 128 + 1e-12
    assert np.abs(d.scale - c.scale).max() <= 1 / 256 + 1e-12
    wrapped = (d.rotation - c.rotation + np.pi) % (2 * np.pi) - np.pi
    assert np.degrees(np.abs(wrapped)).max() <= 1.0 + 1e-9
    angle = geodesic_degrees(c.rotations(), d.rotations())
    assert angle.max() <= ROTATION_BOUND_DEG
    assert angle.max() < 2.1  # measured 2.07 with this seed; a regression would show here


def test_rotation_bound_is_nearly_reached_near_gimbal_lock():
    # x and z errors of opposite sign add up when y is close to 90 degrees.
    deg = np.radians
    euler = np.array([[deg(1.0 + 1e-3), deg(89.0 - 1e-3), deg(1.0 - 1e-3)]])
    back = dequantize_angle(quantize_angle(euler))
    np.testing.assert_allclose(np.degrees(back), [[2.0, 88.0, 0.0]])
    angle = geodesic_degrees(euler_to_matrix(euler), euler_to_matrix(back))[0]
    assert 2.2 < angle <= ROTATION_BOUND_DEG


def test_translation_and_scale_bins_follow_the_release_formula():
    bins = np.arange(N_TRANSLATION)
    centres = dequantize(bins, *TRANSLATION_RANGE, N_TRANSLATION)
    np.testing.assert_allclose(centres[[0, -1]], [-1 + 1 / 128, 1 - 1 / 128])
    np.testing.assert_array_equal(quantize(centres, *TRANSLATION_RANGE, N_TRANSLATION), bins)
    np.testing.assert_array_equal(quantize([-5.0, 5.0], *TRANSLATION_RANGE, N_TRANSLATION), [0, 127])
    np.testing.assert_array_equal(quantize([0.0, 1.0, 3.0], *SCALE_RANGE, N_SCALE), [0, 127, 127])


def test_angle_bins_are_centred_on_even_degrees_and_wrap():
    assert quantize_angle(0.0) == 90 and dequantize_angle(90) == 0.0
    assert quantize_angle(np.pi) == quantize_angle(-np.pi) == 0
    assert quantize_angle(np.pi - 1e-6) == 0  # just under +180 wraps to the -180 bin
    bins = np.arange(N_ROTATION)
    np.testing.assert_array_equal(quantize_angle(dequantize_angle(bins)), bins)
    np.testing.assert_allclose(np.diff(np.degrees(dequantize_angle(bins))), 2.0)


def test_unrotated_boxes_stay_unrotated():
    a = Assembly([0, 1, 2], np.zeros((3, 3)), np.zeros((3, 3)), [[0.5, 0.3, 0.2]] * 3)
    rows = encode(a)
    np.testing.assert_array_equal(rows[:, 4:7], 90)
    np.testing.assert_array_equal(decode(rows).rotation, 0.0)


def test_rows_are_sorted_by_z_then_y_then_x():
    a = random_assembly(1, 3000)
    rows = encode(a)
    zyx = rows[:, [3, 2, 1]]
    order = np.lexsort((zyx[:, 2], zyx[:, 1], zyx[:, 0]))
    np.testing.assert_array_equal(zyx[order], zyx)


def test_small_ordering_example():
    # Same height: y decides; same y: x decides; the lowest primitive comes first.
    t = [[0.5, 0.0, 0.2], [0.0, 0.5, 0.2], [-0.5, 0.0, 0.2], [0.9, 0.9, -0.5]]
    a = Assembly([0, 1, 2, 0], t, np.zeros((4, 3)), np.full((4, 3), 0.1))
    got = decode(encode(a)).translation
    want = np.array([t[3], t[2], t[0], t[1]])
    np.testing.assert_allclose(got, want, atol=1 / 128)


def test_encode_with_order_ranks_each_primitive():
    a = random_assembly(5, 9)
    rows, rank = encode_with_order(a)
    assert np.array_equal(rows, encode(a)) and sorted(rank) == list(range(9))
    for i in range(len(a)):  # row rank[i] is primitive i's row
        assert np.array_equal(rows[rank[i]], encode(a.subset([i]))[0])


def test_shapes_and_dtype():
    rows = encode(random_assembly(2, 7))
    assert rows.shape == (7, 10) and rows.dtype == np.int64
    assert rows[:, 0].max() < 3 and rows[:, 1:4].max() < 128 and rows[:, 4:7].max() < 180
    assert encode(Assembly()).shape == (0, 10)
    assert len(decode(np.zeros((0, 10), dtype=np.int64))) == 0
    assert len(decode(rows.ravel())) == 7  # a flat sequence reshapes into rows


def test_decoded_solid_is_close_to_input():
    # Decoding gives the canonical twin, not the input's own Euler angles: compare solids.
    a = Assembly([0], [[0.1, 0.2, 0.3]], [[0.0, 0.0, np.pi / 2]], [[0.3, 0.2, 0.1]])
    d = decode(encode(a))
    np.testing.assert_allclose(d.rotation, 0.0, atol=1e-12)
    np.testing.assert_allclose(d.scale, [[0.2, 0.3, 0.1]], atol=1 / 256)
