"""Sheets: films the fit alone wants are dropped; a thin part the input has is kept.

    .venv/bin/python -m pytest -q tests/test_sheets.py
"""
import numpy as np

from primitive_anything_addon.core.fit import score
from primitive_anything_addon.core.primitives import CUBOID, CYLINDER, Assembly
from primitive_anything_addon.core.refine import PRIMITIVE_COST
from primitive_anything_addon.core.sampling import sample_union_surface
from primitive_anything_addon.core.sheets import THIN, drop_sheets, sheets
from primitive_anything_addon.core.symmetry import Mirror, asymmetry, mirror_partners

X_PLANE = Mirror(np.array([1.0, 0.0, 0.0]), 0.0)


def samples(truth, count=3000, seed=4):
    pts, nrm, _ = sample_union_surface(truth, count, seed)
    return pts, nrm


def slab():
    return Assembly([CUBOID], [[0, 0, 0]], [[0, 0, 0]], [[0.6, 0.3, 0.2]])


def film_on_a_short_box(short):
    """A box ``short`` below its top, and a film (a flat cylinder) on the top: the bottle's case."""
    return Assembly([CUBOID, CYLINDER], [[0, 0, -short / 2], [0, 0, 0.2]], np.zeros((2, 3)),
                    [[0.6, 0.3, 0.2 - short / 2], [0.5, 0.25, 0.001]])


def test_a_film_on_a_face_that_the_box_nearly_reaches_is_dropped_and_the_box_closes_up():
    pts, nrm = samples(slab())
    answer = film_on_a_short_box(0.003)
    assert sheets(answer).tolist() == [False, True]
    out, dropped = drop_sheets(answer, pts, nrm, cost=PRIMITIVE_COST)
    assert dropped == 1 and len(out) == 1 and out.kinds[0] == CUBOID
    assert out.translation[0, 2] + out.scale[0, 2] > 0.1985  # the polish closed the top
    assert score(out, pts) < score(answer.subset([0]), pts)


def test_a_film_pays_one_primitive_s_price():
    """Worth more than the price (the box far short of the top, or parts cheap), the film stays."""
    pts, nrm = samples(slab())
    assert drop_sheets(film_on_a_short_box(0.02), pts, nrm, cost=PRIMITIVE_COST)[1] == 0
    assert drop_sheets(film_on_a_short_box(0.003), pts, nrm, cost=PRIMITIVE_COST / 100)[1] == 0


def test_a_thin_pane_that_the_input_has_is_kept():
    """A glass top on a block: the pane alone carries its surface, far more than a few parts' worth."""
    truth = Assembly([CUBOID, CUBOID], [[0, 0, 0], [0, 0, 0.3015]], np.zeros((2, 3)),
                     [[0.2, 0.2, 0.3], [0.7, 0.5, 0.0015]])
    pts, nrm = samples(truth)
    out, dropped = drop_sheets(truth, pts, nrm, cost=PRIMITIVE_COST)
    assert dropped == 0 and len(out) == 2 and truth.scale[1].min() < THIN


def test_mirror_films_go_with_their_images_and_the_answer_stays_exact():
    truth = Assembly([CUBOID, CUBOID], [[0.4, 0, 0], [-0.4, 0, 0]], np.zeros((2, 3)), [[0.2, 0.2, 0.3]] * 2)
    pts, nrm = samples(truth)
    films = Assembly([CUBOID, CUBOID], [[0.4, 0, 0.3], [-0.4, 0, 0.3]], np.zeros((2, 3)), [[0.15, 0.15, 0.001]] * 2)
    answer = Assembly.concatenate([truth, films])
    out, dropped = drop_sheets(answer, pts, nrm, mirror=X_PLANE, cost=PRIMITIVE_COST)
    assert dropped == 2 and len(out) == 2 and not sheets(out).any()
    assert asymmetry(out, X_PLANE) < 1e-9 and (mirror_partners(out, X_PLANE) >= 0).all()


def test_nothing_to_drop_leaves_the_answer_as_it_is():
    pts, nrm = samples(slab())
    a = slab()
    out, dropped = drop_sheets(a, pts, nrm, cost=PRIMITIVE_COST)
    assert dropped == 0 and out is a
    lone = Assembly([CUBOID], [[0, 0, 0]], [[0, 0, 0]], [[0.6, 0.3, 0.001]])  # a sheet alone stays: it is the answer
    assert drop_sheets(lone, pts, nrm, cost=PRIMITIVE_COST)[1] == 0
