"""The worker-thread job behind the operator's click, and the progress it reports."""
import re
import threading
from dataclasses import replace
import time
from pathlib import Path

import numpy as np
import pytest

from primitive_anything_addon.core import progress
from primitive_anything_addon.core.engine import load_model
from primitive_anything_addon.core.job import Job, JobError, ResultCache, abstract_all
from primitive_anything_addon.core.pipeline import Settings, abstract_mesh

CORE = Path(__file__).resolve().parents[1] / "primitive_anything_addon" / "core"
FAST = Settings(n_points=1024, refine=False, symmetry=False, snap=False)


def table_mesh():
    """A top on four legs: enough for every refinement stage to have work."""
    import trimesh

    parts = [trimesh.creation.box(bounds=[[-0.6, -0.4, 0.4], [0.6, 0.4, 0.5]])]
    for x in (-0.5, 0.5):
        for y in (-0.3, 0.3):
            parts.append(trimesh.creation.box(bounds=[[x - 0.05, y - 0.05, -0.5], [x + 0.05, y + 0.05, 0.4]]))
    m = trimesh.util.concatenate(parts)
    return np.asarray(m.vertices), np.asarray(m.faces)


def flat_mesh():
    return np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float), np.array([[0, 1, 2]])


@pytest.fixture(scope="module")
def model(tiny_weights):
    return load_model(str(tiny_weights))


def same(a, b):
    np.testing.assert_array_equal(a.kinds, b.kinds)
    np.testing.assert_array_equal(a.matrices(), b.matrices())


def test_job_gives_the_pipelines_answers_in_order(model):
    v, f = table_mesh()
    inputs = [("Table", v, f), ("Moved", v + [5.0, 0, 0], f)]
    job = Job(inputs, FAST, model).start()
    assert job.wait(60)
    assert job.error is None and not job.cancelled and job.fraction == 1.0
    for (_, vi, fi), result in zip(inputs, job.results):
        same(result.assembly, abstract_mesh(vi, fi, FAST, model).assembly)
    assert [len(r.assembly) for r in abstract_all(inputs, FAST, model)] == [len(r.assembly) for r in job.results]


def test_stages_arrive_in_order_and_progress_only_grows(model):
    v, f = table_mesh()
    seen = []
    with progress.reporting(lambda s: seen.append(s)):
        abstract_mesh(v, f, Settings(n_points=1024), model)
    stages = [s for s in seen if s is not None]
    assert stages[:4] == ["sampling", "model", "refine", "complete"]
    order = list(progress.STAGES)
    assert [order.index(s) for s in stages] == sorted(order.index(s) for s in stages)
    assert seen.count(None) > 20  # a cancel is looked at in every score evaluation
    shares = [progress.fraction(s) for s in stages]
    assert shares == sorted(shares) and 0 <= shares[0] and shares[-1] < 1


def test_without_a_listener_nothing_is_reported(model):
    v, f = table_mesh()
    progress.stage("refine")  # no listener: a no-op
    progress.check()
    seen = []
    with progress.reporting(seen.append):
        pass
    abstract_mesh(v, f, FAST, model)
    assert seen == []


def test_a_listener_is_seen_by_its_own_thread_only(model):
    v, f = table_mesh()
    other = []
    thread = threading.Thread(target=lambda: abstract_mesh(v, f, FAST, model))
    with progress.reporting(other.append):
        thread.start()
        thread.join()
    assert other == []


def test_every_stage_the_core_names_is_known():
    named = set()
    for path in CORE.glob("*.py"):
        named |= set(re.findall(r'progress\.stage\("(\w+)"\)', path.read_text()))
    assert named == set(progress.STAGES) == set(progress.LABELS)


def test_cancel_stops_the_work_midway_and_returns_nothing(model):
    v, f = table_mesh()
    job = Job([("Table", v, f)], Settings(n_points=2048), model).start()
    deadline = time.monotonic() + 60
    while job.stage not in ("refine", "complete", "scratch") and not job.done and time.monotonic() < deadline:
        time.sleep(0.001)
    assert not job.done, "the work ended before it could be cancelled"
    job.cancel()
    t = time.perf_counter()
    assert job.wait(10)
    assert time.perf_counter() - t < 2.0
    assert job.cancelled and job.results is None and job.error is None
    assert job.status().endswith("cancelling")


def test_a_cancel_before_the_start_stops_at_once(model):
    v, f = table_mesh()
    job = Job([("Table", v, f)], FAST, model)
    job.cancel()
    assert job.start().wait(10) and job.cancelled and job.results is None


def test_bad_input_is_one_line_naming_the_object(model):
    v, f = table_mesh()
    job = Job([("Table", v, f), ("Plane", *flat_mesh())], FAST, model).start()
    assert job.wait(60)
    assert job.results is None and not job.cancelled
    assert job.error.startswith("Plane: ") and "flat" in job.error and "\n" not in job.error
    with pytest.raises(JobError, match="^Plane: "):
        abstract_all([("Plane", *flat_mesh())], FAST, model)


def test_a_bug_in_the_work_is_reported_not_lost(model):
    class Broken:
        n_points, n_latents = model.n_points, model.n_latents

        def generate_many(self, *args, **kwargs):
            raise RuntimeError("weights went missing")

    v, f = table_mesh()
    job = Job([("Table", v, f)], FAST, Broken()).start()
    assert job.wait(60)
    assert job.error == "Primitive Anything failed (RuntimeError: weights went missing)"


def test_status_and_fraction_follow_the_inputs(model):
    v, f = table_mesh()
    job = Job([("A", v, f), ("B", v, f)], FAST, model)
    assert job.fraction == 0 and job.status() == "'A' (1 of 2): starting"
    job._started(1)
    job._listen("complete")
    assert job.fraction == pytest.approx((1 + progress.STAGES["complete"]) / 2)
    assert job.status() == "'B' (2 of 2): filling missed parts"
    with pytest.raises(ValueError):
        Job([], FAST, model)


def test_the_cache_answers_the_same_question_without_working(model):
    v, f = table_mesh()
    cache = ResultCache(size=2)
    first = abstract_all([("Table", v, f)], FAST, model, cache=cache)[0]
    seen = []
    with progress.reporting(seen.append):
        again = abstract_all([("Renamed", v, f)], FAST, model, cache=cache)[0]
    assert again is first and cache.hits == 1 and seen == []  # no work at all
    # other geometry, another setting or another model is another question
    moved = abstract_all([("Table", v + [1e-3, 0, 0], f)], FAST, model, cache=cache)[0]
    reseeded = abstract_all([("Table", v, f)], replace(FAST, seed=1), model, cache=cache)[0]
    assert moved is not first and reseeded is not first and cache.hits == 1
    assert cache.get(cache.key(v, f, replace(FAST, seed=1)), object()) is None
    # two answers kept: the first was pushed out, and working it out again gives the same
    third = abstract_all([("Table", v, f)], FAST, model, cache=cache)[0]
    assert third is not first and cache.hits == 1
    same(third.assembly, first.assembly)


def test_a_job_takes_and_keeps_answers_in_the_cache(model):
    v, f = table_mesh()
    cache = ResultCache()
    first = Job([("Table", v, f)], FAST, model, cache=cache).start()
    assert first.wait(60) and cache.hits == 0
    second = Job([("Table", v, f)], FAST, model, cache=cache).start()
    assert second.wait(60) and cache.hits == 1 and second.results[0] is first.results[0]
    failed = Job([("Plane", *flat_mesh())], FAST, model, cache=cache).start()
    assert failed.wait(60) and failed.error and len(cache._items) == 1  # only answers are kept
