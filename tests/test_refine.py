"""Refinement: never worse, clearly better on perturbed assemblies, prunes and merges.

    .venv/bin/python -m pytest -q tests/test_refine.py
"""
import subprocess
import sys

import numpy as np
import pytest

from primitive_anything_addon.core.canonical import canonicalize
from primitive_anything_addon.core.distance import closest, signed_distance
from primitive_anything_addon.core.fit import nearest, score
from primitive_anything_addon.core.postprocess import postprocess
from primitive_anything_addon.core.primitives import Assembly
from primitive_anything_addon.core.refine import refine
from primitive_anything_addon.core.sampling import sample_primitives, sample_union_surface
from primitive_anything_addon.core.symmetry import Mirror, asymmetry
from primitive_anything_addon.core.tokenizer import decode, encode

from shapes import lamp, scattered  # tests/shapes.py


def chair(leg_kind=0):
    legs = [[x, y, -0.4] for x in (0.3, -0.3) for y in (0.3, -0.3)]
    return Assembly([0, 0] + [leg_kind] * 4, [[0, 0, 0], [0, -0.35, 0.4]] + legs, np.zeros((6, 3)),
                    [[0.4, 0.4, 0.05], [0.4, 0.05, 0.35]] + [[0.04, 0.04, 0.35]] * 4)


CASES = {"chair": chair(), "chair_cyl": chair(1), "lamp": lamp(), "scattered": scattered()}


def noisy(a, seed, dt=0.03, dr=0.06, ds=0.1):
    rng = np.random.default_rng(seed)
    return Assembly(a.kinds, a.translation + rng.normal(0, dt, (len(a), 3)),
                    a.rotation + rng.normal(0, dr, (len(a), 3)), a.scale * np.exp(rng.normal(0, ds, (len(a), 3))))


def quantized(a):
    return decode(encode(a))


def chamfer(a, ref, count=4000, seed=11):
    """Independent check: the metric's sampling (random, outer surface of the union)."""
    p, _, _ = sample_union_surface(a, count, seed)
    return nearest(ref, p)[1].mean() + nearest(p, ref)[1].mean()


@pytest.fixture(scope="module")
def clouds():
    out = {}
    for name, truth in CASES.items():
        pts, nrm, _ = sample_union_surface(truth, 2048, 7)
        ref, _, _ = sample_union_surface(truth, 4000, 8)
        out[name] = (pts, nrm, ref)
    return out


@pytest.fixture(scope="module")
def results(clouds):
    """(case, perturbation) -> start, refined, and both assemblies' fit score and Chamfer."""
    out = {}
    for name, truth in CASES.items():
        pts, nrm, ref = clouds[name]
        for how, start in (("noise", noisy(truth, 3)), ("quantized", quantized(truth)), ("truth", truth)):
            done = refine(start, pts, nrm)
            out[name, how] = dict(start=start, done=done, score=(score(start, pts), score(done, pts)),
                                  cd=(chamfer(start, ref), chamfer(done, ref)))
        out[name, "ideal"] = chamfer(truth, ref)
    return out


@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("how", ["noise", "quantized", "truth"])
def test_refinement_never_worse(results, name, how):
    r = results[name, how]
    assert r["score"][1] <= r["score"][0] + 5e-4  # the pruning budget, nothing more
    assert r["cd"][1] <= r["cd"][0] + 1e-3  # sampling noise of the independent check


@pytest.mark.parametrize("name", CASES)
def test_refinement_improves_perturbed(results, name):
    ideal = results[name, "ideal"]
    before, after = results[name, "noise"]["cd"]
    # Most of the error above what the true assembly scores is removed.
    assert after - ideal < 0.35 * (before - ideal), (before, after, ideal)
    before, after = results[name, "quantized"]["cd"]
    assert after < before


def test_output_is_canonical_and_valid(results):
    for key, r in results.items():
        if key[1] == "ideal":
            continue
        done = r["done"]
        again = canonicalize(done)
        assert np.allclose(again.rotation, done.rotation) and np.allclose(again.scale, done.scale)
        assert np.all(done.scale > 0) and np.all(np.isfinite(done.translation))


def test_strength_zero_and_empty_inputs():
    a = noisy(chair(), 1)
    pts, nrm, _ = sample_union_surface(chair(), 512, 0)
    same = refine(a, pts, nrm, strength=0)
    assert np.allclose(same.matrices(), canonicalize(a).matrices())
    assert len(refine(Assembly(), pts, nrm)) == 0
    assert len(refine(a, np.zeros((0, 3)), None)) == len(a)


def test_without_normals_still_improves(clouds):
    pts, _, ref = clouds["chair"]
    start = noisy(chair(), 5)
    assert chamfer(refine(start, pts, None), ref) < chamfer(start, ref)


def test_prune_drops_buried_and_duplicate_parts(clouds):
    pts, nrm, _ = clouds["chair"]
    truth = chair()
    extra = Assembly([0, 0], [[0.05, 0.0, 0.0], [0.3, 0.3, -0.4]], np.zeros((2, 3)),
                     [[0.1, 0.1, 0.02], [0.04, 0.04, 0.35]])  # inside the seat; a leg twice
    a = Assembly.concatenate([truth, extra])
    out = refine(a, pts, nrm)
    assert len(out) == len(truth)
    assert len(refine(a, pts, nrm, prune=False, merge=False)) == len(a)


def test_merge_joins_two_halves_of_a_plank():
    plank = Assembly([0], [[0, 0, 0]], [[0, 0, 0]], [[0.6, 0.2, 0.05]])
    pts, nrm, _ = sample_union_surface(plank, 2048, 3)
    halves = Assembly([0, 0], [[-0.3, 0, 0], [0.3, 0, 0]], np.zeros((2, 3)), [[0.3, 0.2, 0.05]] * 2)
    out = refine(halves, pts, nrm, prune=False)
    assert len(out) == 1
    assert np.allclose(np.sort(out.scale[0]), [0.05, 0.2, 0.6], atol=0.01)


@pytest.mark.parametrize("kind", [0, 1, 2])
def test_signed_distance_matches_dense_sampling(kind):
    a = Assembly([kind], [[0.1, -0.05, 0.0]], [[0.3, 0.2, -0.5]], [[0.4, 0.15, 0.1]])
    surf, _, _ = sample_primitives(a, 60000, 1)
    p = np.random.default_rng(0).uniform(-0.7, 0.7, (200, 3))
    sd = signed_distance(a, p)[:, 0]
    assert np.array_equal(sd < 0, a.contains(p)[:, 0])
    assert np.abs(np.abs(sd) - nearest(p, surf)[1]).max() < 0.01  # dense-sampling error
    u = (p - a.translation) @ a.rotations()[0]
    d, c, _ = closest(np.full(len(p), kind), np.repeat(a.scale, len(p), 0), u)
    assert np.allclose(np.linalg.norm(u - c, axis=1), np.abs(d))



def test_a_known_bound_keeps_the_row_minimum_exact():
    a = scattered(8, seed=2)
    p = np.random.default_rng(0).uniform(-0.8, 0.8, (500, 3))
    exact = signed_distance(a, p)
    bound = exact[:, :4].min(1)  # the first four primitives' distances, known
    rest = signed_distance(a.subset(np.arange(4, 8)), p, exact=False, bound=bound)
    assert np.allclose(np.minimum(bound, rest.min(1)), exact.min(1), atol=1e-12)

def test_core_modules_need_only_numpy():
    blocker = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('scipy', 'torch', 'bpy', 'trimesh'):\n"
        "            raise ImportError('blocked ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "import primitive_anything_addon.core.refine, primitive_anything_addon.core.symmetry\n"
        "import primitive_anything_addon.core.snapping, primitive_anything_addon.core.postprocess\n"
    )
    subprocess.run([sys.executable, "-c", blocker], check=True)


def test_mirror_refinement_is_exact_and_fits(clouds):
    pts, nrm, ref = clouds["chair_cyl"]
    plane = Mirror(np.array([1.0, 0.0, 0.0]), 0.0)
    start = noisy(chair(1), 3)
    out = refine(start, pts, nrm, mirror=plane)
    assert asymmetry(out, plane) < 1e-9
    assert chamfer(out, ref) < chamfer(refine(start, pts, nrm), ref) + 1e-3


def test_postprocess_refines_symmetrizes_and_snaps(clouds):
    pts, nrm, ref = clouds["chair"]
    start = quantized(noisy(chair(), 6, dt=0.01, dr=0.02, ds=0.03))
    out, info = postprocess(start, pts, nrm)
    assert info["mirror"] is not None and abs(info["mirror"]["normal"][0]) > 0.999
    plane = Mirror(np.array(info["mirror"]["normal"]), info["mirror"]["offset"])
    assert asymmetry(out, plane) < 1e-9
    assert info["score"][1] < info["score"][0] and info["primitives"] == (6, 6)
    assert chamfer(out, ref) < chamfer(start, ref)


def test_primitive_cost_removes_a_redundant_duplicate(clouds):
    """A second, thinner seat inside the first barely changes the fit: without a price per
    primitive it stays (it helps a little), with the default price it goes."""
    from primitive_anything_addon.core.refine import PRIMITIVE_COST

    pts, nrm, _ = clouds["chair"]
    extra = Assembly([0], [[0.0, 0.05, 0.03]], [[0, 0, 0]], [[0.38, 0.3, 0.03]])
    start = Assembly.concatenate([chair(), extra])
    free = refine(start, pts, nrm, tolerance=0.0, cost=0.0)
    priced = refine(start, pts, nrm, tolerance=0.0)
    assert len(free) == 7 and len(priced) == 6
    assert score(priced, pts) < score(free, pts) + PRIMITIVE_COST


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_group_removals_match_dropping_each_group(seed):
    """Pruning ranks every group by the score and gap after removing it, without building an
    evaluation per group: the numbers must be what dropping the group's members gives."""
    from primitive_anything_addon.core.fit import Layout, drop, evaluate, group_removals, largest_gap

    a = scattered(9, seed)
    pts = sample_union_surface(lamp(), 1500, seed)[0]  # an input the assembly fits badly: many owners
    layout = Layout.of(a.kinds, 0)
    ev = evaluate(a, layout, pts, all_samples=True)
    groups = [(0,), (3,), (1, 2), (4, 8), (5, 6), (7,)]
    scores, gaps = group_removals(ev, groups)
    for g, s, gap in zip(groups, scores, gaps):
        e, lay = ev, layout
        for i in sorted(g, reverse=True):
            e, lay = drop(e, lay, i)
        assert s == pytest.approx(e.score, rel=1e-9, abs=1e-12)
        assert gap == pytest.approx(largest_gap(e), rel=1e-9, abs=1e-12)
