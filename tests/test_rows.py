"""Rows of equal primitives at an equal step (rows.py), and the price post-processing gives them."""
import numpy as np
import pytest

from primitive_anything_addon.core import postprocess as pp
from primitive_anything_addon.core.primitives import Assembly
from primitive_anything_addon.core.rows import row_members


def boxes(centres, scales=None, kinds=None):
    centres = np.asarray(centres, dtype=float)
    n = len(centres)
    scales = np.tile([0.3, 0.05, 0.01], (n, 1)) if scales is None else np.asarray(scales, dtype=float)
    return Assembly(np.zeros(n, int) if kinds is None else kinds, centres, np.zeros((n, 3)), scales)


def treads(n=6):
    """Open stairs: thin boards, each a step up and a step forward from the last."""
    return boxes([[0, 0.12 * i, 0.1 * i] for i in range(n)])


def test_pickets_and_treads_make_rows():
    assert row_members(boxes([[0.1 * i, 0, 0] for i in range(5)])).all()
    assert row_members(treads()).all()


def test_a_pair_is_not_a_row_and_an_odd_one_out_stays_out():
    assert not row_members(boxes([[0, 0, 0], [0.3, 0, 0]])).any()
    row = treads(4)
    odd = boxes([[0.5, 0.5, 0.5]], [[0.1, 0.1, 0.1]])
    assert row_members(Assembly.concatenate([row, odd])).tolist() == [True] * 4 + [False]


def test_uneven_steps_unequal_sizes_and_other_kinds_break_a_row():
    assert not row_members(boxes([[0, 0, 0], [0.1, 0, 0], [0.35, 0, 0]])).any()
    grown = np.array([[0.3, 0.05, 0.01], [0.3, 0.05, 0.01], [0.6, 0.2, 0.01]])
    assert not row_members(boxes([[0.1 * i, 0, 0] for i in range(3)], grown)).any()
    assert not row_members(boxes([[0.1 * i, 0, 0] for i in range(3)], kinds=[0, 1, 0])).any()
    assert len(row_members(Assembly())) == 0


def test_members_of_a_row_pay_the_lower_price(monkeypatch):
    a = Assembly.concatenate([treads(5), boxes([[0.5, 0.5, 0.5]], [[0.1, 0.1, 0.1]])])
    assert pp._price(a, 1.0, 0.1) == pytest.approx(5 * 0.1 + 1.0)
    monkeypatch.setattr(pp, "ROWS", False)
    assert pp._price(a, 1.0, 0.1) == pytest.approx(6.0)
