"""bench_inside: the inside read from the samples, scored against the true primitives."""
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "bench"))
import bench_inside  # noqa: E402


def test_the_winding_number_holds_where_the_nearest_normal_fails():
    """The first two tuning objects, a train and a staircase: behind the nearest sample's
    normal reads the wedges past every tread's edge as inside (IoU 0.39 and 0.24 here); the
    winding number reads 0.84 and 0.95."""
    winding = {name: score for name, score, _ in bench_inside.evaluate(2, bench_inside.TUNING_SEED)}
    nearest = {name: score for name, score, _ in bench_inside.evaluate(2, bench_inside.TUNING_SEED, "nearest")}
    assert sorted(winding) == sorted(nearest) == ["10700000_train", "10700001_stairs"]
    for name in winding:
        assert winding[name] > 0.8
        assert winding[name] > nearest[name] + 0.3


def test_the_summary_line(capsys):
    bench_inside.main(["--count", "1", "--rule", "nearest"])
    assert capsys.readouterr().out.splitlines()[-1].startswith("nearest: 1 objects, volume IoU mean")
    assert bench_inside.volume.SOFTEN == pytest.approx(0.5)
