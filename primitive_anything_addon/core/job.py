"""Abstract several meshes in a worker thread, with progress and cancelling.

An abstraction takes seconds (tens for a detailed mesh on a slow machine), and an operator
that runs it in Blender's main thread freezes the whole window meanwhile.  So the operator
reads each object's geometry on the main thread (bpy is not thread-safe), hands the arrays
to a Job, and polls it from a timer while Blender keeps drawing; Esc calls ``cancel``, and
the pipeline stops at its next progress.check (progress.Cancelled), within half a second.
Nothing here touches bpy, and ``abstract_all`` is the same work for callers that wait
(execute(), scripts).

    job = Job([("Chair", vertices, faces)], Settings(), model).start()
    while not job.done: ...           # job.fraction, job.status() for the user
    job.results or job.error or job.cancelled

A ResultCache passed to either keeps the last few answers: every run is seeded, so the same
geometry, settings and model always give the same answer, and asking again costs nothing.
"""
from __future__ import annotations

import dataclasses
import hashlib
import threading
from collections import OrderedDict

import numpy as np

from . import progress
from .pipeline import InputError, abstract_mesh


class JobError(Exception):
    """One line for the user: which input failed and why."""


def bug_report(exc):
    """The one line a user gets for an unexpected failure (a bug), wherever it is caught."""
    return f"Primitive Anything failed ({type(exc).__name__}: {exc})"


class ResultCache:
    """The last ``size`` answers, by the input's geometry, the settings and the model.

    What it is for: Adjust Last Operation undoes a run and runs it again with the changed
    settings, and when only an output option changed (Hide Source, Colour per Primitive,
    Parent to Source, Replace Previous) the core's answer is the same, so it is taken from
    here instead of being worked out again for seconds; so is a run repeated after an undo.
    Safe to share between the main thread and a job's thread.
    """

    def __init__(self, size=8):
        self.size, self.hits = size, 0
        self._items = OrderedDict()
        self._lock = threading.Lock()

    @staticmethod
    def key(vertices, faces, settings):
        digest = hashlib.blake2b(digest_size=16)
        for a in (np.asarray(vertices), np.asarray(faces)):
            digest.update(f"{a.dtype}{a.shape}".encode())
            digest.update(np.ascontiguousarray(a).data)
        return digest.hexdigest(), dataclasses.astuple(settings)

    def get(self, key, model):
        with self._lock:
            item = self._items.get(key)
            if item is None or item[0] is not model:  # another model answers otherwise
                return None
            self._items.move_to_end(key)
            self.hits += 1
            return item[1]

    def put(self, key, model, result):
        with self._lock:
            self._items[key] = (model, result)
            self._items.move_to_end(key)
            while len(self._items) > self.size:
                self._items.popitem(last=False)

    def clear(self):
        with self._lock:
            self._items.clear()


def abstract_all(inputs, settings, model, on_start=None, cache=None):
    """Abstract every (name, vertices, faces) of ``inputs`` in turn.  -> [pipeline.Result]

    on_start : called with each input's index before its work starts
    cache : a ResultCache to take answers from and keep them in (None: always work)
    Raises JobError (the first input that fails, by name) or progress.Cancelled.
    """
    results = []
    for i, (name, vertices, faces) in enumerate(inputs):
        if on_start is not None:
            on_start(i)
        key = cache.key(vertices, faces, settings) if cache is not None else None
        known = cache.get(key, model) if cache is not None else None
        if known is not None:
            results.append(known)
            continue
        try:
            result = abstract_mesh(vertices, faces, settings, model=model)
        except InputError as e:
            raise JobError(f"{name}: {e}") from None
        except MemoryError:
            raise JobError(f"{name}: out of memory; lower Surface Points or decimate it") from None
        if len(result.assembly) == 0:
            raise JobError(f"{name}: the model made no primitives")
        if cache is not None:
            cache.put(key, model, result)
        results.append(result)
    return results


class Job:
    """``abstract_all`` in a daemon thread.  Read its state from any thread; once ``done``,
    exactly one of ``results``, ``error`` (a line for the user) and ``cancelled`` is set."""

    def __init__(self, inputs, settings, model, cache=None):
        if not inputs:
            raise ValueError("a job needs at least one input")
        self.inputs, self.settings, self.model, self.cache = list(inputs), settings, model, cache
        self.results, self.error, self.cancelled = None, None, False
        self.index, self.stage = 0, None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="primitive_anything", daemon=True)

    def start(self):
        self._thread.start()
        return self

    def cancel(self):
        """Ask the work to stop; it does at its next progress.check (``done`` turns true)."""
        self._stop.set()

    @property
    def cancelling(self):
        return self._stop.is_set()

    @property
    def done(self):
        return self._thread.ident is not None and not self._thread.is_alive()

    def wait(self, timeout=None):
        """Block until done or ``timeout`` seconds have passed.  -> done"""
        self._thread.join(timeout)
        return self.done

    @property
    def fraction(self):
        """Share of the whole job done, by inputs and their stages (0..1)."""
        if self.done:
            return 1.0
        return (self.index + progress.fraction(self.stage)) / len(self.inputs)

    def subject(self):
        """Which input is being worked on: "'Chair'", or "'Chair' (2 of 3)"."""
        name = self.inputs[self.index][0]
        which = f" ({self.index + 1} of {len(self.inputs)})" if len(self.inputs) > 1 else ""
        return f"'{name}'{which}"

    def doing(self):
        """What the work is doing: "filling missed parts", "cancelling"."""
        return "cancelling" if self.cancelling else progress.LABELS.get(self.stage, "starting")

    def status(self):
        """Both, for a status bar: "'Chair' (2 of 3): filling missed parts"."""
        return f"{self.subject()}: {self.doing()}"

    def _listen(self, stage):
        if self._stop.is_set():
            raise progress.Cancelled
        if stage is not None:
            self.stage = stage

    def _started(self, i):
        self.index, self.stage = i, None

    def _run(self):
        try:
            with progress.reporting(self._listen):
                results = abstract_all(self.inputs, self.settings, self.model, self._started, self.cache)
        except progress.Cancelled:
            self.cancelled = True
        except JobError as e:
            self.error = str(e)
        except Exception as e:  # a bug: reported as one line like the rest, never lost in a thread
            self.error = bug_report(e)
        else:
            self.results = results
