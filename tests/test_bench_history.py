"""bench_history: decoding that continues a given history keeps it and decodes the rest as free decoding would."""
import json
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "bench"))
import bench_history  # noqa: E402
from bench_pipeline import synthetic_inputs  # noqa: E402

from primitive_anything_addon.core import pipeline, tokenizer  # noqa: E402
from primitive_anything_addon.core.decoding import DecodeOptions  # noqa: E402
from primitive_anything_addon.core.engine import load_model  # noqa: E402


@pytest.fixture(scope="module")
def humanoid():
    # a tuning object of 8 parts, as test_bench_oracle uses
    name, v, f, truth = next(synthetic_inputs(1, 10_700_003))
    model = load_model()
    points, normals, M = pipeline.input_samples(v, f, pipeline.Settings())
    sub = pipeline.decoder_samples(points, model, 0)
    return model, points[sub], normals[sub], tokenizer.encode(truth.transformed(M)), (v, f, truth)


def test_no_history_is_free_greedy_decoding(humanoid):
    model, p, n, _, _ = humanoid
    free = model.generate(p, n, DecodeOptions(max_primitives=64))
    np.testing.assert_array_equal(bench_history.continue_rows(model, p, n, [], 64), free)


def test_a_forced_history_is_kept_and_continued(humanoid):
    model, p, n, true_rows, _ = humanoid
    out = bench_history.continue_rows(model, p, n, true_rows[:4], 64)
    np.testing.assert_array_equal(out[:4], true_rows[:4])
    assert 4 < len(out) <= 64
    assert len(bench_history.continue_rows(model, p, n, true_rows[:4], 5)) == 5  # the limit holds


def test_the_true_parts_lie_on_the_input_and_the_decoded_ones_farther(humanoid):
    model, _, _, _, (v, f, truth) = humanoid
    whole = bench_history.measure(model, v, f, truth, share=1.0, max_primitives=64)
    assert whole["forced_rows"] == whole["true"] == 8 and whole["forced"] >= 8 and whole["truth_within_30"] == 1.0
    half = bench_history.measure(model, v, f, truth, share=0.5, max_primitives=64)
    assert half["forced_rows"] == 4
    # the truth's own later parts are the floor: the input's sample spacing, nothing more
    assert half["truth_distance"] < 0.03 and half["truth_placed"] > 0.9
    assert half["truth_distance"] < min(half["free_distance"], half["forced_distance"])


def test_the_report_and_its_json(tmp_path, capsys):
    out = tmp_path / "h.json"
    means = bench_history.main(["--count", "4", "--first-seed", "10700003", "--share", "0.5", "--json", str(out)])
    saved = json.loads(out.read_text())
    assert saved["means"] == pytest.approx(means, nan_ok=True)
    assert all(r["forced_rows"] == round(0.5 * r["true"]) for r in saved["objects"].values())
    assert "| the truth's first 50%, then greedy |" in capsys.readouterr().out
    assert all(0 <= r["forced_later_within_30"] <= 1 for r in saved["objects"].values())


def test_a_share_outside_0_1_is_refused(capsys):
    with pytest.raises(SystemExit):
        bench_history.main(["--share", "1.5"])
    assert "--share must be between 0 and 1" in capsys.readouterr().err
