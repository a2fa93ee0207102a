"""Primitive Anything: abstract meshes into editable cubes, cylinders and spheres.

Blender imports this package as an extension and calls register(); everything else
imports ``primitive_anything_addon.core`` (NumPy only) without touching bpy.
"""


def register():
    from . import blender

    blender.register()


def unregister():
    from . import blender

    blender.unregister()
