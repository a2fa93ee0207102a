"""compare_runs: paired differences between two bench_pipeline runs, with a bootstrap interval."""
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "bench"))
import compare_runs  # noqa: E402


def _run(path, chamfer, rand_index, extra=()):
    runs = {}
    for i, (cd, ri) in enumerate(zip(chamfer, rand_index)):
        runs[f"obj{i}"] = {"refined": {"chamfer": cd, "rand_index": ri, "primitives": 10}, "model": {"chamfer": 1.0}}
    for name in extra:
        runs[name] = {"refined": {"chamfer": 9.0, "rand_index": 0.0, "primitives": 1}}
    path.write_text(json.dumps(runs))
    return str(path)


def test_a_clear_gain_is_told_from_noise(tmp_path, capsys):
    rng = np.random.default_rng(1)
    cd = 0.03 + 0.005 * rng.random(80)
    ri = 0.8 + 0.1 * rng.random(80)
    a = _run(tmp_path / "a.json", cd, ri, extra=["only_in_a"])
    # B: every Chamfer lower by 0.002 (a real gain); RI moved by symmetric noise around zero
    b = _run(tmp_path / "b.json", cd - 0.002, ri + 0.02 * rng.standard_normal(80) * np.sign(rng.standard_normal(80)))
    out_json = tmp_path / "rows.json"
    assert compare_runs.main([a, b, "--json", str(out_json)]) == 0
    out = capsys.readouterr().out
    assert "80 objects in both runs (81 in A, 80 in B)" in out  # the unshared object is left out
    rows = {r["short"]: r for r in json.loads(out_json.read_text())["rows"]}
    assert abs(rows["CD"]["diff"] + 0.002) < 1e-9 and rows["CD"]["better"] == 80 and rows["CD"]["worse"] == 0
    assert compare_runs.verdict(rows["CD"]) == "better"
    assert rows["RI"]["low"] < rows["RI"]["diff"] < rows["RI"]["high"]
    assert compare_runs.verdict(rows["primitives"]) == "noise" and rows["primitives"]["better"] is None
    # a score no object has is skipped, not reported as zero
    assert "SC" not in rows


def test_runs_sharing_no_object_fail_with_one_line(tmp_path, capsys):
    a = _run(tmp_path / "a.json", [0.03], [0.9])
    (tmp_path / "b.json").write_text(json.dumps({"other": {"refined": {"chamfer": 0.03}}}))
    assert compare_runs.main([a, str(tmp_path / "b.json")]) == 2
    assert "share no objects" in capsys.readouterr().err
    assert compare_runs.main([a, str(tmp_path / "missing.json")]) == 2
