"""How far an abstraction has got, and a way to stop it, reported from inside the core.

The Blender operator runs the pipeline in a worker thread so that Blender stays responsive
(job.py); it shows the stage the work is in and stops it when the user presses Esc.  Passing
a callback through every refinement call would touch every signature, so the pipeline
reports to whatever ``reporting`` installed in the current context instead (a contextvar:
each thread sees only its own listener).  Nobody listening, a check is one contextvar lookup,
about 150 of them a second of work.

    with progress.reporting(listener):    # listener(stage or None); may raise Cancelled
        abstract_mesh(vertices, faces)
"""
from __future__ import annotations

import contextvars
from contextlib import contextmanager


class Cancelled(Exception):
    """Raised inside the pipeline when its listener asks it to stop; nothing is returned."""


# The stages in the order the pipeline enters them, and the share of a whole run's time spent
# before each starts (medians over the 14 real meshes and the first 24 test objects, default
# settings, `bench/bench_stages.py --meshes ../shared/meshes --count 24 --write`): what a
# progress bar shows between stages.
STAGES = {
    "sampling": 0.0,
    "model": 0.003,
    "refine": 0.039,
    "complete": 0.214,
    "scratch": 0.401,
    "boards": 0.514,
    "choose": 0.709,
    "finish": 0.792,
    "whole": 0.967,
}
LABELS = {  # short: the sidebar's progress bar is narrow
    "sampling": "sampling the surface",
    "model": "running the model",
    "refine": "fitting the primitives",
    "complete": "filling missed parts",
    "scratch": "building from the surface",
    "boards": "building from the panels",
    "choose": "choosing the best answer",
    "finish": "splitting and solidifying",
    "whole": "weighing the model's parts",
}

_LISTENER = contextvars.ContextVar("primitive_anything_progress", default=None)


@contextmanager
def reporting(listener):
    """Send the stages of the work done inside the ``with`` to ``listener(stage)``; it is also
    called with None at points where the work may stop (it raises Cancelled to stop it)."""
    token = _LISTENER.set(listener)
    try:
        yield
    finally:
        _LISTENER.reset(token)


def stage(name):
    """The work enters stage ``name`` (a key of STAGES)."""
    listener = _LISTENER.get()
    if listener is not None:
        listener(name)


def check():
    """A point inside a stage where the work may be cancelled: every score evaluation, decoding
    step, snapping pass, mirror test and change of kind tried (at most 0.49 s apart over the
    runs above, on 2 cores)."""
    listener = _LISTENER.get()
    if listener is not None:
        listener(None)


def fraction(name):
    """Share of a whole run done when stage ``name`` starts (0 for None)."""
    return STAGES.get(name, 0.0)
