"""The headless batch script, end to end, in a separate bpy-module process.

    .venv/bin/python -m pytest blender_tests/test_addon_batch.py -q
"""
from addon_fixtures import *  # noqa: F401,F403  (first: it redirects Blender's user folder)
from addon_fixtures import ROOT, make_chair

import os
import subprocess
import sys

import bpy
import numpy as np
import pytest

SCRIPT = ROOT / "scripts" / "batch_abstract.py"
FAST = ["--points", "1024", "--max-primitives", "4", "--no-refine", "--no-symmetry", "--no-snap"]


@pytest.fixture
def scene_file(clean_scene, tmp_path):
    bpy.ops.mesh.primitive_monkey_add(location=(3.0, 0.0, 0.0))
    make_chair()
    bpy.ops.object.camera_add()
    path = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
    return path


def batch(*args, tmp_path):
    env = {**os.environ, "BLENDER_USER_RESOURCES": str(tmp_path / "user")}
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True,
                          text=True, timeout=120, env=env, cwd=tmp_path)


def test_batch_writes_blend_json_and_glb(scene_file, tiny_model_dir, tmp_path):
    outs = [tmp_path / "out" / "result.blend", tmp_path / "out" / "result.json", tmp_path / "out" / "result.glb"]
    proc = batch(scene_file, "--objects", "Suzanne", "Chair", "--out", *outs, "--weights", tiny_model_dir,
                 "--seed", "3", "--name-prefix", "blk_", *FAST, tmp_path=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "abstracted 2 object(s) into 8 primitives" in proc.stdout
    assert outs[2].read_bytes()[:4] == b"glTF"
    io = core("assembly_io")
    per_source = {}
    for name in ("Suzanne", "Chair"):
        assembly, meta = io.read_json(tmp_path / "out" / f"result_{name}.json")
        assert len(assembly) == 4 and meta["source"] == name
        per_source[name] = assembly
    bpy.ops.wm.open_mainfile(filepath=str(outs[0]))
    for name, assembly in per_source.items():
        _, prims = primitives_of(name)
        world = np.array([np.array(o.matrix_world) for o in prims])
        np.testing.assert_allclose(world, assembly.matrices(), atol=1e-5)
        assert all(o.name.startswith(f"blk_{name}_") for o in prims)
    assert "Camera" in bpy.data.objects and not [c for c in bpy.data.collections if c.get(SOURCE_PROP) == "Camera"]


def test_batch_defaults_to_every_mesh_and_one_json(scene_file, tiny_model_dir, tmp_path):
    proc = batch(scene_file, "--out", tmp_path / "all.json", "--weights", tiny_model_dir, *FAST, tmp_path=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in tmp_path.glob("all_*.json")) == ["all_Chair.json", "all_Suzanne.json"]


@pytest.mark.parametrize("args, message", [
    (["--objects", "Nobody"], "no object named Nobody"),
    (["--objects", "Camera"], "no surface to abstract in Camera (camera)"),
    (["--objects", "Chair", "--seed", "-1"], "--seed -1: must be between 0 and"),  # was clamped to 0 silently
    (["--objects", "Chair", "--points", "10"], "--points 10: must be between 256 and 200000"),
])
def test_batch_errors_exit_1_without_traceback(scene_file, tiny_model_dir, tmp_path, args, message):
    proc = batch(scene_file, *args, "--out", tmp_path / "x.blend", "--weights", tiny_model_dir, tmp_path=tmp_path)
    assert proc.returncode == 1
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.blend").exists()


def test_batch_rejects_unknown_formats(tmp_path):
    proc = batch("--out", tmp_path / "x.fbx", tmp_path=tmp_path)
    assert proc.returncode == 2 and "unknown format" in proc.stderr


def test_batch_json_names_from_object_names_with_slashes(scene_file, tiny_model_dir, tmp_path):
    """An object called 'Chair/Left' gave a ValueError traceback from pathlib."""
    bpy.ops.wm.open_mainfile(filepath=str(scene_file))
    bpy.data.objects["Chair"].name = "Chair/Left"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_file))
    proc = batch(scene_file, "--out", tmp_path / "all.json", "--weights", tiny_model_dir, *FAST, tmp_path=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in tmp_path.glob("all_*.json")) == ["all_Chair_Left.json", "all_Suzanne.json"]


def test_batch_abstracts_a_collection_instance_by_name(clean_scene, tiny_model_dir, tmp_path):
    bpy.ops.mesh.primitive_monkey_add()
    suzanne = bpy.context.active_object
    props = bpy.data.collections.new("Props")
    bpy.context.scene.collection.objects.unlink(suzanne)
    props.objects.link(suzanne)
    empty = bpy.data.objects.new("PropInstance", None)
    empty.instance_type, empty.instance_collection, empty.location = "COLLECTION", props, (2.0, 0.0, 0.0)
    bpy.context.scene.collection.objects.link(empty)  # Props itself is in no scene: only the instance shows it
    path = tmp_path / "instance.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
    proc = batch(path, "--objects", "PropInstance", "--out", tmp_path / "prop.json", "--weights", tiny_model_dir,
                 *FAST, tmp_path=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assembly, meta = core("assembly_io").read_json(tmp_path / "prop.json")
    assert len(assembly) == 4 and meta["source"] == "PropInstance"
    assert np.all(assembly.translation[:, 0] > 0.5)  # where the instance shows Suzanne, not where she is
