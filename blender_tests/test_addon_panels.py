"""Every panel and menu entry of the add-on draws in this Blender.

Background mode never draws the UI, and a wrong name only shows up in a drawn panel: an icon
that this release renamed raises inside draw(), so the panel comes up empty, and a property
name that does not exist leaves a blank row.  So each draw function runs here against a
layout that records what it is asked for, and every name is looked up in this Blender's own
tables.  run_tests.sh runs this under each tested release.
"""
import importlib

from addon_fixtures import *  # noqa: F401,F403  (first: it redirects Blender's user folder)
from addon_fixtures import MODULE
from helpers.layout import RecordingLayout, check, draw

import bpy

def test_every_panel_draws_names_this_blender_has(clean_scene):
    ui = importlib.import_module(f"{MODULE}.blender.ui")
    bpy.ops.mesh.primitive_cube_add()
    drawn = {}
    for cls in ui.classes:
        drawn[cls.__name__] = draw(cls.draw, bpy.context, cls)
        check(drawn[cls.__name__])
    shown = {name for log in drawn.values() for call, _, name, _ in log if call == "prop"}
    assert {"n_points", "seed", "detail", "max_primitives", "hide_source"} <= shown


def test_the_operator_panel_and_the_menus_draw_names_this_blender_has(clean_scene):
    ui = importlib.import_module(f"{MODULE}.blender.ui")
    io_ops = importlib.import_module(f"{MODULE}.blender.io_ops")
    layout = RecordingLayout()
    ui.draw_settings(layout, bpy.context.scene.primitive_anything)  # what Adjust Last Operation shows
    check(layout.log)
    for menu in (ui.menu_object, io_ops.menu_import, io_ops.menu_export):
        check(draw(menu, bpy.context))
