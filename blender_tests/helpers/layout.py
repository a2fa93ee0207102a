"""A stand-in for bpy.types.UILayout that records what a draw function asks for.

Background mode never draws the UI, so tests run panels' and menus' draw functions against this.
"""
import types


class RecordingLayout:
    """Stands in for bpy.types.UILayout: sub-layouts share one log of (call, data, name, icon)."""

    def __init__(self, log=None):
        self.log = [] if log is None else log

    def column(self, **kwargs):
        return RecordingLayout(self.log)

    row = column

    def separator(self, **kwargs):
        pass

    def prop(self, data, name, **kwargs):
        self.log.append(("prop", data, name, kwargs.get("icon")))

    def operator(self, idname, **kwargs):
        self.log.append(("operator", None, idname, kwargs.get("icon")))
        return types.SimpleNamespace()

    def label(self, **kwargs):
        self.log.append(("label", None, kwargs.get("text"), kwargs.get("icon")))

    def progress(self, **kwargs):
        for name in kwargs:  # a keyword this Blender's UILayout.progress does not take would raise
            self.log.append(("argument", "progress", name, None))
        self.log.append(("progress", None, kwargs.get("text"), None))


def draw(function, context, owner=None):
    """Run a Panel.draw or a menu function with a recording layout; -> its log."""
    layout = RecordingLayout()
    me = types.SimpleNamespace(layout=layout)
    if owner is not None and hasattr(owner, "setup"):
        me.setup = types.MethodType(owner.setup, me)
    function(me, context)
    return layout.log


def _operator_exists(bpy, idname):
    category, name = idname.split(".")
    try:
        getattr(getattr(bpy.ops, category), name).get_rna_type()
    except (AttributeError, KeyError):
        return False
    return True


def check(log):
    """Every name a draw function used (icons, properties, operators, keywords) exists in the
    running Blender's own tables."""
    import bpy

    icons = {i.identifier for i in bpy.types.UILayout.bl_rna.functions["label"].parameters["icon"].enum_items}
    assert log, "the draw function drew nothing"
    for call, data, name, icon in log:
        assert icon is None or icon in icons, f"icon {icon!r} is not one of Blender {bpy.app.version_string}'s"
        if call == "prop":
            assert name in data.bl_rna.properties.keys(), f"no property {name!r} on {data.bl_rna.identifier}"
        if call == "operator":
            assert _operator_exists(bpy, name), f"no operator {name!r}"
        if call == "argument":
            function = bpy.types.UILayout.bl_rna.functions.get(data)
            assert function is not None, f"no UILayout.{data}"
            assert name in function.parameters.keys(), f"UILayout.{data} takes no {name!r}"
