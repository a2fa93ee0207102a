"""Bad input: a clear error report (RuntimeError in background mode), never a changed scene.

    .venv/bin/python -m pytest blender_tests/test_addon_bad_input.py -q
"""
from addon_fixtures import *  # noqa: F401,F403  (first: it redirects Blender's user folder)
from addon_fixtures import ROOT, make_chair, select_only

import sys
import time
import tracemalloc

import bpy
import numpy as np
import pytest

sys.path.insert(0, str(ROOT / "bench"))
from bench_read import grid  # noqa: E402  (a million-face mesh in a fraction of a second)

FAST = dict(n_points=1024, max_primitives=4, refine=False, symmetry=False, snap=False)


def assert_refused(objs, match, **kwargs):
    """The operator reports an error matching `match` and changes nothing."""
    before = counts()
    snaps = [snapshot(o) for o in objs if o.type in {"MESH", "CURVE", "FONT", "META", "SURFACE"}]
    with pytest.raises(RuntimeError, match=match):
        run_abstract(objs, **{**FAST, **kwargs})
    assert counts() == before
    assert not [c for c in bpy.data.collections if SOURCE_PROP in c]
    for snap in snaps:
        obj = bpy.data.objects[snap["name"]]
        np.testing.assert_array_equal(np.array(obj.matrix_world), snap["matrix"])
        assert obj.hide_get() == snap["hidden"]


def test_nothing_selected(tiny):
    bpy.ops.mesh.primitive_monkey_add()
    select_only([])
    before = counts()
    with pytest.raises(RuntimeError, match="Select one or more"):
        bpy.ops.object.primitive_anything_abstract()
    assert counts() == before


def test_object_without_a_surface(tiny):
    bpy.ops.object.empty_add()
    assert_refused([bpy.context.active_object], "Select a mesh")


def test_curve_without_extrusion(tiny):
    bpy.ops.curve.primitive_bezier_curve_add()
    assert_refused([bpy.context.active_object], "has no faces.*Extrude or Bevel")


def test_empty_text(tiny):
    bpy.ops.object.text_add()
    text = bpy.context.active_object
    text.data.body = ""
    text.data.extrude = 0.1
    assert_refused([text], "has no faces")


def test_empty_mesh(tiny):
    obj = make_mesh_object("Empty Mesh", [], [])
    assert_refused([obj], "^Error: Empty Mesh: the object has no faces$")


def test_single_triangle(tiny):
    obj = make_mesh_object("Triangle", [(0, 0, 0), (1, 0, 0), (0, 1, 0.3)], [(0, 1, 2)])
    assert_refused([obj], "Triangle: .*flat")


def test_flat_plane(tiny):
    bpy.ops.mesh.primitive_grid_add(rotation=(0.3, 0.2, 0.1))
    assert_refused([bpy.context.active_object], "flat")


def test_nan_coordinates(tiny):
    bpy.ops.mesh.primitive_monkey_add()
    obj = bpy.context.active_object
    co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", co)
    co[5] = np.nan
    obj.data.vertices.foreach_set("co", co)
    obj.data.update()
    assert_refused([obj], "Suzanne: the mesh has NaN or infinite coordinates")


def test_huge_coordinates(tiny):
    bpy.ops.mesh.primitive_monkey_add()
    obj = bpy.context.active_object
    obj.scale = (1e12, 1e12, 1e12)
    assert_refused([obj], "beyond")
    huge = make_mesh_object("Huge", [(0, 0, 0), (1e30, 0, 0), (0, 1e30, 0), (0, 0, 1e30)],
                            [(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)])
    assert_refused([huge], "beyond")


def test_one_bad_object_cancels_all(tiny):
    bpy.ops.mesh.primitive_monkey_add()
    suzanne = bpy.context.active_object
    chair = make_chair()
    bpy.ops.mesh.primitive_plane_add(location=(5, 0, 0))
    assert_refused([suzanne, chair, bpy.context.active_object], "Plane: .*flat")


def test_missing_weights(tiny, tmp_path):
    set_weights_dir(tmp_path)
    bpy.ops.mesh.primitive_monkey_add()
    assert_refused([bpy.context.active_object], "model could not be loaded: model file missing")


def test_corrupt_weights(tiny, tiny_model_dir, tmp_path):
    (tmp_path / "model.json").write_bytes((tiny_model_dir / "model.json").read_bytes())
    (tmp_path / "model.npz").write_bytes((tiny_model_dir / "model.npz").read_bytes()[:5000])
    set_weights_dir(tmp_path)
    bpy.ops.mesh.primitive_monkey_add()
    assert_refused([bpy.context.active_object], "model could not be loaded: .*corrupt")


def test_million_faces_finish_with_bounded_memory(tiny):
    obj = grid(1001, "Terrain")
    assert len(obj.data.polygons) == 1_000_000
    tracemalloc.start()
    start = time.perf_counter()
    try:
        run_abstract([obj], **FAST)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    seconds = time.perf_counter() - start
    _, prims = primitives_of("Terrain")
    assert len(prims) == FAST["max_primitives"]
    print(f"million faces: {seconds:.1f} s, peak traced memory {peak / 1e6:.0f} MB")
    assert peak < 250e6, f"peak NumPy/Python memory {peak / 1e6:.0f} MB"
    assert seconds < 60
