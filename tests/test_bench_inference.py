"""bench_inference: times inference alone and checks that an engine change decodes the same answers."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "bench"))
import bench_inference  # noqa: E402


def test_timing_saves_and_compares_the_kept_tokens(tmp_path, tiny_weights, capsys):
    saved = tmp_path / "tokens.npz"
    args = ["--count", "2", "--weights", str(tiny_weights)]
    assert bench_inference.main(args + ["--tokens", str(saved)]) == 0
    out = capsys.readouterr().out
    assert "2 objects, 4 attempts each" in out and "per object: median" in out
    assert bench_inference.main(args + ["--compare", str(saved)]) == 0
    assert ": 2 of 2" in capsys.readouterr().out

    # a changed answer is reported and fails the run
    with np.load(saved) as data:
        tokens = {k: data[k] for k in data.files}
    first = sorted(tokens)[0]
    tokens[first] = tokens[first][:-1] if len(tokens[first]) else np.zeros((1, 10), np.int64)
    np.savez(tmp_path / "changed.npz", **tokens)
    assert bench_inference.main(args + ["--compare", str(tmp_path / "changed.npz")]) == 1
    assert ": 1 of 2" in capsys.readouterr().out
