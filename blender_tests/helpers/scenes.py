"""Test subjects built in code (no files): a six-box chair."""
import bmesh
import bpy
from mathutils import Matrix


def make_chair(name="Chair"):
    """A chair of six boxes (seat, back, four legs) in one mesh, placed off the origin."""
    boxes = [  # centre, half-size
        ((0.0, 0.0, 0.45), (0.25, 0.25, 0.03)),
        ((0.0, 0.23, 0.75), (0.25, 0.02, 0.28)),
        ((-0.22, -0.22, 0.21), (0.025, 0.025, 0.21)),
        ((0.22, -0.22, 0.21), (0.025, 0.025, 0.21)),
        ((-0.22, 0.22, 0.21), (0.025, 0.025, 0.21)),
        ((0.22, 0.22, 0.21), (0.025, 0.025, 0.21)),
    ]
    bm = bmesh.new()
    for centre, half in boxes:
        M = Matrix.Translation(centre) @ Matrix.Diagonal((*(2 * h for h in half), 1.0))
        bmesh.ops.create_cube(bm, size=1.0, matrix=M)
    mesh = bpy.data.meshes.new(name)
    bm.to_mesh(mesh)
    bm.free()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    obj.location = (2.0, -1.0, 0.5)
    obj.rotation_euler = (0.0, 0.0, 0.6)
    obj.scale = (1.5, 1.5, 1.5)
    return obj
