"""Everything that touches bpy: registration only here; see the modules for the rest.

props.py      settings (scene property group, shared with the operator)
mesh_input.py evaluated object -> world-space NumPy triangles
operators.py  Object > Abstract to Primitives
background.py a click: the work in a worker thread, polled by the operator's modal timer
objects.py    core Assembly <-> collections of cube / cylinder / UV sphere objects
io_ops.py     File > Import / Export > Primitive Assembly (.json)
ui.py         View3D sidebar panel "Primitives" and menu entries
"""
import bpy

from . import background, io_ops, operators, props, ui

_classes = props.classes + operators.classes + io_ops.classes + ui.classes
_register_classes, _unregister_classes = bpy.utils.register_classes_factory(_classes)

_MENUS = (
    (bpy.types.VIEW3D_MT_object, ui.menu_object),
    (bpy.types.TOPBAR_MT_file_import, io_ops.menu_import),
    (bpy.types.TOPBAR_MT_file_export, io_ops.menu_export),
)


def register():
    _register_classes()
    props.register_props()
    for menu, fn in _MENUS:
        menu.append(fn)


def unregister():
    background.stop_all()
    for menu, fn in reversed(_MENUS):
        menu.remove(fn)
    props.unregister_props()
    _unregister_classes()
