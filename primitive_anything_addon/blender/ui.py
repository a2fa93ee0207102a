"""Sidebar panel (View3D > Sidebar > Primitives) and menu entries."""
import bpy

from . import background
from .operators import pick_sources

ABSTRACT = "object.primitive_anything_abstract"
EXPORT = "export_scene.primitive_anything_json"
IMPORT = "import_scene.primitive_anything_json"


def draw_sampling(layout, s):
    col = layout.column(align=True)
    col.prop(s, "n_points")
    col.prop(s, "seed")
    col = layout.column(align=True)
    col.prop(s, "temperature")
    sub = col.column(align=True)
    sub.active = s.temperature > 0.0
    sub.prop(s, "top_k")
    sub.prop(s, "top_p")


def draw_model(layout, s):
    layout.prop(s, "max_primitives")
    layout.prop(s, "quality")
    layout.prop(s, "attempts")
    row = layout.row(align=True)
    row.prop(s, "refine")
    sub = row.row(align=True)
    sub.active = s.refine
    sub.prop(s, "refine_strength")
    sub = layout.row()
    sub.active = s.refine
    sub.prop(s, "detail")
    layout.prop(s, "symmetry")
    layout.prop(s, "snap")
    sub = layout.row()
    sub.active = s.refine
    sub.prop(s, "complete")


def draw_output(layout, s):
    layout.prop(s, "name_prefix")
    col = layout.column(align=True)
    col.prop(s, "parent_to_source")
    col.prop(s, "hide_source")
    col.prop(s, "color_per_primitive")
    col.prop(s, "replace_previous")


def draw_settings(layout, s):
    """All settings in one column (the operator's Adjust Last Operation panel)."""
    layout.use_property_split = True
    layout.use_property_decorate = False
    for draw in (draw_sampling, draw_model, draw_output):
        draw(layout, s)


class _SidebarPanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Primitives"


class VIEW3D_PT_primitive_anything(_SidebarPanel, bpy.types.Panel):
    bl_label = "Primitive Anything"

    def draw(self, context):
        layout = self.layout
        layout.operator(ABSTRACT, icon="MESH_CUBE")
        run = background.running()
        if run is not None:  # the work goes on in the background; the status bar says Esc cancels
            layout.progress(factor=run.job.fraction, type="BAR", text=run.progress_text())
            layout.label(text=f"{run.job.subject()}: Esc to cancel", icon="CANCEL")
            return
        n = len(pick_sources(context)[0])  # what the operator will take: selected primitives are not
        layout.label(text=f"{n} object{'s' if n != 1 else ''} to abstract", icon="RESTRICT_SELECT_OFF")


class _SubPanel(_SidebarPanel):
    bl_parent_id = "VIEW3D_PT_primitive_anything"

    def setup(self):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        return layout


class VIEW3D_PT_primitive_anything_sampling(_SubPanel, bpy.types.Panel):
    bl_label = "Sampling"

    def draw(self, context):
        draw_sampling(self.setup(), context.scene.primitive_anything)


class VIEW3D_PT_primitive_anything_model(_SubPanel, bpy.types.Panel):
    bl_label = "Model"

    def draw(self, context):
        draw_model(self.setup(), context.scene.primitive_anything)


class VIEW3D_PT_primitive_anything_output(_SubPanel, bpy.types.Panel):
    bl_label = "Output"

    def draw(self, context):
        draw_output(self.setup(), context.scene.primitive_anything)


class VIEW3D_PT_primitive_anything_io(_SubPanel, bpy.types.Panel):
    bl_label = "Import / Export"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        row = self.layout.row(align=True)
        row.operator(IMPORT, text="Import JSON", icon="IMPORT")
        row.operator(EXPORT, text="Export JSON", icon="EXPORT")


def menu_object(self, context):
    self.layout.separator()
    self.layout.operator(ABSTRACT, icon="MESH_CUBE")


classes = (
    VIEW3D_PT_primitive_anything,
    VIEW3D_PT_primitive_anything_sampling,
    VIEW3D_PT_primitive_anything_model,
    VIEW3D_PT_primitive_anything_output,
    VIEW3D_PT_primitive_anything_io,
)
