"""Postprocess step 8: the decoder's own parts, kept whole, compete with refinement's answers."""
import pytest

from primitive_anything_addon.core import postprocess as pp
from primitive_anything_addon.core.pipeline import Settings, postprocess_stage
from primitive_anything_addon.core.sampling import sample_union_surface
from primitive_anything_addon.core.tokenizer import decode
from training.corpus import make_sample


@pytest.fixture(scope="module")
def axe():
    """A tuning object whose 4 true parts (in mirror pairs) the full price merges into fewer."""
    sample = make_sample(10_700_033, n_points=256)
    assert sample.family == "axe"
    truth = decode(sample.tokens)
    points, normals, _ = sample_union_surface(truth, 4096, 0)
    return truth, points, normals


def test_a_right_decoders_parts_survive_where_the_price_alone_would_merge_them(axe, monkeypatch):
    truth, points, normals = axe
    details = {}
    out = postprocess_stage(truth.copy(), points, normals, Settings(), {}, details)
    assert details["mirror"] is not None  # the parts compete in their mirror pairs
    assert details["source"] == "whole" and len(out) == len(truth) == 4
    monkeypatch.setattr(pp, "WHOLE", False)
    assert len(postprocess_stage(truth.copy(), points, normals, Settings(), {})) < len(truth)


def test_a_wrong_decoders_parts_lose(axe):
    truth, points, normals = axe
    wrong = truth.copy()
    wrong.translation = wrong.translation * 1.4  # the parts too far apart (still in mirror pairs)
    details = {}
    postprocess_stage(wrong, points, normals, Settings(), {}, details)
    assert "whole" in details["options"] and details["source"] != "whole"


def test_at_detail_0_the_whole_answer_pays_the_full_price(axe):
    truth, points, normals = axe
    assert Settings(detail=0).whole_cost() == pytest.approx(Settings(detail=0).primitive_cost())
    assert Settings(detail=1).whole_cost() == pytest.approx(Settings(detail=1).primitive_cost() / 10)
    details = {}
    out = postprocess_stage(truth.copy(), points, normals, Settings(detail=0), {}, details)
    assert details["source"] != "whole" and len(out) <= 2  # a few big blocks, as asked
