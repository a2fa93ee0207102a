"""Export / import of assemblies as the core's JSON, from Blender.

    .venv/bin/python -m pytest blender_tests/test_addon_io.py -q
"""
from addon_fixtures import *  # noqa: F401,F403  (first: it redirects Blender's user folder)
from addon_fixtures import select_only

import json

import bpy
import numpy as np
import pytest

FAST = dict(n_points=1024, max_primitives=5, refine=False, symmetry=False, snap=False)


def abstracted_suzanne():
    bpy.ops.mesh.primitive_monkey_add(location=(0.5, 1.0, -1.0), rotation=(0.3, 0.0, 0.2))
    suzanne = bpy.context.active_object
    run_abstract([suzanne], seed=2, **FAST)
    return suzanne, primitives_of("Suzanne")[1]


def export(objs, path):
    select_only(objs)
    with bpy.context.temp_override(selected_objects=list(objs)):
        return bpy.ops.export_scene.primitive_anything_json(filepath=str(path))


def world(objs):
    bpy.context.view_layer.update()
    return np.array([np.array(o.matrix_world) for o in objs])


def test_export_from_the_source_round_trips(tiny, tmp_path):
    suzanne, prims = abstracted_suzanne()
    path = tmp_path / "suzanne.json"
    assert export([suzanne], path) == {"FINISHED"}
    assembly, meta = core("assembly_io").read_json(path)
    np.testing.assert_allclose(assembly.matrices(), world(prims), atol=1e-5)
    assert [core("primitives").KINDS[k] for k in assembly.kinds] == [o[KIND_PROP] for o in prims]
    assert meta["sources"] == ["Suzanne"] and meta["settings"]["seed"] == 2

    before = len(bpy.data.objects)
    assert bpy.ops.import_scene.primitive_anything_json(filepath=str(path)) == {"FINISHED"}
    coll = bpy.data.collections["suzanne"]
    imported = sorted(coll.objects, key=lambda o: o[INDEX_PROP])
    assert len(bpy.data.objects) == before + len(prims)
    assert all(o.parent is None for o in imported)
    np.testing.assert_allclose(world(imported), world(prims), atol=1e-5)


def test_export_keeps_the_artists_edits(tiny, tmp_path):
    suzanne, prims = abstracted_suzanne()
    prims[0].location.x += 0.25
    prims[1].rotation_euler.z += 0.5
    suzanne.location.z += 1.0  # moving the parent moves its primitives
    export(prims, tmp_path / "edited.json")
    assembly, _ = core("assembly_io").read_json(tmp_path / "edited.json")
    np.testing.assert_allclose(assembly.matrices(), world(prims), atol=1e-5)


def test_export_needs_primitives(clean_scene, tmp_path):
    bpy.ops.mesh.primitive_monkey_add()
    with pytest.raises(RuntimeError, match="Select primitives"):
        export([bpy.context.active_object], tmp_path / "x.json")
    assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize("text, match", [
    ("not json", "not valid JSON"),
    (json.dumps({"format": "something else"}), "not a primitive assembly"),
    (json.dumps({"format": "primitive_anything.assembly", "version": 1, "rotation_mode": "XYZ",
                 "primitives": []}), "holds no primitives"),
])
def test_import_rejects_bad_files(clean_scene, tmp_path, text, match):
    path = tmp_path / "bad.json"
    path.write_text(text)
    before = counts()
    with pytest.raises(RuntimeError, match=match):
        bpy.ops.import_scene.primitive_anything_json(filepath=str(path))
    assert counts() == before


def test_import_missing_file(clean_scene, tmp_path):
    before = counts()
    with pytest.raises(RuntimeError, match="Could not read"):
        bpy.ops.import_scene.primitive_anything_json(filepath=str(tmp_path / "nope.json"))
    assert counts() == before


def test_import_turns_a_cli_file_like_blenders_importers_turn_its_source(clean_scene, tmp_path):
    """The CLI writes the primitives in the input file's own frame; Blender's glTF/OBJ importers
    turn the mesh (x, y, z) -> (x, -z, y) and its PLY/STL importers do not, so the primitives
    must turn the same way to line up (whatever up axis the model read the file with)."""
    io, prims = core("assembly_io"), core("primitives")
    tall = prims.Assembly([0], [[1.0, 2.0, 3.0]], [[0, 0, 0]], [[0.1, 0.5, 0.2]])  # tall along the file's y
    cases = {"obj_y": ("box.obj", "y"), "obj_z": ("box.obj", "z"), "ply_y": ("box.ply", "y"),
             "blender": ("Chair", None)}
    for name, (source, up) in cases.items():
        meta = {"source": source} if up is None else {"source": source, "up_axis": up}
        io.write_json(tmp_path / f"{name}.json", tall, metadata=meta)
        assert bpy.ops.import_scene.primitive_anything_json(filepath=str(tmp_path / f"{name}.json")) == {"FINISHED"}
    placed = {name: world([bpy.data.collections[name].objects[0]])[0] for name in cases}
    turned = io.up_to_z_matrix("y") @ tall.matrices()[0]
    np.testing.assert_allclose(turned[:3, 3], [1.0, -3.0, 2.0])
    for name in ("obj_y", "obj_z"):
        np.testing.assert_allclose(placed[name], turned, atol=1e-5)
    for name in ("ply_y", "blender"):
        np.testing.assert_allclose(placed[name], tall.matrices()[0], atol=1e-5)


def test_the_command_lines_glb_comes_into_blender_as_one_object_per_primitive(clean_scene, tmp_path):
    pytest.importorskip("trimesh")  # the command line's writer; Blender itself ships no trimesh
    io, prims = core("assembly_io"), core("primitives")
    a = prims.Assembly([0, 1, 2, 0], [[0, 0, 1], [1, 0, 0], [0, 2, 0], [-1, -1, 0.5]],
                       [[0.3, 0.0, 0.2], [0.0, 0.5, 0.0], [0.0, 0.0, 1.0], [1.2, -0.4, 0.1]],
                       [[0.5, 0.2, 0.1], [0.3, 0.3, 1.0], [0.4, 0.2, 0.3], [0.1, 0.6, 0.2]])
    path = tmp_path / "chair.glb"
    io.export_mesh(path, a, up="Y")  # as the command line writes it
    assert path.stat().st_size < 60_000  # three unit meshes (a 32-segment sphere the most), shared by the nodes
    bpy.ops.import_scene.gltf(filepath=str(path))
    imported = sorted((o for o in bpy.data.objects if o.type == "MESH"), key=lambda o: o.name)
    assert [o.name for o in imported] == ["chair_00_cuboid", "chair_01_cylinder", "chair_02_ellipsoid", "chair_03_cuboid"]
    bpy.context.view_layer.update()
    np.testing.assert_allclose(world(imported), a.matrices(), atol=1e-5)  # Blender's importer turns it Z-up again
    assert imported[0].data == imported[3].data
    # the nodes' extras come in as the add-on's own marks: primitives it exports and never abstracts
    assert [(o[KIND_PROP], o[INDEX_PROP]) for o in imported] == [
        ("cuboid", 0), ("cylinder", 1), ("ellipsoid", 2), ("cuboid", 3)]
    export(imported, tmp_path / "back.json")
    back, _ = io.read_json(tmp_path / "back.json")
    np.testing.assert_allclose(back.matrices(), a.matrices(), atol=1e-5)
    np.testing.assert_array_equal(back.kinds, a.kinds)
