"""What an object instances is abstracted with it: a collection instance (a linked asset, an
empty that shows a collection) and Geometry Nodes instances.

    .venv/bin/python -m pytest blender_tests/test_addon_instances.py -q
"""
from addon_fixtures import *  # noqa: F401,F403  (first: it redirects Blender's user folder)
from addon_fixtures import select_only
from test_addon_operator import core_settings

import importlib

import bpy
import numpy as np
import pytest
from mathutils import Matrix

FAST = dict(n_points=1024, max_primitives=6, refine=False, symmetry=False, snap=False)


def read(obj):
    mesh_input = importlib.import_module(f"{MODULE}.blender.mesh_input")
    return mesh_input.world_geometry(obj, bpy.context.evaluated_depsgraph_get())


def triangles(v, f):
    """The triangles as a sorted array of their corner coordinates (order-free, rounded)."""
    return np.array(sorted(map(tuple, np.round(v[f].reshape(len(f), 9), 5))))


def own_triangles(obj, matrix):
    """obj's own mesh triangles through ``matrix``, read independently of the add-on."""
    mesh = obj.data
    mesh.calc_loop_triangles()
    co = np.array([matrix @ v.co for v in mesh.vertices])
    return co, np.array([t.vertices[:] for t in mesh.loop_triangles])


def hidden_collection(name, objs):
    coll = bpy.data.collections.new(name)
    for obj in objs:
        for c in obj.users_collection:
            c.objects.unlink(obj)
        coll.objects.link(obj)
    bpy.context.scene.collection.children.link(coll)
    bpy.context.view_layer.layer_collection.children[name].exclude = True  # as a linked asset's is
    return coll


def instance_of(coll, name, **transform):
    empty = bpy.data.objects.new(name, None)
    empty.instance_type, empty.instance_collection = "COLLECTION", coll
    for key, value in transform.items():
        setattr(empty, key, value)
    bpy.context.scene.collection.objects.link(empty)
    bpy.context.view_layer.update()
    return empty


@pytest.fixture
def prop(tiny):
    """A collection instance, mirrored, of Suzanne beside a nested instance of a small cube."""
    bpy.ops.mesh.primitive_cube_add(size=0.5, location=(0.2, 0.0, 0.0))
    cube = bpy.context.active_object
    small = hidden_collection("Small", [cube])
    bpy.ops.mesh.primitive_monkey_add(location=(0.0, 0.0, 0.5), rotation=(0.3, 0.0, 0.0))
    suzanne = bpy.context.active_object
    inner = bpy.data.objects.new("Inner", None)
    inner.instance_type, inner.instance_collection, inner.location = "COLLECTION", small, (0.0, 0.0, 1.6)
    props = hidden_collection("Props", [suzanne, inner])
    props.instance_offset = (0.0, 0.0, 0.25)
    empty = instance_of(props, "PropInstance", location=(2.0, 1.0, 0.0), rotation_euler=(0.0, 0.0, 0.7),
                        scale=(-1.0, 1.0, 1.0))
    return empty, suzanne, cube, inner


def test_a_collection_instance_is_read_as_what_it_shows(prop):
    empty, suzanne, cube, inner = prop
    v, f = read(empty)
    base = empty.matrix_world @ Matrix.Translation(-empty.instance_collection.instance_offset)
    parts = [own_triangles(suzanne, base @ suzanne.matrix_world),
             own_triangles(cube, base @ inner.matrix_world @ cube.matrix_world)]
    expect_v = np.concatenate([p[0] for p in parts])
    expect_f = np.concatenate([parts[0][1], parts[1][1] + len(parts[0][0])])
    # the same triangles, each wound back (the instance mirrors them): its corners in reverse
    np.testing.assert_allclose(triangles(v, f[:, ::-1]), triangles(expect_v, expect_f), atol=1e-4)


def test_a_collection_instance_is_abstracted_and_the_primitives_follow_it(prop, tiny):
    empty = prop[0]
    before = np.array(empty.matrix_world)
    assert run_abstract([empty], **FAST) == {"FINISHED"}
    coll, prims = primitives_of("PropInstance")
    assert len(prims) == FAST["max_primitives"] and all(o.parent == empty for o in prims)
    v, f = read(empty)
    assembly = core("pipeline").abstract_mesh(v, f, core_settings(**FAST), model=tiny).assembly
    bpy.context.view_layer.update()
    world = np.array([np.array(o.matrix_world) for o in prims])
    np.testing.assert_allclose(world, assembly.matrices(), rtol=1e-4, atol=1e-4)
    np.testing.assert_array_equal(np.array(empty.matrix_world), before)
    assert not [c for c in bpy.data.collections if c.get(SOURCE_PROP) in ("Suzanne", "Cube")]


def test_primitives_made_inside_the_collection_are_not_read_as_its_shape(prop):
    empty, suzanne = prop[:2]
    before = read(empty)
    bpy.context.view_layer.layer_collection.children["Props"].exclude = False
    assert run_abstract([suzanne], **FAST) == {"FINISHED"}  # its result goes beside it, into Props
    coll, _ = primitives_of("Suzanne")
    assert coll.name in empty.instance_collection.children
    bpy.context.view_layer.update()
    after = read(empty)
    np.testing.assert_array_equal(after[0], before[0])
    np.testing.assert_array_equal(after[1], before[1])


def test_an_instance_of_an_empty_collection_says_so(tiny):
    empty = instance_of(bpy.data.collections.new("Nothing"), "NothingInstance")
    select_only([empty])
    with pytest.raises(RuntimeError, match="NothingInstance: its collection has no faces"):
        run_abstract([empty], **FAST)


def cubes_on_points(obj, size=0.5):
    """Geometry Nodes on obj: a cube instanced on each of its vertices (not realized)."""
    group = bpy.data.node_groups.new("Cubes on corners", "GeometryNodeTree")
    group.interface.new_socket(name="Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    group.interface.new_socket(name="Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    into, out = group.nodes.new("NodeGroupInput"), group.nodes.new("NodeGroupOutput")
    cube, on_points = group.nodes.new("GeometryNodeMeshCube"), group.nodes.new("GeometryNodeInstanceOnPoints")
    cube.inputs["Size"].default_value = (size, size, size)
    group.links.new(into.outputs[0], on_points.inputs["Points"])
    group.links.new(cube.outputs[0], on_points.inputs["Instance"])
    group.links.new(on_points.outputs[0], out.inputs[0])
    obj.modifiers.new("Cubes", "NODES").node_group = group
    bpy.context.view_layer.update()


def test_geometry_nodes_instances_are_read_with_the_object(tiny):
    bpy.ops.mesh.primitive_plane_add(size=2.0, location=(0.0, 0.0, 1.0))
    plane = bpy.context.active_object
    cubes_on_points(plane)
    v, f = read(plane)
    assert len(f) == 4 * 12  # a cube on each corner, the points themselves no surface
    np.testing.assert_allclose(v.min(0), [-1.25, -1.25, 0.75], atol=1e-5)
    np.testing.assert_allclose(v.max(0), [1.25, 1.25, 1.25], atol=1e-5)
    assert run_abstract([plane], **FAST) == {"FINISHED"}


def test_a_scatter_of_copies_is_read_once_and_cut_to_the_triangle_limit(tiny):
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=30, y_subdivisions=30, size=2.0)
    grid = bpy.context.active_object
    cubes_on_points(grid, size=0.02)
    mesh_input = importlib.import_module(f"{MODULE}.blender.mesh_input")
    dg = bpy.context.evaluated_depsgraph_get()
    v, f = mesh_input.world_geometry(grid, dg)
    points = len(grid.data.vertices)
    assert len(f) == points * 12 and len(v) == points * 8  # every copy its own vertices
    v, f = mesh_input.world_geometry(grid, dg, max_triangles=600)
    assert len(f) == 600 and len(v) == len(np.unique(f))
    spread = np.ptp(v, axis=0)
    assert spread[0] > 1.8 and spread[1] > 1.8  # a uniform subset over all the copies
