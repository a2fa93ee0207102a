"""How long a click holds Blender's main thread reading the selection before the work goes
to its thread (blender/mesh_input.py: the evaluated world geometry, instances included).

    .venv/bin/python bench/bench_read.py
    .venv/bin/python bench/bench_read.py --grid 1001 --scatter 101 --others 2000

Builds each scene with the bpy module, then times world_geometry (best of --repeat):
- a mesh of (grid - 1)^2 quads (above MAX_TRIANGLES triangles it is cut to a seeded subset);
- a plane whose Geometry Nodes put a cube on each of scatter^2 points (instances, not realized);
- an empty showing a collection of Suzanne and a nested instance of a cube, among ``others``
  unrelated objects (the depsgraph's instance list is walked over all of them).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

import bpy
import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from primitive_anything_addon.blender.mesh_input import world_geometry  # noqa: E402


def grid(n, name="Grid"):
    """A wavy n x n vertex quad grid ((n - 1)^2 faces), built with foreach_set in a fraction of a second."""
    u = np.linspace(-1.0, 1.0, n, dtype=np.float32)
    x, y = np.meshgrid(u, u, indexing="ij")
    co = np.stack([x, y, 0.2 * np.sin(3 * math.pi * x) * np.cos(2 * math.pi * y)], -1).reshape(-1, 3)
    i = np.arange(n * n).reshape(n, n)
    quads = np.stack([i[:-1, :-1], i[1:, :-1], i[1:, 1:], i[:-1, 1:]], -1).reshape(-1, 4)
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(co))
    mesh.vertices.foreach_set("co", co.ravel())
    mesh.loops.add(quads.size)
    mesh.loops.foreach_set("vertex_index", quads.ravel().astype(np.int32))
    mesh.polygons.add(len(quads))
    mesh.polygons.foreach_set("loop_start", np.arange(0, quads.size, 4, dtype=np.int32))
    mesh.update(calc_edges=True)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def quad_grid(n):
    obj = grid(n)
    return obj, f"{len(obj.data.polygons):,} quads"


def scatter(n):
    """A plane of n x n vertices with a Geometry Nodes cube on each."""
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=n - 1, y_subdivisions=n - 1, size=2.0)
    obj = bpy.context.active_object
    group = bpy.data.node_groups.new("Scatter", "GeometryNodeTree")
    group.interface.new_socket(name="Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    group.interface.new_socket(name="Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    into, out = group.nodes.new("NodeGroupInput"), group.nodes.new("NodeGroupOutput")
    cube, on_points = group.nodes.new("GeometryNodeMeshCube"), group.nodes.new("GeometryNodeInstanceOnPoints")
    cube.inputs["Size"].default_value = (0.01, 0.01, 0.01)
    group.links.new(into.outputs[0], on_points.inputs["Points"])
    group.links.new(cube.outputs[0], on_points.inputs["Instance"])
    group.links.new(on_points.outputs[0], out.inputs[0])
    obj.modifiers.new("Scatter", "NODES").node_group = group
    return obj, f"{len(obj.data.vertices):,} instanced cubes"


def collection_instance(others):
    """An empty showing Suzanne and a nested cube instance, beside ``others`` plain cubes."""
    scene = bpy.context.scene
    small, props = bpy.data.collections.new("Small"), bpy.data.collections.new("Props")
    bpy.ops.mesh.primitive_cube_add(size=0.5)
    cube = bpy.context.active_object
    scene.collection.objects.unlink(cube)
    small.objects.link(cube)
    bpy.ops.mesh.primitive_monkey_add()
    suzanne = bpy.context.active_object
    scene.collection.objects.unlink(suzanne)
    props.objects.link(suzanne)
    inner = bpy.data.objects.new("Inner", None)
    inner.instance_type, inner.instance_collection, inner.location = "COLLECTION", small, (0.0, 0.0, 1.5)
    props.objects.link(inner)
    mesh = cube.data
    for k in range(others):
        filler = bpy.data.objects.new(f"Filler{k}", mesh)
        filler.location = (3.0 + k % 50, k // 50, 0.0)
        scene.collection.objects.link(filler)
    empty = bpy.data.objects.new("PropInstance", None)
    empty.instance_type, empty.instance_collection = "COLLECTION", props
    scene.collection.objects.link(empty)
    return empty, f"a collection instance among {others:,} objects"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grid", type=int, default=1001, help="vertices along each side of the quad grid")
    ap.add_argument("--scatter", type=int, default=101, help="points along each side of the scatter")
    ap.add_argument("--others", type=int, default=2000, help="unrelated objects beside the collection instance")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    print("| input | triangles read | vertices | seconds (best of %d) |" % args.repeat)
    print("|---|---|---|---|")
    for make, size in ((quad_grid, args.grid), (scatter, args.scatter), (collection_instance, args.others)):
        bpy.ops.wm.read_homefile(use_empty=True)
        obj, what = make(size)
        bpy.context.view_layer.update()
        depsgraph = bpy.context.evaluated_depsgraph_get()
        best = math.inf
        for _ in range(args.repeat):
            t = time.perf_counter()
            v, f = world_geometry(obj, depsgraph)
            best = min(best, time.perf_counter() - t)
        print(f"| {what} | {len(f):,} | {len(v):,} | {best:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
