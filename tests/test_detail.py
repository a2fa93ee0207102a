"""Detail: the price of a primitive in refinement, from a few big blocks to many small parts."""
import numpy as np
import pytest

from primitive_anything_addon.core.pipeline import InputError, Settings, postprocess_stage
from primitive_anything_addon.core.refine import PRIMITIVE_COST
from primitive_anything_addon.core.sampling import sample_union_surface
from tests.shapes import comb


def test_the_middle_is_the_refinement_price_and_detail_lowers_it():
    assert Settings(detail=0.5).primitive_cost() == pytest.approx(PRIMITIVE_COST)
    # The default sits above the middle: every score was better there on the tuning objects (docs/experiments.md, Detail)
    assert Settings().detail == 0.75
    assert Settings().primitive_cost() == pytest.approx(PRIMITIVE_COST / np.sqrt(10))
    costs = [Settings(detail=d).primitive_cost() for d in (0.0, 0.25, 0.5, 0.75, 1.0)]
    assert all(a > b for a, b in zip(costs, costs[1:]))
    assert costs[0] == pytest.approx(10 * PRIMITIVE_COST) and costs[-1] == pytest.approx(PRIMITIVE_COST / 10)


@pytest.mark.parametrize("detail", [-0.1, 1.5])
def test_detail_is_range_checked(detail):
    with pytest.raises(InputError, match="detail"):
        Settings(detail=detail).check()


def test_detail_decides_how_many_parts_refinement_keeps():
    truth = comb()
    points, normals, _ = sample_union_surface(truth, 4096, 0)
    counts = {}
    for d in (0.0, 1.0):
        out = postprocess_stage(truth.copy(), points, normals, Settings(detail=d), {})
        counts[d] = len(out)
    assert counts[1.0] == len(truth)  # every tooth is worth its price
    assert counts[0.0] < len(truth) // 2  # a tooth is not: a few blocks cover the comb


def test_the_stage_can_report_which_answer_it_kept():
    truth = comb()
    points, normals, _ = sample_union_surface(truth, 4096, 0)
    details = {}
    out = postprocess_stage(truth.copy(), points, normals, Settings(), {}, details)
    assert details["source"] in details["options"]
    assert details["primitives"][1] == len(out)
    assert set(details["worth"]) == set(details["options"])


def test_the_price_falls_with_the_decoders_own_count():
    from primitive_anything_addon.core.pipeline import count_price_factor

    rule = (8, 0.5)
    assert count_price_factor(3, rule) == 1.0 and count_price_factor(8, rule) == 1.0
    assert count_price_factor(32, rule) == pytest.approx(0.5)
    factors = [count_price_factor(n, rule) for n in (8, 16, 32, 64)]
    assert all(a > b for a, b in zip(factors, factors[1:]))
    assert count_price_factor(64, ()) == 1.0  # no rule: one price for every object


def test_a_decoder_that_sees_many_parts_lowers_their_price(monkeypatch):
    from primitive_anything_addon.core import pipeline

    truth = comb()
    points, normals, _ = sample_union_surface(truth, 4096, 0)
    counts = {}
    for rule in ((), (1, 1.0)):  # the comb's 7 decoded parts: a seventh of the price
        monkeypatch.setattr(pipeline, "COUNT_PRICE", rule)
        counts[rule] = len(postprocess_stage(truth.copy(), points, normals, Settings(detail=0.0), {}))
    assert counts[()] < len(truth) // 2  # as above: at Detail 0 a few blocks cover the comb
    assert counts[(1, 1.0)] > counts[()]


def test_a_price_beyond_its_cap_is_the_full_one():
    from primitive_anything_addon.core.price import Price, change, total, unit

    p = Price(0.25, 4, 1.0)
    assert [total(p, n) for n in (0, 4, 6)] == [0.0, 1.0, 3.0]
    assert change(p, 6, 3) == pytest.approx(2.25) and change(p, 3, 6) == pytest.approx(-2.25)
    assert (p * 2).unit == 0.5 and (2 * p).beyond == 2.0 and unit(p) == 0.25
    assert total(0.5, 3) == 1.5 and change(0.5, 2, 5) == -1.5 and unit(0.5) == 0.5  # a float: one price


def test_the_lowered_price_does_not_buy_parts_beyond_the_decoders_count(monkeypatch):
    from primitive_anything_addon.core import pipeline

    truth = comb()
    points, normals, _ = sample_union_surface(truth, 4096, 0)
    few = truth.subset([0])  # the decoder saw the bar alone
    monkeypatch.setattr(pipeline, "COUNT_PRICE", (0.25, 1.0))  # a quarter of the price for its one part
    counts = {}
    for cap in (False, True):
        monkeypatch.setattr(pipeline, "COUNT_CAP", cap)
        counts[cap] = len(postprocess_stage(few.copy(), points, normals, Settings(detail=0.0), {}))
    assert counts[False] == len(truth)  # at a quarter of the price every tooth pays for itself
    assert counts[True] == 1  # at Detail 0's full price none does (as for the whole comb above)
