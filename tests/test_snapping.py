"""Contact snapping closes small gaps and never makes parts overlap.

    .venv/bin/python -m pytest -q tests/test_snapping.py
"""
import numpy as np
import pytest

from primitive_anything_addon.core.primitives import Assembly
from primitive_anything_addon.core.snapping import snap_contacts

SEAT_BOTTOM = -0.05


def seat_and_leg(gap=0.01, leg_kind=0, leg_xy=(0.3, 0.3), tilt=0.0):
    """A 0.8 x 0.8 x 0.1 seat and a leg from z = -0.76 up to SEAT_BOTTOM - gap."""
    half = (0.76 - 0.05 - gap) / 2
    return Assembly([0, leg_kind], [[0, 0, 0], [leg_xy[0], leg_xy[1], -0.76 + half]],
                    [[0, 0, 0], [tilt, 0, 0]], [[0.4, 0.4, 0.05], [0.04, 0.04, half]])


def interior(a, i, count=4000, shrink=1e-6, seed=0):
    """Points strictly inside primitive i (rejection in its box)."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1, 1, (count, 3))
    p = a.translation[i] + (a.rotations()[i] @ (q * a.scale[i]).T).T
    return p[a.subset([i]).contains(p, margin=-shrink)[:, 0]]


def top_of(a, i):
    return a.translation[i, 2] + float(np.abs(a.rotations()[i][2] * a.scale[i]).sum())


@pytest.mark.parametrize("leg_kind", [0, 1])
def test_closes_a_gap_between_seat_and_leg_without_overlap(leg_kind):
    a = seat_and_leg(0.01, leg_kind)
    out = snap_contacts(a, tolerance=0.02)
    assert abs(top_of(out, 1) - SEAT_BOTTOM) < 1e-12  # touching
    bottom = out.translation[1, 2] - out.scale[1, 2]
    assert abs(bottom - (-0.76)) < 1e-12  # the foot stays on the floor
    assert np.allclose(out.matrices()[0], a.matrices()[0])  # the larger part does not move
    assert not out.subset([0]).contains(interior(out, 1), margin=-1e-9).any()  # no overlap


def test_slightly_tilted_leg_touches():
    a = seat_and_leg(0.01, 0, tilt=np.radians(3.0))
    out = snap_contacts(a, tolerance=0.02)
    assert abs(top_of(out, 1) - SEAT_BOTTOM) < 1e-9
    assert not out.subset([0]).contains(interior(out, 1), margin=-1e-9).any()


def test_leaves_large_gaps_and_distant_parts_alone():
    for a in (seat_and_leg(0.05), seat_and_leg(0.01, leg_xy=(0.6, 0.0))):  # too far; beside the seat
        out = snap_contacts(a, tolerance=0.02)
        assert np.allclose(out.matrices(), a.matrices())


def test_touching_and_overlapping_parts_unchanged():
    for gap in (0.0, -0.01):
        a = seat_and_leg(gap)
        assert np.allclose(snap_contacts(a, 0.02).matrices(), a.matrices())


def test_does_not_grow_into_a_third_part():
    a = seat_and_leg(0.01)
    blocker = Assembly([0], [[0.3, 0.3, -0.055]], [[0, 0, 0]], [[0.1, 0.1, 0.004]])  # fills the gap
    b = Assembly.concatenate([a, blocker])
    out = snap_contacts(b, tolerance=0.02)
    leg = interior(out, 1)
    assert not out.subset([0]).contains(leg, margin=-1e-9).any()
    assert not out.subset([2]).contains(leg, margin=-1e-9).any()


def test_shelf_between_two_sides_closes_both_gaps():
    sides = [[-0.5, 0, 0], [0.5, 0, 0]]
    a = Assembly([0, 0, 0], sides + [[0.0, 0, 0]], np.zeros((3, 3)),
                 [[0.02, 0.3, 0.6], [0.02, 0.3, 0.6], [0.47, 0.28, 0.02]])  # 0.01 short each side
    out = snap_contacts(a, tolerance=0.02)
    assert np.isclose(out.translation[2, 0] - out.scale[2, 0], -0.48)
    assert np.isclose(out.translation[2, 0] + out.scale[2, 0], 0.48)


def test_mirror_pairs_stay_exact():
    from primitive_anything_addon.core.symmetry import Mirror, asymmetry, symmetrize

    legs = [[x, y, -0.41] for x in (0.3, -0.3) for y in (0.3, -0.3)]
    a = Assembly([0] + [1] * 4, [[0, 0, 0]] + legs, np.zeros((5, 3)), [[0.4, 0.4, 0.05]] + [[0.04, 0.04, 0.35]] * 4)
    plane = Mirror(np.array([1.0, 0.0, 0.0]), 0.0)
    a = symmetrize(a, plane)
    out = snap_contacts(a, 0.02, mirror=plane)
    assert asymmetry(out, plane) < 1e-9
    tops = out.translation[:, 2] + out.scale[:, 2]
    assert np.allclose(np.sort(tops)[:4], -0.05)


def bottle(gap=0.09, tilt=0.0):
    """A body cylinder and a narrower neck on its axis (z), the neck ``gap`` short of the body's cap."""
    neck_half = 0.1
    return Assembly([1, 1], [[0, 0, 0.3], [0, 0, -0.2 - gap - neck_half]], [[0, 0, 0], [tilt, 0, 0]],
                    [[0.26, 0.26, 0.5], [0.16, 0.16, neck_half]])


def solid_bottle(q):
    """The input's inside: the body and the neck with no gap, a little wider than the parts."""
    q = np.atleast_2d(q)
    r = np.hypot(q[:, 0], q[:, 1])
    return ((r < 0.28) & (q[:, 2] > -0.2) & (q[:, 2] < 0.8)) | ((r < 0.18) & (q[:, 2] <= -0.2) & (q[:, 2] > -0.6))


@pytest.mark.parametrize("tilt", [0.0, np.radians(3.0)])
def test_a_wide_gap_through_the_inputs_inside_closes_and_buries_the_end(tilt):
    a = bottle(0.09, tilt)
    assert np.allclose(snap_contacts(a, tolerance=0.02).matrices(), a.matrices())  # too wide for plain snapping
    out = snap_contacts(a, tolerance=0.02, inside=solid_bottle)
    ends = out.translation[1] + np.array([[0, 0, 0], [0.16, 0, 0], [-0.16, 0, 0], [0, 0.16, 0], [0, -0.16, 0]]) \
        @ out.rotations()[1].T + out.scale[1, 2] * out.rotations()[1][:, 2]
    assert (ends[:, 2] > -0.2 - 1e-9).all()  # the neck's whole end is inside the body: no cap is left bare
    assert ends[0, 2] < -0.2 + 0.02  # ... and only just
    bottom = out.translation[1] - out.scale[1, 2] * out.rotations()[1][:, 2]
    assert np.allclose(bottom, a.translation[1] - a.scale[1, 2] * a.rotations()[1][:, 2])  # the far end stays
    assert np.allclose(out.matrices()[0], a.matrices()[0])


def test_a_wide_gap_stays_where_the_input_is_not_there_or_the_gap_is_too_wide():
    a = bottle(0.09)
    air = lambda q: np.zeros(len(np.atleast_2d(q)), dtype=bool)  # noqa: E731
    assert np.allclose(snap_contacts(a, tolerance=0.02, inside=air).matrices(), a.matrices())
    far = bottle(0.3)
    assert np.allclose(snap_contacts(far, tolerance=0.02, inside=lambda q: np.ones(len(q), bool)).matrices(),
                       far.matrices())
