"""bench_stages: where a run's time goes, stage by stage (the progress bar's shares)."""
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "bench"))
import bench_stages  # noqa: E402

trimesh = pytest.importorskip("trimesh")


def test_every_run_enters_the_stages_in_order(tiny_weights, tmp_path, capsys):
    trimesh.creation.box(extents=[1, 2, 3]).export(tmp_path / "box.ply")
    bench_stages.main(["--meshes", str(tmp_path), "--weights", str(tiny_weights), "--write"])
    out = capsys.readouterr().out
    assert "1 inputs, median" in out and "s apart (how long a cancel can wait)" in out
    rows = [line.split(" | ") for line in out.splitlines() if line.startswith("| ") and "---" not in line]
    stages = [r[0].strip("| ") for r in rows[1:]]
    assert stages[:4] == ["sampling", "model", "refine", "complete"]
    shares = [float(r[2]) for r in rows[1:]]
    assert shares == sorted(shares) and shares[0] == 0.0
    assert "STAGES = {" in out
    with pytest.raises(SystemExit):
        bench_stages.main([])
