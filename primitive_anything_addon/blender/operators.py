"""The abstract operator: read from Blender -> call the core -> write to Blender.

Atomic: every selected object is read and abstracted first; objects are created only
once all of them succeeded, so an error leaves the file exactly as it was.  A click runs
the core in a worker thread and keeps Blender responsive (background.py); execute(), which
scripts, background mode and Adjust Last Operation call, waits for it.
"""
import json
import time

import bpy

from ..core.primitives import count_text
from . import background, objects, props
from .mesh_input import GeometryError, has_geometry_type


RESULTS = None  # core.job.ResultCache, made on first use (registering stays free of NumPy work)


def results_cache():
    """The answers of the last runs: Adjust Last Operation's re-run with only an output option
    changed, or a run repeated after an undo, reuses them (core/job.py)."""
    global RESULTS
    if RESULTS is None:
        from ..core.job import ResultCache

        RESULTS = ResultCache()
    return RESULTS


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


def load(context):
    """The model from the preferences' folder (else the bundled one).  Raises UserError."""
    from ..core.engine import WeightsError, load_model

    folder = props.weights_directory(context)
    try:
        return load_model(folder)
    except WeightsError as e:
        hint = f"check the Model Folder {folder}" if folder else "reinstall the extension"
        raise UserError(f"The model could not be loaded: {e} ({hint})") from None


def read_inputs(context, sources, seed):
    """[(name, vertices, faces)]: each source's evaluated world geometry (bpy: main thread only).
    Raises UserError."""
    from .mesh_input import world_geometry

    depsgraph = context.evaluated_depsgraph_get()
    inputs = []
    for obj in sources:
        try:
            vertices, faces = world_geometry(obj, depsgraph, seed=seed)
        except GeometryError as e:
            raise UserError(f"{obj.name}: {e}") from None
        except MemoryError:
            raise UserError(f"{obj.name}: out of memory; lower Surface Points or decimate it") from None
        inputs.append((obj.name, vertices, faces))
    return inputs


def compute(context, sources, settings):
    """Abstract every source, waiting for it; returns the core results in the same order.
    Raises UserError.  The cursor shows the percentage done (all Blender can show while busy)."""
    from ..core import progress
    from ..core.job import JobError, abstract_all

    model = load(context)
    inputs = read_inputs(context, sources, settings.seed)
    wm = context.window_manager
    wm.progress_begin(0, 100 * len(inputs))
    at = [0]

    def started(i):
        at[0] = i
        wm.progress_update(100 * i)

    def listen(stage):
        if stage is not None:
            wm.progress_update(int(100 * (at[0] + progress.fraction(stage))))

    try:
        with progress.reporting(listen):
            return abstract_all(inputs, settings, model, on_start=started, cache=results_cache())
    except JobError as e:
        raise UserError(str(e)) from None
    finally:
        wm.progress_end()


def write_results(context, sources, results, options, settings_json):
    """Create the result collections (all or none); returns them."""
    scene = context.scene
    made, old = [], []
    try:
        for source, result in zip(sources, results):
            if options["replace_previous"]:
                old += objects.result_collections(source)
            made.append(objects.build_assembly(
                scene, result.assembly, source.name, source=source,
                parent=options["parent_to_source"], color_per_primitive=options["color_per_primitive"],
                settings_json=settings_json, prefix=options["name_prefix"],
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
        if background.running() is not None:
            cls.poll_message_set("Already abstracting (Esc cancels)")
            return False
        if context.mode != "OBJECT":
            cls.poll_message_set("Switch to Object Mode first")
            return False
        if not context.selected_objects:
            cls.poll_message_set("Select one or more mesh objects")
            return False
        if not pick_sources(context)[0]:
            cls.poll_message_set("Select a mesh, curve, text or metaball object, or a collection instance (not only primitives)")
            return False
        return True

    def draw(self, context):
        from .ui import draw_settings

        draw_settings(self.layout, self)

    def _prepare(self, context):
        """The settings and the sources, as both ways of running share them.
        -> (settings, sources, skipped), or None after reporting why there is nothing to do."""
        props.fill_unset(self, context.scene.primitive_anything)
        sources, skipped = pick_sources(context)
        if not sources:
            self.report({"ERROR"}, "Nothing to abstract: select a mesh, curve, text or metaball object")
            return None
        return props.core_settings(self), sources, skipped

    def _conclude(self, context, sources, skipped, results, seconds):
        """Write the results into the scene.  -> the message to report"""
        made = write_results(context, sources, results, props.output_options(self),
                             json.dumps(props.settings_dict(self)))
        count = sum(len(c.objects) for c in made)
        what = f"'{sources[0].name}'" if len(sources) == 1 else f"{len(sources)} objects"
        notes = [f"skipped {count_text(skipped, 'other selected object')}"] if skipped else []
        if self.parent_to_source and not all(objects.can_parent(s) for s in sources):
            notes.append("curves are not parented, Blender would move the primitives along the path")
        note = f" ({'; '.join(notes)})" if notes else ""
        took = f"{seconds:.1f}" if seconds >= 1 else f"{seconds:.2f}"
        return f"Made {count_text(count)} from {what} in {took} s{note}"

    def execute(self, context):
        started = self._prepare(context)
        if started is None:
            return {"CANCELLED"}
        settings, sources, skipped = started
        t = time.perf_counter()
        try:
            results = compute(context, sources, settings)
            message = self._conclude(context, sources, len(skipped), results, time.perf_counter() - t)
        except UserError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        except Exception as e:  # a bug: still a report, never a traceback, and the file unchanged
            from ..core.job import bug_report

            self.report({"ERROR"}, bug_report(e))
            return {"CANCELLED"}
        self.report({"INFO"}, message)
        return {"FINISHED"}

    def invoke(self, context, event):
        """A click: the work in a worker thread (background.py), unless Blender cannot poll it."""
        if not background.wanted(context):
            return self.execute(context)
        return background.begin(self, context)

    def modal(self, context, event):
        return self._run.on_event(context, event.type, event.value, self.report)

    def cancel(self, context):
        self._run.abandon(context)


classes = (OBJECT_OT_primitive_anything_abstract,)
