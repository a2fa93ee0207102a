"""Abstract to Primitives without freezing Blender.

Clicked in the interface, the operator reads the selected objects' geometry, starts the work
in a worker thread (core/job.py) and returns to Blender's event loop; a window timer polls the
work, the status bar and the sidebar panel show how far it is, and the viewport can still be
orbited, panned and zoomed.  Every other key and click is held back until the work ends, so
the scene cannot change under it.  The scene is changed only at the end, on the main thread,
in the operator's one undo step; Esc stops the work and leaves the file as it was.

Background mode, scripts (which call execute()) and the Adjust Last Operation panel still
wait for the result, as does everyone with the preference Work in the Background off.
"""
import time

import bpy

# What still reaches Blender while the work runs: looking around, the window's own events, and
# every timer (smooth view, autosave, report banners; "TIMER" ticks are also this module's poll).
# Emulate 3 Button Mouse and Emulate Numpad need nothing more: Blender rewrites Alt+click as
# MIDDLEMOUSE and the number row as NUMPAD_* when it makes the event (wm_eventemulation).
NAVIGATION = frozenset({
    "MOUSEMOVE", "INBETWEEN_MOUSEMOVE", "MIDDLEMOUSE", "WHEELUPMOUSE", "WHEELDOWNMOUSE",
    "WHEELINMOUSE", "WHEELOUTMOUSE", "TRACKPADPAN", "TRACKPADZOOM", "MOUSEROTATE",
    "MOUSESMARTZOOM", "NDOF_MOTION", "WINDOW_DEACTIVATE", "HOME", "NUMPAD_PERIOD",
    "NUMPAD_PLUS", "NUMPAD_MINUS", *(f"NUMPAD_{i}" for i in range(10)),
})
POLL_SECONDS = 0.1

_RUNNING = []  # the Run in progress: one at a time (the operator's poll refuses a second)


def running():
    """The Run in progress, or None."""
    return _RUNNING[0] if _RUNNING else None


def wanted(context):
    """Whether a click should start the work in the background rather than wait for it."""
    from .props import ADDON_PACKAGE

    if bpy.app.background or context.window is None:
        return False
    addon = context.preferences.addons.get(ADDON_PACKAGE)
    prefs = addon.preferences if addon is not None else None
    return bool(getattr(prefs, "work_in_background", True))


def begin(op, context):
    """Start the abstract operator ``op``'s work in the background and hand it Blender's events.
    -> {"RUNNING_MODAL"}, or {"CANCELLED"} after reporting why there is nothing to do."""
    from ..core.job import Job
    from .operators import UserError, load, read_inputs, results_cache

    started = op._prepare(context)
    if started is None:
        return {"CANCELLED"}
    settings, sources, skipped = started
    t = time.perf_counter()
    try:
        job = Job(read_inputs(context, sources, settings.seed), settings, load(context), cache=results_cache())
    except UserError as e:
        op.report({"ERROR"}, str(e))
        return {"CANCELLED"}

    def finish(context, sources, results):
        return op._conclude(context, sources, len(skipped), results, time.perf_counter() - t)

    op._run = Run(job, [o.name for o in sources], finish).start(context)
    attach(context, op)
    return {"RUNNING_MODAL"}


def stop_all():
    """Stop the work in progress, if any (the add-on is being disabled): no thread outlives it."""
    run = running()
    if run is not None:
        run.abandon(bpy.context)


def attach(context, op):
    """Blender calls ``op.modal`` with every event from now until it returns FINISHED or CANCELLED."""
    context.window_manager.modal_handler_add(op)


class Run:
    """One job between its start and its end, driven by the operator's modal().

    finish(context, sources, results) writes the results and returns the message to report;
    it runs on the main thread once the work is done, only if none of the sources has gone.
    """

    def __init__(self, job, source_names, finish):
        self.job, self.source_names, self.finish = job, list(source_names), finish
        self.timer = None

    def start(self, context):
        self.job.start()
        if context.window is not None and not bpy.app.background:
            self.timer = context.window_manager.event_timer_add(POLL_SECONDS, window=context.window)
        _RUNNING[:] = [self]
        self.show(context)
        return self

    def on_event(self, context, event_type, value, report):
        """-> the set modal() returns; ``report(level, message)`` as Operator.report."""
        if event_type == "ESC" and value == "PRESS":
            self.job.cancel()
            self.show(context)
            return {"RUNNING_MODAL"}
        if event_type == "TIMER":
            if self.job.done:
                return self.end(context, report)
            self.show(context)
            return {"PASS_THROUGH"}  # other timers (playback, other add-ons) go on
        return {"PASS_THROUGH"} if event_type in NAVIGATION or event_type.startswith("TIMER") else {"RUNNING_MODAL"}

    def end(self, context, report):
        """The work is done: write its results (or report why not).  -> modal()'s set"""
        self.stop(context)
        job = self.job
        if job.cancelling:  # Esc wins even over results that arrived meanwhile
            report({"WARNING"}, "Abstract to Primitives cancelled: nothing was changed")
            return {"CANCELLED"}
        if job.error:
            report({"ERROR"}, job.error)
            return {"CANCELLED"}
        sources = [bpy.data.objects.get(name) for name in self.source_names]
        gone = [n for n, o in zip(self.source_names, sources) if o is None]
        if gone:
            report({"ERROR"}, f"{gone[0]} was removed while it was being abstracted: nothing was made")
            return {"CANCELLED"}
        try:
            message = self.finish(context, sources, job.results)
        except Exception as e:  # a bug: still a report, and write_results left the file as it was
            from ..core.job import bug_report

            report({"ERROR"}, bug_report(e))
            return {"CANCELLED"}
        report({"INFO"}, message)
        return {"FINISHED"}

    def abandon(self, context):
        """Blender cancelled the operator (a file is loading, the window closes): stop the work."""
        self.job.cancel()
        self.job.wait(5.0)
        self.stop(context)

    def stop(self, context):
        if self.timer is not None:
            context.window_manager.event_timer_remove(self.timer)
            self.timer = None
        if self in _RUNNING:
            _RUNNING.remove(self)
        self.show(context, clear=True)

    def progress_text(self):
        """"34%  filling missed parts" (the sidebar's progress bar; its label names the object)."""
        return f"{round(100 * self.job.fraction)}%  {self.job.doing()}"

    def status(self):
        """The status bar's line while the work runs."""
        return f"Abstracting {self.job.status()}, {round(100 * self.job.fraction)}%   (Esc to cancel)"

    def show(self, context, clear=False):
        workspace, screen = context.workspace, context.screen
        if workspace is not None:
            workspace.status_text_set(None if clear else self.status())
        for area in screen.areas if screen is not None else ():
            if area.type == "VIEW_3D":  # the sidebar panel's progress bar
                area.tag_redraw()
