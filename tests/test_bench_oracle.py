"""bench_pipeline: the perfect decoder (--decoder truth) starts post-processing from the true parts; --max-primitives bounds the answers; results are saved as they come."""
import json
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "bench"))
import bench_pipeline  # noqa: E402


def test_a_perfect_decoder_is_the_truth_and_refinement_starts_from_it(tmp_path):
    # one tuning object (a humanoid of 8 parts): the 'model' row is the truth itself
    bench_pipeline.main(["--count", "1", "--first-seed", "10700003", "--decoder", "truth", "--no-images",
                         "--out", str(tmp_path)])
    (row,) = json.loads((tmp_path / "results.json").read_text()).values()
    truth = row["model"]
    assert truth["primitives"] == truth["true_primitives"] == 8
    assert truth["rand_index"] > 0.97 and truth["segmentation_covering"] > 0.95
    assert truth["chamfer"] < 0.025  # the sampling floor: the answer is exact
    refined = row["refined"]
    assert refined["count_within_30"] == 1.0 and refined["rand_index"] > 0.95
    assert "a perfect decoder" in (tmp_path / "README.md").read_text()


def test_a_perfect_decoder_needs_objects_whose_truth_is_known(capsys):
    with pytest.raises(SystemExit):
        bench_pipeline.main(["--meshes", "examples", "--decoder", "truth"])
    assert "--decoder truth needs synthetic objects" in capsys.readouterr().err


def test_a_run_killed_halfway_keeps_what_it_scored(tmp_path, monkeypatch):
    def evaluate(item, args, draw=True):
        if item[0].startswith("10700001"):
            raise KeyboardInterrupt  # the session ends during the second object
        return item[0], {"refined": {"chamfer": 0.03}}

    monkeypatch.setattr(bench_pipeline, "evaluate", evaluate)
    with pytest.raises(KeyboardInterrupt):
        bench_pipeline.main(["--count", "3", "--first-seed", "10700000", "--no-images", "--out", str(tmp_path)])
    saved = json.loads((tmp_path / "results.json").read_text())
    assert list(saved) == ["10700000_train"] and saved["10700000_train"]["refined"]["chamfer"] == 0.03
    assert not (tmp_path / "results.json.part").exists()


def test_max_primitives_bounds_the_decoded_and_the_refined_answer(tmp_path):
    # a tuning train: the decoder runs to the default limit of 64 on it
    bench_pipeline.main(["--count", "1", "--first-seed", "10700000", "--max-primitives", "5", "--no-images",
                         "--out", str(tmp_path)])
    (row,) = json.loads((tmp_path / "results.json").read_text()).values()
    assert row["model"]["primitives"] == 5 and 1 <= row["refined"]["primitives"] <= 5
    assert '"max_primitives": 5' in (tmp_path / "README.md").read_text()


def test_turn_turns_an_input_and_its_truth_alike():
    from primitive_anything_addon.core.primitives import Assembly

    truth = Assembly([0], [[1.0, 0.0, 0.5]], [[0.0, 0.0, 0.0]], [[0.5, 0.1, 0.2]])
    v, t = bench_pipeline.turned(np.array([[1.0, 0.0, 0.5], [0.0, 2.0, 0.0]]), truth, 90.0)
    np.testing.assert_allclose(v, [[0.0, 1.0, 0.5], [-2.0, 0.0, 0.0]], atol=1e-12)
    np.testing.assert_allclose(t.translation, [[0.0, 1.0, 0.5]], atol=1e-12)
    np.testing.assert_allclose(t.matrices()[0][:3, :3] @ np.diag(1 / truth.scale[0]), [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    assert bench_pipeline.turned(v, None, 10.0)[1] is None


def test_model_only_scores_the_decoder_alone_as_the_full_run_does(tmp_path):
    # the quick screen's 'model' row is the full run's to the last digit, and nothing is refined
    full, quick = tmp_path / "full", tmp_path / "quick"
    bench_pipeline.main(["--count", "1", "--first-seed", "10700003", "--images", "1", "--out", str(full)])
    bench_pipeline.main(["--count", "1", "--first-seed", "10700003", "--images", "1", "--model-only", "--out", str(quick)])
    (a,) = json.loads((full / "results.json").read_text()).values()
    (b,) = json.loads((quick / "results.json").read_text()).values()
    assert set(b) == {"model", "box"}
    assert {k: v for k, v in b["model"].items() if k != "seconds"} == {k: v for k, v in a["model"].items() if k != "seconds"}
    report = (quick / "README.md").read_text()
    assert "| refined |" not in report and "samples | model)" in report
    assert len(os.listdir(quick / "images")) == 1
