"""Kind switching: a primitive of the wrong kind becomes the right one; right ones stay.

    .venv/bin/python -m pytest -q tests/test_kinds.py
"""
import numpy as np

from primitive_anything_addon.core.fit import score
from primitive_anything_addon.core.kinds import Swaps, switch_kinds, trials
from primitive_anything_addon.core.primitives import CUBOID, CYLINDER, ELLIPSOID, Assembly, matrix_to_euler
from primitive_anything_addon.core.sampling import sample_union_surface
from primitive_anything_addon.core.symmetry import Mirror, mirror_partners

from shapes import lamp, scattered  # tests/shapes.py


def cloud(a, count=4096, seed=3):
    p, n, _ = sample_union_surface(a, count, seed)
    return p, n


def table(top_kind):
    """A top on four legs; the top of ``top_kind``."""
    legs = [[x, y, -0.35] for x in (-0.5, 0.5) for y in (-0.5, 0.5)]
    return Assembly([top_kind] + [CUBOID] * 4, [[0, 0, 0.3]] + legs, np.zeros((5, 3)),
                    [[0.6, 0.6, 0.05]] + [[0.04, 0.04, 0.3]] * 4)


def test_a_round_top_on_a_square_table_becomes_a_box():
    p, n = cloud(table(CUBOID))
    guess = table(CYLINDER)
    guess.scale[0, :2] = 0.7  # the decoder's disc, a little past the square's sides
    out, switched = switch_kinds(guess, p, n)
    assert switched == 1
    assert list(out.kinds) == [CUBOID] * 5
    assert score(out, p) < 0.8 * score(guess, p)
    assert np.allclose(out.scale[0], [0.6, 0.6, 0.05], atol=0.04)


def test_a_box_standing_for_a_ball_becomes_an_ellipsoid():
    ball = Assembly([ELLIPSOID], [[0, 0, 0]], [[0, 0, 0]], [[0.5, 0.5, 0.5]])
    p, n = cloud(ball)
    out, switched = switch_kinds(Assembly([CUBOID], [[0, 0, 0]], [[0, 0, 0]], [[0.45, 0.45, 0.45]]), p, n)
    assert switched == 1 and out.kinds[0] == ELLIPSOID


def test_a_lying_can_found_along_the_boxs_own_axis():
    can = Assembly([CYLINDER], [[0, 0, 0]], [[0, np.pi / 2, 0]], [[0.2, 0.2, 0.7]])  # axis along x
    p, n = cloud(can)
    out, _ = switch_kinds(Assembly([CUBOID], [[0, 0, 0]], [[0, 0, 0]], [[0.7, 0.2, 0.2]]), p, n)
    assert out.kinds[0] == CYLINDER
    axis = out.rotations()[0][:, 2]
    assert abs(axis[0]) > 0.99


def test_right_kinds_are_kept_unchanged():
    truth = table(CUBOID)
    p, n = cloud(truth)
    out, switched = switch_kinds(truth, p, n)
    assert switched == 0
    assert list(out.kinds) == list(truth.kinds) and np.allclose(out.scale, truth.scale)


def test_mirror_partners_switch_together_and_stay_exact():
    # two round stools standing for two square ones, mirrored about x = 0
    stools = Assembly([CUBOID, CUBOID], [[-0.4, 0, 0], [0.4, 0, 0]], np.zeros((2, 3)), [[0.25, 0.25, 0.3]] * 2)
    p, n = cloud(stools)
    guess = Assembly([CYLINDER, CYLINDER], stools.translation, np.zeros((2, 3)), [[0.28, 0.28, 0.3]] * 2)
    plane = Mirror(np.array([1.0, 0, 0]), 0.0)
    out, switched = switch_kinds(guess, p, n, mirror=plane)
    assert switched == 2 and list(out.kinds) == [CUBOID, CUBOID]
    assert list(mirror_partners(out, plane)) == [1, 0]


def test_every_trial_is_another_kind_with_positive_extents():
    a = Assembly([CUBOID, CYLINDER, ELLIPSOID], np.zeros((3, 3)), [[0.1, 0.2, 0.3]] * 3, [[0.1, 0.2, 0.3]] * 3)
    for i in range(3):
        kinds = {k for k, R, s in trials(a, i)}
        assert kinds == {CUBOID, CYLINDER, ELLIPSOID} - {int(a.kinds[i])}
        for k, R, s in trials(a, i):
            assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) > 0 and (s > 0).all()


def test_postprocess_switches_the_decoded_answer(monkeypatch):
    from primitive_anything_addon.core import postprocess as pp

    p, n = cloud(table(CUBOID))
    guess = table(CYLINDER)
    guess.scale[0, :2] = 0.7
    out, info = pp.postprocess(guess, p, n, complete=False, symmetry=False)
    assert list(out.kinds) == [CUBOID] * 5
    monkeypatch.setattr(pp, "SWITCH", False)
    kept, _ = pp.postprocess(guess, p, n, complete=False, symmetry=False)
    assert CYLINDER in kept.kinds


def test_swapped_scores_equal_a_full_evaluation():
    for a in (lamp(), scattered(10, seed=4)):
        p, _ = cloud(a, 1024, seed=5)
        a = a.copy()
        a.scale *= 1.1  # not a perfect fit: covered and uncovered points both matter
        judge = Swaps(a, p)
        assert np.isclose(judge.base, score(a, p), rtol=1e-12)
        for i in range(len(a)):
            for kind, R, s in trials(a, i)[:3]:
                b = a.copy()
                b.kinds[i], b.rotation[i], b.scale[i] = kind, matrix_to_euler(R), s
                assert np.isclose(judge.score(b, [i]), score(b, p), rtol=1e-9)
        both = a.copy()
        both.kinds[[0, 1]] = ELLIPSOID
        assert np.isclose(judge.score(both, [0, 1]), score(both, p), rtol=1e-9)


def test_the_chosen_answer_gets_its_kinds_revisited(monkeypatch):
    from primitive_anything_addon.core import postprocess as pp

    bottle = Assembly([CYLINDER, CYLINDER], [[0, 0, -0.2], [0, 0, 0.5]], np.zeros((2, 3)),
                      [[0.3, 0.3, 0.5], [0.1, 0.1, 0.25]])
    p, n = cloud(bottle)
    boxed_neck = Assembly([CYLINDER, CUBOID], bottle.translation, np.zeros((2, 3)), bottle.scale)

    def completion(a, *args, **kw):  # a completion that fits the neck with a box
        return (boxed_neck, {"rounds": 1}) if len(a) == 1 else (Assembly(), {"rounds": 0})

    monkeypatch.setattr(pp, "complete_assembly", completion)
    monkeypatch.setattr(pp, "BOARDS", False)
    out, info = pp.postprocess(bottle.subset([0]), p, n, symmetry=False)
    assert info["source"] == "completed"
    assert list(out.kinds) == [CYLINDER, CYLINDER]
