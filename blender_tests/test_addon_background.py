"""A click runs the work in a worker thread and keeps Blender responsive (blender/background.py).

Background mode has no event loop, and without an event Blender calls execute() even for
INVOKE_DEFAULT.  So these tests start the work through background.begin(), as invoke() does,
with a stand-in for the operator instance that carries the operator's own methods and its
registered properties' defaults, and then drive its Run with the events Blender would send:
timer ticks, Esc, other keys.  What Blender's loop adds on top (invoke's dispatch, the modal
handler, the timer firing, the undo push on FINISHED) is Blender's own.
"""
from addon_fixtures import *  # noqa: F401,F403  (first: it redirects Blender's user folder)
from addon_fixtures import MODULE, counts, make_chair, make_mesh_object, primitives_of, select_only, snapshot
from helpers.layout import check, draw

import importlib
import time
import types

import bpy
import numpy as np
import pytest

FAST = dict(n_points=1024, max_primitives=6, refine=False, symmetry=False, snap=False)
EVENT_TYPES = {i.identifier for i in bpy.types.Event.bl_rna.properties["type"].enum_items}


def module(name):
    return importlib.import_module(f"{MODULE}.blender.{name}")


@pytest.fixture
def clicking(tiny, monkeypatch):
    """The tiny model's scene; begin() hands no events over (there is no loop to send them)."""
    monkeypatch.setattr(module("background"), "attach", lambda context, op: None)
    yield tiny
    run = module("background").running()
    if run is not None:  # a failed test must not leave a job behind for the next one
        run.abandon(bpy.context)


def stand_in(**settings):
    """The operator instance as invoke() gets it: its methods, its properties' values."""
    cls = module("operators").OBJECT_OT_primitive_anything_abstract
    rna = bpy.ops.object.primitive_anything_abstract.get_rna_type().properties
    values = {p.identifier: p.default for p in rna if p.identifier != "rna_type"}
    values.update(settings)
    op = types.SimpleNamespace(**values, reports=[])
    op.properties = types.SimpleNamespace(is_property_set=lambda name: True)
    op.report = lambda level, message: op.reports.append((set(level), message))
    for name in ("_prepare", "_conclude"):
        setattr(op, name, types.MethodType(getattr(cls, name), op))
    return op


def click(objs, **settings):
    """What a click on Abstract to Primitives does.  -> (invoke's set, the operator stand-in)"""
    select_only(objs)
    op = stand_in(**{**FAST, **settings})
    with bpy.context.temp_override(selected_objects=list(objs), active_object=objs[0]):
        return module("background").begin(op, bpy.context), op


def drive(run, events=(), timeout=60):
    """Send ``events`` then timer ticks until the Run ends.  -> (modal's last set, reports)"""
    reports = []
    report = lambda level, message: reports.append((set(level), message))  # noqa: E731
    for event_type, value in events:
        out = run.on_event(bpy.context, event_type, value, report)
    deadline = time.monotonic() + timeout
    while True:
        out = run.on_event(bpy.context, "TIMER", "NOTHING", report)
        if out != {"PASS_THROUGH"} or time.monotonic() > deadline:
            return out, reports
        time.sleep(0.01)


def test_a_click_returns_at_once_and_the_result_arrives_later(clicking):
    chair = make_chair()
    background = module("background")
    assert click([chair])[0] == {"RUNNING_MODAL"}
    run = background.running()
    assert run is not None and bpy.context.workspace is not None
    assert run.status().startswith("Abstracting 'Chair': ") and run.status().endswith("(Esc to cancel)")
    assert run.progress_text().endswith(run.job.doing())
    assert not bpy.ops.object.primitive_anything_abstract.poll()  # one at a time
    out, reports = drive(run)
    assert out == {"FINISHED"}
    assert reports[-1][0] == {"INFO"} and reports[-1][1].startswith("Made 6 primitives from 'Chair' in ")
    assert background.running() is None
    # the same answer as waiting for it (execute), which the operator tests hold to the core's
    _, prims = primitives_of("Chair")
    assert len(prims) == 6
    bpy.context.view_layer.update()
    clicked = np.array([np.array(o.matrix_world) for o in prims])
    select_only([chair])
    assert bpy.ops.object.primitive_anything_abstract.poll()  # free again
    bpy.ops.object.primitive_anything_abstract(**FAST)
    _, again = primitives_of("Chair")
    bpy.context.view_layer.update()
    np.testing.assert_allclose(np.array([np.array(o.matrix_world) for o in again]), clicked, atol=1e-6)


def test_esc_cancels_and_leaves_the_file_as_it_was(clicking):
    chair = make_chair()
    before, seen = counts(), snapshot(chair)
    click([chair])
    out, reports = drive(module("background").running(), [("ESC", "PRESS")])
    assert out == {"CANCELLED"}
    assert reports == [({"WARNING"}, "Abstract to Primitives cancelled: nothing was changed")]
    assert counts() == before and snapshot(chair)["matrix"].tolist() == seen["matrix"].tolist()
    assert module("background").running() is None


def test_only_looking_around_reaches_blender_meanwhile(clicking):
    background = module("background")
    assert background.NAVIGATION <= EVENT_TYPES, background.NAVIGATION - EVENT_TYPES
    click([make_chair()])
    run = background.running()
    report = lambda *a: None  # noqa: E731
    for held in ("A", "X", "DEL", "LEFTMOUSE", "RIGHTMOUSE", "Z", "S"):
        assert run.on_event(bpy.context, held, "PRESS", report) == {"RUNNING_MODAL"}
    timers = {t for t in EVENT_TYPES if t.startswith("TIMER") and t != "TIMER"}
    assert {"TIMER_AUTOSAVE", "TIMERREGION"} <= timers
    for passed in ("MIDDLEMOUSE", "WHEELUPMOUSE", "MOUSEMOVE", "NUMPAD_1", "TRACKPADPAN", *timers):
        assert run.on_event(bpy.context, passed, "PRESS", report) == {"PASS_THROUGH"}
    assert drive(run)[0] == {"FINISHED"}


def test_a_source_removed_meanwhile_makes_nothing(clicking):
    chair = make_chair()
    click([chair])
    run = module("background").running()
    assert run.job.wait(60)
    bpy.data.objects.remove(chair)
    before = counts()
    out, reports = drive(run)
    assert out == {"CANCELLED"} and reports[-1][0] == {"ERROR"}
    assert reports[-1][1] == "Chair was removed while it was being abstracted: nothing was made"
    assert counts() == before


def test_bad_input_is_one_error_line_from_either_side(clicking):
    # What Blender cannot read is reported by the click itself, before any work starts ...
    edges = make_mesh_object("Edges", [(0, 0, 0), (1, 0, 0), (0, 1, 1)], [])
    out, op = click([edges])
    assert out == {"CANCELLED"} and len(op.reports) == 1 and op.reports[0][0] == {"ERROR"}
    assert op.reports[0][1].startswith("Edges: the object has no faces")
    assert module("background").running() is None
    # ... and what the core refuses, by the worker at the next tick
    flat = make_mesh_object("Plane", [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)])
    before = counts()
    click([flat])
    out, reports = drive(module("background").running())
    assert out == {"CANCELLED"} and reports[-1][0] == {"ERROR"}
    assert reports[-1][1].startswith("Plane: ") and "flat" in reports[-1][1]
    assert counts() == before


def test_the_panel_shows_the_progress_while_it_runs(clicking):
    ui = module("ui")
    click([make_chair()])
    run = module("background").running()
    log = draw(ui.VIEW3D_PT_primitive_anything.draw, bpy.context, ui.VIEW3D_PT_primitive_anything)
    check(log)  # UILayout.progress and its keywords exist in this Blender
    assert ("progress", None, run.progress_text(), None) in log
    assert ("label", None, "'Chair': Esc to cancel", "CANCEL") in log
    assert drive(run)[0] == {"FINISHED"}
    log = draw(ui.VIEW3D_PT_primitive_anything.draw, bpy.context, ui.VIEW3D_PT_primitive_anything)
    assert not [c for c in log if c[0] == "progress"]


def test_dropping_the_operator_or_the_add_on_stops_the_work(clicking):
    background = module("background")
    click([make_chair()], refine=True)
    run = background.running()
    run.abandon(bpy.context)  # what cancel() does when Blender drops the operator (a file loads)
    assert run.job.done and run.job.cancelling and background.running() is None
    click([make_chair("Other")], refine=True)
    run = background.running()
    background.stop_all()  # what unregister() does first
    assert run.job.done and run.job.cancelling and background.running() is None


def test_in_background_mode_a_click_waits(tiny):
    prefs = bpy.context.preferences.addons[MODULE].preferences
    assert prefs.work_in_background  # on by default, and off makes every click wait
    assert not module("background").wanted(bpy.context)  # no event loop here to poll a job
    chair = make_chair()
    select_only([chair])
    with bpy.context.temp_override(selected_objects=[chair], active_object=chair):
        assert bpy.ops.object.primitive_anything_abstract("INVOKE_DEFAULT", **FAST) == {"FINISHED"}
    assert len(primitives_of("Chair")[1]) == 6 and module("background").running() is None
