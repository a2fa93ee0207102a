"""The abstract operator on real Blender objects, against the core engine on the same input.

    .venv/bin/python -m pytest blender_tests/test_addon_operator.py -q
"""
from addon_fixtures import *  # noqa: F401,F403  (first: it redirects Blender's user folder)
from addon_fixtures import make_chair
from helpers.layout import draw

import importlib.util
import json

import bpy
import numpy as np
import pytest

# Fast settings for the tiny model; refinement stages are tested by the core's own tests.
FAST = dict(n_points=1024, max_primitives=6, refine=False, symmetry=False, snap=False)


def core_settings(**kwargs):
    """The core Settings the operator should use: the scene's panel values, then kwargs."""
    pipeline = core("pipeline")
    panel = bpy.context.scene.primitive_anything
    names = [f for f in pipeline.Settings.__dataclass_fields__ if hasattr(panel, f)]
    values = {n: getattr(panel, n) for n in names}
    values.update({k: v for k, v in kwargs.items() if k in names})
    return pipeline.Settings(**values)


def expected(obj, model, **kwargs):
    v, f = world_triangles(obj)
    return core("pipeline").abstract_mesh(v, f, core_settings(**kwargs), model=model).assembly


def check_matches(source, assembly, parented=True, prefix=""):
    kinds = core("primitives").KINDS
    coll, prims = primitives_of(source.name)
    assert coll.name == source.name
    assert len(prims) == len(assembly) > 0
    for i, obj in enumerate(prims):
        kind = kinds[assembly.kinds[i]]
        assert obj.name == obj.data.name == f"{prefix}{source.name}_{i:02d}_{kind}"
        assert obj[KIND_PROP] == kind
        assert obj.rotation_mode == "XYZ"
        np.testing.assert_allclose(obj.location, assembly.translation[i], rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(obj.rotation_euler, assembly.rotation[i], rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(obj.scale, assembly.scale[i], rtol=1e-5, atol=1e-6)
        assert obj.material_slots[0].material.name == f"Primitive {kind.capitalize()}"
        assert (obj.parent == source) if parented else (obj.parent is None)
    bpy.context.view_layer.update()
    world = np.array([np.array(o.matrix_world) for o in prims])
    np.testing.assert_allclose(world, assembly.matrices(), rtol=1e-4, atol=1e-4)
    return prims


def assert_unchanged(before, obj):
    after = snapshot(obj)
    np.testing.assert_array_equal(after["matrix"], before["matrix"])
    np.testing.assert_array_equal(after["v"], before["v"])
    np.testing.assert_array_equal(after["f"], before["f"])
    for key in ("data", "modifiers", "name", "hidden", "parent"):
        assert after[key] == before[key], key


def test_suzanne_matches_the_core(tiny, capfd):
    bpy.ops.mesh.primitive_monkey_add(location=(1.0, -2.0, 0.5), rotation=(0.4, 0.1, -0.3), scale=(1.2, 1.2, 1.2))
    suzanne = bpy.context.active_object
    before = snapshot(suzanne)
    assert run_abstract([suzanne], seed=7, **FAST) == {"FINISHED"}
    assert "Made 6 primitives from 'Suzanne'" in capfd.readouterr().out
    check_matches(suzanne, expected(suzanne, tiny, seed=7, **FAST))
    assert_unchanged(before, suzanne)
    assert suzanne.select_get() and bpy.context.view_layer.objects.active == suzanne


def test_chair_with_modifier_matches_the_core(tiny):
    chair = make_chair()
    bevel = chair.modifiers.new("Bevel", "BEVEL")
    bevel.width = 0.01
    v, _ = world_triangles(chair)
    assert len(v) != len(chair.data.vertices)  # the modifier changes what is abstracted
    before = snapshot(chair)
    run_abstract([chair], **FAST)
    prims = check_matches(chair, expected(chair, tiny, **FAST))
    assert_unchanged(before, chair)
    inverse = np.linalg.inv(np.array(chair.matrix_world))
    np.testing.assert_allclose(np.array(prims[0].matrix_parent_inverse), inverse, rtol=1e-5, atol=1e-5)


def test_a_mirrored_object_is_read_wound_outward(tiny):
    # S X -1: Blender leaves the faces as they are, so in world space they face inward.
    bpy.ops.mesh.primitive_monkey_add(location=(0.5, 0.0, 0.2), rotation=(0.2, 0.0, 0.4))
    suzanne = bpy.context.active_object
    suzanne.scale.x = -1.0  # the object's scale (the add operator's own would go into the mesh)
    bpy.context.view_layer.update()
    before = snapshot(suzanne)
    run_abstract([suzanne], seed=3, **FAST)
    v, f = world_triangles(suzanne)
    wound_back = core("pipeline").abstract_mesh(v, f[:, ::-1], core_settings(seed=3, **FAST), model=tiny).assembly
    check_matches(suzanne, wound_back)
    assert_unchanged(before, suzanne)


def test_primitive_meshes_are_blenders_canonical_shapes(tiny):
    bpy.ops.mesh.primitive_monkey_add()
    run_abstract([bpy.context.active_object], **FAST)
    _, prims = primitives_of("Suzanne")
    for obj in prims:
        co = np.array([v.co for v in obj.data.vertices])
        np.testing.assert_allclose(np.abs(co).max(0), 1.0, atol=1e-6)
        n = {"cuboid": 8, "cylinder": 64, "ellipsoid": 32 * 15 + 2}[obj[KIND_PROP]]
        assert len(co) == n
        assert obj.data.users == 1  # each primitive edits on its own


def test_output_options(tiny):
    bpy.ops.mesh.primitive_monkey_add(location=(0.0, 0.0, 1.0), rotation=(0.2, 0.0, 0.0))
    suzanne = bpy.context.active_object
    run_abstract([suzanne], parent_to_source=False, hide_source=True, color_per_primitive=True, **FAST)
    prims = check_matches(suzanne, expected(suzanne, tiny, **FAST), parented=False)
    assert suzanne.hide_get()
    assert len({tuple(round(c, 4) for c in o.color) for o in prims}) == len(prims)


def test_a_renamed_source_still_replaces_its_result(tiny):
    bpy.ops.mesh.primitive_monkey_add()
    suzanne = bpy.context.active_object
    run_abstract([suzanne], **FAST)
    suzanne.name = "Monkey"
    run_abstract([suzanne], **FAST)
    assert [c.name for c in bpy.data.collections if c.get(SOURCE_PROP)] == ["Monkey"]
    check_matches(suzanne, expected(suzanne, tiny, **FAST))
    bpy.ops.mesh.primitive_monkey_add()  # a new object under the old name is another source
    other = bpy.context.active_object
    other.name = "Suzanne"
    run_abstract([other], **FAST)
    assert sorted(c.name for c in bpy.data.collections if c.get(SOURCE_PROP)) == ["Monkey", "Suzanne"]


def test_name_prefix(tiny):
    bpy.ops.mesh.primitive_monkey_add()
    suzanne = bpy.context.active_object
    for prefix in ("blk_", "blk_", ""):  # again with it (the names settle once the old ones are gone), then without
        run_abstract([suzanne], name_prefix=prefix, **FAST)
        check_matches(suzanne, expected(suzanne, tiny, **FAST), prefix=prefix)
    assert len([c for c in bpy.data.collections if c.get(SOURCE_PROP) == "Suzanne"]) == 1
    assert not any(o.name.startswith("blk_") for o in bpy.data.objects)


def test_a_source_with_the_longest_name_keeps_each_primitive_s_index_and_kind(tiny):
    # Blender cuts names at 63 bytes before 5.0 (255 since): the source's part gives way, at a
    # whole character, so that the names stay distinct without .001 and end as they always do
    limit = importlib.import_module(f"{MODULE}.blender.objects").name_bytes()
    source = make_chair("Stuhl_" + "ä" * ((limit - 6) // 2))
    assert len(source.name.encode()) >= limit - 1
    for prefix in ("", "blk_", "blk_"):  # the second blk_ run replaces the first and settles the names
        run_abstract([source], name_prefix=prefix, max_primitives=12)
        coll, prims = primitives_of(source.name)
        assert coll.name == source.name
        for i, obj in enumerate(prims):
            tail = f"_{i:02d}_{obj[KIND_PROP]}"
            assert obj.name.endswith(tail) and obj.name.startswith(prefix + "Stuhl_ä"), obj.name
            assert len(obj.name.encode()) <= limit and obj.data.name == obj.name
    assert len(bpy.data.objects) == 1 + len(prims)


def test_rerun_replaces_the_previous_result(tiny):
    bpy.ops.mesh.primitive_monkey_add()
    suzanne = bpy.context.active_object
    run_abstract([suzanne], **FAST)
    meshes = len(bpy.data.meshes)
    run_abstract([suzanne], seed=1, **FAST)
    coll, prims = primitives_of("Suzanne")
    assert coll.name == "Suzanne" and prims[0].name == f"Suzanne_00_{prims[0][KIND_PROP]}"
    assert len(bpy.data.meshes) == meshes
    run_abstract([suzanne], replace_previous=False, **FAST)
    assert len([c for c in bpy.data.collections if c.get(SOURCE_PROP) == "Suzanne"]) == 2


def test_a_rerun_with_only_output_options_changed_reuses_the_answer(tiny):
    # what Adjust Last Operation does when Hide Source or Colour per Primitive is ticked
    cache = importlib.import_module(f"{MODULE}.blender.operators").results_cache()
    cache.clear()
    chair = make_chair()
    run_abstract([chair], **FAST)
    hits = cache.hits
    run_abstract([chair], seed=2, **FAST)  # another setting: worked out anew
    assert cache.hits == hits
    run_abstract([chair], seed=2, hide_source=True, color_per_primitive=True, **FAST)
    assert cache.hits == hits + 1 and chair.hide_get()
    prims = check_matches(chair, expected(chair, tiny, seed=2, **FAST))
    assert len({tuple(round(c, 4) for c in o.color) for o in prims}) == len(prims)
    chair.location.x += 1.0  # moved: other world geometry, another question
    run_abstract([chair], seed=2, **FAST)
    assert cache.hits == hits + 1
    check_matches(chair, expected(chair, tiny, seed=2, **FAST))


def test_rerun_keeps_what_the_artist_added(tiny):
    bpy.ops.mesh.primitive_monkey_add()
    suzanne = bpy.context.active_object
    run_abstract([suzanne], **FAST)
    coll, _ = primitives_of("Suzanne")
    lamp = bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", "POINT"))
    coll.objects.link(lamp)
    run_abstract([suzanne], seed=4, **FAST)
    assert bpy.data.objects.get("Lamp") is not None and lamp.users_collection[0].name == "Suzanne"
    _, prims = primitives_of("Suzanne")  # the new result, tagged; the old collection is untagged
    assert len(prims) == FAST["max_primitives"] and all(KIND_PROP in o for o in prims)
    assert not [o for o in lamp.users_collection[0].objects if KIND_PROP in o]


def test_several_objects_and_skipped_ones(tiny, capfd):
    bpy.ops.mesh.primitive_monkey_add(location=(3.0, 0.0, 0.0))
    suzanne = bpy.context.active_object
    chair = make_chair()
    bpy.ops.object.camera_add()
    camera = bpy.context.active_object
    run_abstract([suzanne, chair, camera], **FAST)
    out = capfd.readouterr().out
    assert "from 2 objects" in out and "skipped 1 other" in out
    check_matches(suzanne, expected(suzanne, tiny, **FAST))
    check_matches(chair, expected(chair, tiny, **FAST))


def test_primitives_are_not_abstracted_again(tiny):
    bpy.ops.mesh.primitive_monkey_add()
    suzanne = bpy.context.active_object
    run_abstract([suzanne], **FAST)
    _, prims = primitives_of("Suzanne")
    name = prims[0].name
    run_abstract([suzanne, prims[0]], **FAST)  # a box-selection that caught a primitive
    assert not [c for c in bpy.data.collections if c.get(SOURCE_PROP) == name]


def test_curve_text_and_metaball_through_their_evaluated_mesh(tiny):
    bpy.ops.curve.primitive_bezier_circle_add(location=(0.0, 0.0, 0.0))
    curve = bpy.context.active_object
    curve.data.bevel_depth = 0.2
    bpy.ops.object.text_add(location=(3.0, 0.0, 0.0))
    text = bpy.context.active_object
    text.data.extrude = 0.1
    bpy.ops.object.metaball_add(location=(-3.0, 0.0, 0.0))
    ball = bpy.context.active_object
    for obj in (curve, text, ball):
        run_abstract([obj], **FAST)
        # Blender moves children of a path curve along the path, so curves stay unparented.
        check_matches(obj, expected(obj, tiny, **FAST), parented=obj.type != "CURVE")


def test_panel_settings_apply_unless_passed(tiny):
    bpy.context.scene.primitive_anything.max_primitives = 3
    bpy.ops.mesh.primitive_monkey_add()
    suzanne = bpy.context.active_object
    fast = {k: v for k, v in FAST.items() if k != "max_primitives"}
    run_abstract([suzanne], **fast)
    assert len(primitives_of("Suzanne")[1]) == 3
    run_abstract([suzanne], max_primitives=5, **fast)
    assert len(primitives_of("Suzanne")[1]) == 5
    coll = primitives_of("Suzanne")[0]
    assert json.loads(coll["primitive_anything_settings"])["max_primitives"] == 5


def test_operator_is_one_undo_step(installed):
    cls = bpy.types.OBJECT_OT_primitive_anything_abstract
    assert cls.bl_idname == "object.primitive_anything_abstract"
    assert cls.bl_label == "Abstract to Primitives"
    assert {"REGISTER", "UNDO"} <= set(cls.bl_options)


def test_panel_defaults_equal_the_core_defaults(installed):
    defaults = core("pipeline").Settings()
    group = bpy.context.scene.primitive_anything.bl_rna.properties
    op = bpy.ops.object.primitive_anything_abstract.get_rna_type().properties
    shared = [p.identifier for p in group if hasattr(defaults, p.identifier)]
    assert {"n_points", "seed", "temperature", "top_k", "top_p", "max_primitives", "quality",
            "refine", "refine_strength", "detail", "symmetry", "snap", "complete"} <= set(shared)
    for name in shared:
        want = getattr(defaults, name)
        assert group[name].default == pytest.approx(want) if not isinstance(want, str) else group[name].default == want
        assert op[name].default == group[name].default


@pytest.mark.skipif(any(importlib.util.find_spec(f"primitive_anything_addon.core.{m}") is None
                        for m in ("refine", "symmetry", "snapping")),
                    reason="the core's refinement stages are not there yet")
def test_default_settings_with_refinement(tiny):
    bpy.ops.mesh.primitive_monkey_add(rotation=(0.0, 0.0, 0.5))
    suzanne = bpy.context.active_object
    run_abstract([suzanne], max_primitives=6)
    check_matches(suzanne, expected(suzanne, tiny, max_primitives=6))


def test_bundled_model_on_suzanne(clean_scene, bundled_model):
    bpy.ops.mesh.primitive_monkey_add()
    suzanne = bpy.context.active_object
    run_abstract([suzanne])
    check_matches(suzanne, expected(suzanne, bundled_model))


def test_panel_counts_what_the_operator_will_take(tiny):
    """Selecting a chair and its primitives said '7 objects selected'; the operator takes one."""
    chair = make_chair()
    run_abstract([chair], **FAST)
    _, prims = primitives_of(chair.name)
    panel = importlib.import_module(f"{MODULE}.blender.ui").VIEW3D_PT_primitive_anything
    with bpy.context.temp_override(selected_objects=[chair, *prims]):
        log = draw(panel.draw, bpy.context)
    labels = [text for call, _, text, _ in log if call == "label"]
    assert labels == ["1 object to abstract"]


def test_rerun_keeps_primitives_linked_elsewhere(tiny):
    bpy.ops.mesh.primitive_monkey_add()
    suzanne = bpy.context.active_object
    run_abstract([suzanne], **FAST)
    _, prims = primitives_of("Suzanne")
    kept = bpy.data.collections.new("Blockout")
    bpy.context.scene.collection.children.link(kept)
    kept.objects.link(prims[0])  # the artist reuses one part elsewhere
    name = prims[0].name
    run_abstract([suzanne], seed=2, **FAST)
    obj = bpy.data.objects.get(name)
    assert obj is not None and [c.name for c in obj.users_collection] == ["Blockout"]
    _, new = primitives_of("Suzanne")
    assert len(new) == FAST["max_primitives"] and obj not in new


def test_an_object_of_a_linked_collection(tiny, tmp_path):
    # Props linked from another file (an asset library): its collection cannot take the result.
    props = bpy.data.collections.new("Props")
    bpy.ops.mesh.primitive_monkey_add(location=(0.3, 0.0, 0.0))
    props.objects.link(bpy.context.active_object)
    library = tmp_path / "props.blend"
    bpy.data.libraries.write(str(library), {props})
    bpy.ops.wm.read_homefile(use_empty=True)
    with bpy.data.libraries.load(str(library), link=True) as (_, into):
        into.collections = ["Props"]
    bpy.context.scene.collection.children.link(into.collections[0])
    suzanne = bpy.data.objects["Suzanne"]
    assert suzanne.library is not None
    assert run_abstract([suzanne], **FAST) == {"FINISHED"}
    check_matches(suzanne, expected(suzanne, tiny, **FAST))
    coll, _ = primitives_of("Suzanne")
    assert coll.name in bpy.context.scene.collection.children and coll.library is None


def test_bundled_model_blocks_out_a_subdivided_suzanne_as_solids(clean_scene, bundled_model):
    """The first thing an artist tries: the default Suzanne, smoothed.  The surface score alone
    preferred a shell of some fifty thin plates over it; a blockout fills the head."""
    bpy.ops.mesh.primitive_monkey_add()
    suzanne = bpy.context.active_object
    suzanne.modifiers.new("Subdivision", "SUBSURF").levels = 2
    run_abstract([suzanne])
    _, prims = primitives_of(suzanne.name)
    assembly = importlib.import_module(f"{MODULE}.blender.objects").assembly_from_objects(prims)
    v, f = world_triangles(suzanne)
    points, normals = core("sampling").sample_mesh_surface(v, f, 8192, seed=3)
    filled = core("volume").Solid(points, normals).iou(assembly)
    assert filled > 0.6 and len(prims) <= 30, (filled, len(prims))
