"""bench/bench_read.py: the time a click holds the main thread reading the selection."""
from addon_fixtures import *  # noqa: F401,F403  (first: it redirects Blender's user folder)
from addon_fixtures import ROOT

import sys

sys.path.insert(0, str(ROOT / "bench"))
import bench_read  # noqa: E402


def test_it_times_a_mesh_a_scatter_and_a_collection_instance(clean_scene, capsys):
    assert bench_read.main(["--grid", "21", "--scatter", "5", "--others", "10", "--repeat", "1"]) == 0
    rows = [r.split(" | ") for r in capsys.readouterr().out.splitlines()[2:]]
    assert [r[0] for r in rows] == ["| 400 quads", "| 25 instanced cubes", "| a collection instance among 10 objects"]
    assert [r[1] for r in rows] == ["800", "300", "980"]  # Suzanne's 968 triangles and the nested cube's 12
    assert all(float(r[3].rstrip(" |")) >= 0 for r in rows)
