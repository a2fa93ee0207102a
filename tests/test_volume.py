"""volume.py: the input's volume an answer fills, read from oriented surface samples."""
import numpy as np
import pytest

from primitive_anything_addon.core import postprocess as pp
from primitive_anything_addon.core.pipeline import Settings, input_samples, postprocess_stage
from primitive_anything_addon.core.primitives import Assembly, matrix_to_euler
from primitive_anything_addon.core.refine import subsample
from primitive_anything_addon.core.sampling import sample_union_surface
from primitive_anything_addon.core.fit import nearest
from primitive_anything_addon.core.volume import Solid, orient_outward, winding
from tests.shapes import cloud, comb, lamp

BOX = Assembly([0], [[0, 0, 0]], [[0, 0, 0]], [[0.6, 0.4, 0.3]])


def shell(box, thickness=0.02):
    """Six thin plates on the faces of ``box`` (axis-aligned, one primitive): its surface, hollow."""
    (sx, sy, sz), t = box.scale[0], thickness / 2
    centres, sizes = [], []
    for axis, s in enumerate((sx, sy, sz)):
        for sign in (-1, 1):
            c = np.zeros(3)
            c[axis] = sign * (s - t)
            size = np.array([sx, sy, sz])
            size[axis] = t
            centres.append(c), sizes.append(size)
    return Assembly([0] * 6, centres, np.zeros((6, 3)), sizes)


@pytest.fixture(scope="module")
def box_solid():
    return Solid(*cloud(BOX))


def test_the_right_solid_fills_the_input_and_its_shell_does_not(box_solid):
    hollow = shell(BOX)
    assert box_solid.iou(BOX) > 0.95
    assert box_solid.iou(hollow) < 0.15
    assert box_solid.iou(Assembly()) == 0.0


def test_parts_past_the_input_count_against_it(box_solid):
    bigger = BOX.copy()
    bigger.scale = bigger.scale * 1.08  # within the probes' padding: IoU 1 / 1.08^3 = 0.79
    assert box_solid.iou(bigger) == pytest.approx(1 / 1.08**3, abs=0.03)


def test_normals_wound_the_other_way_give_the_same_inside():
    points, normals = cloud(lamp())
    assert np.array_equal(Solid(points, normals).inside, Solid(points, -normals).inside)
    assert Solid(points, normals).iou(lamp()) > 0.9


@pytest.mark.parametrize("shape", [lamp, comb, lambda: BOX])
def test_normals_inside_out_are_turned_round_and_outward_ones_kept(shape):
    points, normals = cloud(shape())
    np.testing.assert_array_equal(orient_outward(points, normals), normals)
    np.testing.assert_array_equal(orient_outward(points, -normals), normals)


def test_a_soup_wound_both_ways_is_left_as_it_is():
    points, normals = cloud(BOX)
    mixed = normals * np.where(np.arange(len(normals)) % 2, 1.0, -1.0)[:, None]
    np.testing.assert_array_equal(orient_outward(points, mixed), mixed)


def test_the_winding_sum_is_one_turn_inside_a_closed_surface_and_none_outside():
    rng = np.random.default_rng(3)
    normals = rng.normal(size=(4000, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    points = 0.5 * normals  # a sphere of radius 0.5, uniformly: area per sample 4 pi r^2 / m
    turns = winding([[0, 0, 0], [0.1, 0.2, 0.1], [1.5, 0, 0], [0, -0.9, 0.4]], points, normals, 1e-3)
    turns *= 4 * np.pi * 0.25 / len(points) / (4 * np.pi)
    assert turns[:2] == pytest.approx([1, 1], abs=0.02)
    assert turns[2:] == pytest.approx([0, 0], abs=0.02)


def test_the_air_past_a_wings_edges_stays_outside():
    """A fuselage with thin wings and a tail: the nearest sample's normal read the wedges past
    every edge as inside (IoU with the truth 0.77 here, 75 probes wrongly inside); the
    winding number does not."""
    plane = Assembly([1, 0, 0], [[0, 0, 0], [0, 0, 0], [-0.6, 0, 0.1]], [[0, np.pi / 2, 0], [0, 0, 0], [0, 0, 0]],
                     [[0.08, 0.08, 0.7], [0.15, 0.7, 0.015], [0.08, 0.3, 0.01]])
    points, normals = cloud(plane, 4096)
    solid = Solid(points, normals)
    assert solid.iou(plane) > 0.9
    j, _ = nearest(solid.probes, points)
    behind_nearest = ((solid.probes - points[j]) * normals[j]).sum(1) < 0
    outside = ~plane.contains(solid.probes).any(1)
    assert np.count_nonzero(behind_nearest & outside) > 5 * np.count_nonzero(solid.inside & outside)


def test_the_choice_pays_for_the_volume_each_answer_misses(monkeypatch):
    """An ellipsoid decoded as a hollow box of plates: every answer weighed, the one kept whole
    included, pays VOLUME_WEIGHT for the share of the input's volume it misses or adds, and a
    shell, beside an answer that is solid, SHELL_PENALTY on top."""
    ball = Assembly([2], [[0, 0, 0]], [[0, 0, 0]], [[0.7, 0.5, 0.4]])
    points, normals = cloud(ball, 4096)
    decoded = shell(Assembly([0], [[0, 0, 0]], [[0, 0, 0]], [[0.6, 0.42, 0.33]]))
    worth = {}
    for on in (False, True):
        monkeypatch.setattr(pp, "VOLUME", on)
        details = {}
        postprocess_stage(decoded.copy(), points, normals, Settings(), {}, details)
        worth[on] = details["worth"]
    solid = Solid(*subsample(points, normals, 0))
    assert {"decoded", "scratch", "whole"} <= set(worth[True])
    fills = {source: solid.iou(option) for source, option in details["options"].items()}
    assert max(fills.values()) >= pp.SHELL[1]
    for source, fill in fills.items():
        missed = pp.VOLUME_WEIGHT * (1 - fill) + (pp.SHELL_PENALTY if fill < pp.SHELL[0] else 0.0)
        # (to BLAS rounding: where the arrays lie in memory moves the last digits of a fit)
        assert worth[True][source] - worth[False][source] == pytest.approx(missed, abs=1e-7)
    assert fills["decoded"] < pp.SHELL[0]  # the shell misses most of it, and pays the veto
    assert worth[True]["decoded"] - worth[False]["decoded"] > pp.SHELL_PENALTY


class _Fills:
    """A stand-in for Solid whose answers fill what they say."""

    def iou(self, fill):
        return fill


@pytest.mark.parametrize("best, fill, vetoed", [(0.6, 0.1, True), (0.6, 0.3, False), (0.4, 0.1, False)])
def test_a_shell_loses_to_a_solid_answer_and_only_to_one(monkeypatch, best, fill, vetoed):
    """The veto needs an answer that fills SHELL[1] of the inside: where none does (thin walls
    thinner than the samples read, a soup wound both ways) the volume's weight alone speaks."""
    hollow = pp._hollow_price(_Fills(), best)
    assert hollow(fill) == hollow(fill=fill) == pp.VOLUME_WEIGHT * (1 - fill) + (pp.SHELL_PENALTY if vetoed else 0.0)
    monkeypatch.setattr(pp, "SHELL", None)
    assert pp._hollow_price(_Fills(), best)(fill) == pp.VOLUME_WEIGHT * (1 - fill)


def test_a_box_over_sparse_teeth_is_not_a_blockout_of_them(monkeypatch):
    """At Detail 0's price one box wins on the surface alone over a bar with six thin teeth;
    most of that box is air between the teeth, and the volume keeps the teeth."""
    truth = comb(width=0.03)
    points, normals, _ = sample_union_surface(truth, 4096, 0)
    counts = {}
    for on in (False, True):
        monkeypatch.setattr(pp, "VOLUME", on)
        counts[on] = len(postprocess_stage(truth.copy(), points, normals, Settings(detail=0.0), {}))
    assert counts[False] == 1 and counts[True] == len(truth)


def pyramid_plates(thickness=0.02):
    """A square pyramid's mesh, and a thin box under each of its faces: the plates a decoder
    and completion lay on sloped faces, whose surface no stack of solids follows as closely."""
    v = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0], [0, 0, 1.4]], float)
    f = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4], [0, 2, 1], [0, 3, 2]])
    kinds, t, r, s = [], [], [], []
    for face in f[:5]:
        a, b, c = v[face]
        x = (b - a) / np.linalg.norm(b - a)
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n)
        y = np.cross(n, x)
        u, w = (v[face] - a) @ x, (v[face] - a) @ y
        kinds.append(0), r.append(matrix_to_euler(np.stack([x, y, n], 1)))
        t.append(a + x * (u.min() + u.max()) / 2 + y * (w.min() + w.max()) / 2 - n * thickness / 2)
        s.append([(u.max() - u.min()) / 2, (w.max() - w.min()) / 2, thickness / 2])
    return v, f, Assembly(kinds, t, r, s)


def test_a_pyramid_is_blocked_out_solid_not_as_the_plates_that_fit_its_faces():
    v, f, plates = pyramid_plates()
    settings = Settings(n_points=2048)
    points, normals, M = input_samples(v, f, settings)
    details = {}
    kept = postprocess_stage(plates.transformed(M), points, normals, settings, {}, details)
    solid = Solid(*subsample(points, normals, 0))
    worth, fills = details["worth"], {k: solid.iou(o) for k, o in details["options"].items()}
    assert fills["decoded"] < pp.SHELL[0] and fills["completed"] < pp.SHELL[0]  # shells ...
    assert worth["completed"] - pp.SHELL_PENALTY < worth[details["source"]]  # ... that would have won
    assert details["source"] != "completed" and solid.iou(kept) >= pp.SHELL[1]  # a ziggurat of solids


def test_solid_contains_reads_the_inside_at_any_point(box_solid):
    q = np.array([[0, 0, 0], [0.5, 0.3, 0.2], [0.7, 0, 0], [0, 0, 0.5]])
    np.testing.assert_array_equal(box_solid.contains(q), [True, True, False, False])
    points, normals = cloud(BOX)
    assert not Solid(points, np.zeros_like(normals)).contains(q).any()  # no orientation to read: nothing inside
