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


def draw(function, context, owner=None):
    """Run a Panel.draw or a menu function with a recording layout; -> its log."""
    layout = RecordingLayout()
    me = types.SimpleNamespace(layout=layout)
    if owner is not None and hasattr(owner, "setup"):
        me.setup = types.MethodType(owner.setup, me)
    function(me, context)
    return layout.log
