"""The abstract operator: read from Blender -> call the core -> write to Blender.

Atomic: every selected object is read and abstracted first; objects are created only
once all of them succeeded, so an error leaves the file exactly as it was.
"""
import json
import time

import bpy

from ..core.primitives import count_text
from . import objects, props
from .mesh_input import GeometryError, has_geometry_type


class UserError(Exception):
    """Reported to the user as is (one line), after which the operator cancels."""


def pick_sources(context):
    """(sources, skipped): selected objects with a surface, minus primitives we made."""
    sources, skipped = [], []
    for obj in context.selected_objects:
        if has_geometry_type(obj) and not objects.is_primitive(obj):
            sources.append(obj)
        else:
            skipped.append(obj)
    return sorted(sources, key=lambda o: o.name), skipped


def compute(context, sources, settings):
    """Abstract every source; returns the core results in the same order.  Raises UserError."""
    from ..core.engine import WeightsError, load_model
    from ..core.pipeline import InputError, abstract_mesh
    from .mesh_input import world_geometry

    folder = props.weights_directory(context)
    try:
        model = load_model(folder)
    except WeightsError as e:
        hint = f"check the Model Folder {folder}" if folder else "reinstall the extension"
        raise UserError(f"The model could not be loaded: {e} ({hint})") from None
    depsgraph = context.evaluated_depsgraph_get()
    wm = context.window_manager
    wm.progress_begin(0, 2 * len(sources))  # two steps per object: read, abstract
    results = []
    try:
        for i, obj in enumerate(sources):
            try:
                vertices, faces = world_geometry(obj, depsgraph, seed=settings.seed)
                wm.progress_update(2 * i + 1)
                result = abstract_mesh(vertices, faces, settings, model=model)
            except (GeometryError, InputError) as e:
                raise UserError(f"{obj.name}: {e}") from None
            except MemoryError:
                raise UserError(f"{obj.name}: out of memory; lower Surface Points or decimate it") from None
            if len(result.assembly) == 0:
                raise UserError(f"{obj.name}: the model made no primitives")
            results.append(result)
            wm.progress_update(2 * i + 2)
    finally:
        wm.progress_end()
    return results


def write_results(context, sources, results, options, settings_json):
    """Create the result collections (all or none); returns them."""
    scene = context.scene
    made, old = [], []
    try:
        for source, result in zip(sources, results):
            if options["replace_previous"]:
                old += objects.result_collections(source.name)
            made.append(objects.build_assembly(
                scene, result.assembly, source.name, source=source,
                parent=options["parent_to_source"], color_per_primitive=options["color_per_primitive"],
                settings_json=settings_json,
            ))
    except Exception:
        for coll in made:
            objects.remove_collection(coll)
        raise
    for coll in old:
        objects.remove_collection(coll)
    for source, coll in zip(sources, made):
        objects.settle_names(coll, source.name)
        if options["hide_source"]:
            source.hide_set(True)
    return made


class OBJECT_OT_primitive_anything_abstract(bpy.types.Operator):
    """Abstract the selected objects into editable cubes, cylinders and UV spheres"""

    bl_idname = "object.primitive_anything_abstract"
    bl_label = "Abstract to Primitives"
    bl_options = {"REGISTER", "UNDO"}

    __annotations__ = props.setting_properties({"SKIP_SAVE"})

    @classmethod
    def poll(cls, context):
        if context.mode != "OBJECT":
            cls.poll_message_set("Switch to Object Mode first")
            return False
        if not context.selected_objects:
            cls.poll_message_set("Select one or more mesh objects")
            return False
        if not pick_sources(context)[0]:
            cls.poll_message_set("Select a mesh, curve, text or metaball object (not only primitives)")
            return False
        return True

    def draw(self, context):
        from .ui import draw_settings

        draw_settings(self.layout, self)

    def execute(self, context):
        props.fill_unset(self, context.scene.primitive_anything)
        sources, skipped = pick_sources(context)
        if not sources:
            self.report({"ERROR"}, "Nothing to abstract: select a mesh, curve, text or metaball object")
            return {"CANCELLED"}
        start = time.perf_counter()
        try:
            settings = props.core_settings(self)
            results = compute(context, sources, settings)
            made = write_results(context, sources, results, props.output_options(self),
                                 json.dumps(props.settings_dict(self)))
        except UserError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        except Exception as e:  # a bug: still a report, never a traceback, and the file unchanged
            self.report({"ERROR"}, f"Primitive Anything failed ({type(e).__name__}: {e})")
            return {"CANCELLED"}
        count = sum(len(c.objects) for c in made)
        what = f"'{sources[0].name}'" if len(sources) == 1 else f"{len(sources)} objects"
        notes = [f"skipped {count_text(len(skipped), 'other selected object')}"] if skipped else []
        if self.parent_to_source and not all(objects.can_parent(s) for s in sources):
            notes.append("curves are not parented, Blender would move the primitives along the path")
        note = f" ({'; '.join(notes)})" if notes else ""
        seconds = time.perf_counter() - start
        took = f"{seconds:.1f}" if seconds >= 1 else f"{seconds:.2f}"
        self.report({"INFO"}, f"Made {count_text(count)} from {what} in {took} s{note}")
        return {"FINISHED"}


classes = (OBJECT_OT_primitive_anything_abstract,)
