"""bench_responsive: the delay a running job adds to each Python call of Blender's interface."""
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "bench"))
import bench_responsive  # noqa: E402

trimesh = pytest.importorskip("trimesh")


def test_it_times_the_main_threads_waits_beside_a_job(tiny_weights, tmp_path, capsys):
    trimesh.creation.box(extents=[1, 2, 3]).export(tmp_path / "box.ply")
    assert bench_responsive.main(["--meshes", str(tmp_path), "--names", "box", "--weights", str(tiny_weights)]) == 0
    row = capsys.readouterr().out.splitlines()[-1].split(" | ")
    assert row[0] == "| box" and row[1].endswith(" s") and row[4].endswith(" ms")
    with pytest.raises(SystemExit):
        bench_responsive.main(["--meshes", str(tmp_path), "--names", "nothing"])
