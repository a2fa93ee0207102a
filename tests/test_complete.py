"""Coverage completion: missing parts come back, never worse, mirror pairs exact, size limit kept.

    .venv/bin/python -m pytest -q tests/test_complete.py
"""
import numpy as np
import pytest

from primitive_anything_addon.core.complete import (GAP, complete, fit_cluster, oriented_box, uncovered,
                                                    voxel_clusters)
from primitive_anything_addon.core.fit import nearest, score
from primitive_anything_addon.core.postprocess import postprocess
from primitive_anything_addon.core.primitives import Assembly, euler_to_matrix
from primitive_anything_addon.core.sampling import sample_union_surface
from primitive_anything_addon.core.symmetry import Mirror, asymmetry

from shapes import chamfer, cloud, lamp, scattered  # tests/shapes.py

X_PLANE = Mirror(np.array([1.0, 0.0, 0.0]), 0.0)


def chair():
    """Seat, back, legs 2..5 at (+-0.3, +-0.3); symmetric about x = 0 (legs 2 <-> 4, 3 <-> 5)."""
    legs = [[x, y, -0.4] for x in (0.3, -0.3) for y in (0.3, -0.3)]
    return Assembly([0, 0] + [0] * 4, [[0, 0, 0], [0, -0.35, 0.4]] + legs, np.zeros((6, 3)),
                    [[0.4, 0.4, 0.05], [0.4, 0.05, 0.35]] + [[0.04, 0.04, 0.35]] * 4)


def five_boxes():
    """A slab, a wall, a post, a fin and a cap: one connected, U-shaped input."""
    return Assembly([0] * 5, [[0, 0, -0.5], [-0.5, 0, 0], [0.5, 0, 0.1], [0, 0.4, 0.3], [0, -0.3, 0.5]],
                    np.zeros((5, 3)),
                    [[0.6, 0.3, 0.08], [0.08, 0.3, 0.4], [0.1, 0.1, 0.5], [0.3, 0.05, 0.2], [0.2, 0.2, 0.1]])


def test_missing_leg_comes_back():
    truth = chair()
    pts, nrm = cloud(truth)
    ref = cloud(truth, 4000, 8)[0]
    start = truth.subset([0, 1, 2, 3, 4])  # leg 5 at (-0.3, -0.3) missing
    out, info = complete(start, pts, nrm)
    ideal, before, after = chamfer(truth, ref), chamfer(start, ref), chamfer(out, ref)
    assert after - ideal < 0.2 * (before - ideal), (before, after, ideal)
    assert info["rounds"] >= 1 and info["score"][1] < 0.6 * info["score"][0]
    leg = np.array([-0.3, -0.3, -0.4])
    assert np.linalg.norm(out.translation - leg, axis=1).min() < 0.05
    assert uncovered(out, pts).mean() < 0.01


def test_postprocess_completes_the_chair_and_keeps_it_symmetric():
    truth = chair()
    pts, nrm = cloud(truth)
    ref = cloud(truth, 4000, 8)[0]
    start = truth.subset([0, 1, 2, 4])  # both back legs: symmetrizing cannot bring them back
    out, info = postprocess(start, pts, nrm)
    off, _ = postprocess(start, pts, nrm, complete=False)
    assert info["mirror"] is not None and info["completed"] == 2
    plane = Mirror(np.array(info["mirror"]["normal"]), info["mirror"]["offset"])
    assert asymmetry(out, plane) < 1e-9
    assert chamfer(out, ref) < chamfer(off, ref) - 0.005
    assert info["score"][1] <= score(off, pts)


def test_almost_empty_start_recovers_most_of_the_object():
    truth = five_boxes()
    pts, nrm = cloud(truth, 4096)
    ref = cloud(truth, 4000, 8)[0]
    tiny = Assembly([0], [[0, 0, 0]], [[0, 0, 0]], [[0.02, 0.02, 0.02]])
    out, info = complete(tiny, pts, nrm)
    ideal = chamfer(truth, ref)
    assert chamfer(out, ref) < ideal + 0.015, (chamfer(out, ref), ideal)
    assert uncovered(out, pts).mean() < 0.03
    assert 5 <= len(out) <= 10


CASES = {"chair": chair(), "lamp": lamp(), "scattered": scattered(10), "five": five_boxes()}


@pytest.mark.parametrize("name", CASES)
def test_never_worse(name):
    truth = CASES[name]
    pts, nrm = cloud(truth, 1024)
    rng = np.random.default_rng(3)
    starts = [truth, truth.subset(np.arange(0, len(truth), 2)),
              Assembly(truth.kinds, truth.translation + rng.normal(0, 0.05, (len(truth), 3)), truth.rotation,
                       truth.scale * np.exp(rng.normal(0, 0.2, (len(truth), 3))))]
    for start in starts:
        out, info = complete(start, pts, nrm)
        assert info["score"][1] <= info["score"][0] + 1e-12
        assert score(out, pts) <= score(start, pts) + 1e-12
        with_c, i1 = postprocess(start, pts, nrm)
        without, i0 = postprocess(start, pts, nrm, complete=False)
        assert i1["score"][1] <= i0["score"][1] + 1e-12


def test_good_fit_is_left_alone():
    truth = chair()
    pts, nrm = cloud(truth)
    out, info = complete(truth, pts, nrm)
    assert info["rounds"] == 0 and len(out) == len(truth)


def test_mirrored_completion_is_exact():
    truth = chair()
    pts, nrm = cloud(truth)
    start = truth.subset([0, 1, 2, 4])  # the back legs (y = -0.3), a mirror pair, are missing
    assert asymmetry(start, X_PLANE) < 1e-12
    out, info = complete(start, pts, nrm, mirror=X_PLANE)
    assert asymmetry(out, X_PLANE) < 1e-9
    assert info["added"] == 2
    for leg in ([0.3, -0.3, -0.4], [-0.3, -0.3, -0.4]):
        assert np.linalg.norm(out.translation - leg, axis=1).min() < 0.05


def test_mirrored_completion_across_the_plane():
    """A missing part straddling the plane comes back as one self-symmetric primitive."""
    truth = chair()
    pts, nrm = cloud(truth)
    start = truth.subset([0, 2, 3, 4, 5])  # no back
    out, info = complete(start, pts, nrm, mirror=X_PLANE)
    assert asymmetry(out, X_PLANE) < 1e-9
    assert info["added"] == 1
    assert np.linalg.norm(out.translation - [0, -0.35, 0.4], axis=1).min() < 0.05


def test_respects_max_primitives():
    truth = five_boxes()
    pts, nrm = cloud(truth)
    tiny = Assembly([0], [[0, 0, 0]], [[0, 0, 0]], [[0.02, 0.02, 0.02]])
    for limit in (1, 3):
        out, _ = complete(tiny, pts, nrm, max_primitives=limit)
        assert len(out) <= limit
    full, info = complete(truth.subset([0, 1, 2]), pts, nrm, max_primitives=3)
    assert len(full) <= 3
    out, info = postprocess(tiny, pts, nrm, max_primitives=2, symmetry=False)
    assert len(out) <= 2


def test_empty_inputs():
    pts, nrm = cloud(chair(), 1024)
    out, info = complete(Assembly(), pts, nrm)
    assert len(out) >= 4 and np.isfinite(info["score"][1])
    out, info = complete(chair(), np.zeros((0, 3)))
    assert len(out) == 6 and info["rounds"] == 0


def test_voxel_clusters():
    rng = np.random.default_rng(0)
    blob = rng.normal(0, 0.02, (50, 3))
    labels = voxel_clusters(np.concatenate([blob, blob + [0.5, 0, 0]]))
    assert len(np.unique(labels)) == 2 and len(np.unique(labels[:50])) == 1
    chain = np.arange(20)[:, None] * np.array([[0.04, 0.04, 0.04]])  # diagonal neighbours only
    assert len(np.unique(voxel_clusters(chain))) == 1
    assert len(voxel_clusters(np.zeros((0, 3)))) == 0


def test_oriented_box_of_a_turned_square_slab():
    """The principal axes of a square are arbitrary; the box still lines up with the slab."""
    slab = Assembly([0], [[0.1, 0.2, 0.0]], [[0, 0, np.radians(30)]], [[0.4, 0.4, 0.05]])
    pts, _ = cloud(slab, 1024)
    centre, R, half = oriented_box(pts)
    assert np.allclose(np.sort(half), [0.05, 0.4, 0.4], atol=0.03)
    assert np.allclose(centre, [0.1, 0.2, 0.0], atol=0.02)
    assert np.abs(R.T @ euler_to_matrix([0, 0, np.radians(30)])).max(0).min() > np.cos(np.radians(5))


def test_an_l_shape_is_split():
    ell = Assembly([0, 0], [[0, 0, -0.35], [-0.35, 0, 0.05]], np.zeros((2, 3)), [[0.4, 0.1, 0.05], [0.05, 0.1, 0.35]])
    pts, nrm = cloud(ell, 1024)
    parts = fit_cluster(pts, nrm)
    assert 2 <= len(parts) <= 4
    assert score(parts, pts) < GAP


def test_pipeline_and_cli_switch():
    from primitive_anything_addon.cli import _settings, build_parser
    from primitive_anything_addon.core.pipeline import Settings

    assert Settings().complete is True
    assert _settings(build_parser().parse_args(["abstract", "x.obj", "--no-complete"])).complete is False
    assert _settings(build_parser().parse_args(["abstract", "x.obj"])).complete is True


def test_symmetrizing_keeps_max_primitives():
    """Mirror images added by symmetrize must not take the result over the user's limit
    (they did, and then completion had no room left: a chair stayed 69 specks)."""
    truth = chair()
    pts, nrm = cloud(truth)
    one_side = truth.subset([0, 1, 2, 3])  # seat, back and the two legs at x = +0.3
    out, info = postprocess(one_side, pts, nrm, max_primitives=4, complete=False)
    assert len(out) <= 4
    out, info = postprocess(one_side, pts, nrm, max_primitives=6)
    assert len(out) <= 6 and info["mirror"] is not None


def test_the_pipeline_does_not_score_what_it_throws_away(monkeypatch):
    """info["score"] is for reports; the pipeline drops info, so the decoded assembly is not scored."""
    import primitive_anything_addon.core.postprocess as pp

    truth = chair()
    pts, nrm = cloud(truth)
    scored = []
    real = pp.score
    monkeypatch.setattr(pp, "score", lambda a, *args: scored.append(len(a)) or real(a, *args))
    start = truth.subset([0, 1, 2, 3, 4])
    measured, info = postprocess(start, pts, nrm, symmetry=False, complete=False)
    calls = len(scored)
    quick, fast_info = postprocess(start, pts, nrm, symmetry=False, complete=False, measure=False)
    np.testing.assert_array_equal(quick.matrices(), measured.matrices())
    assert len(scored) == calls and calls == 2 and np.isfinite(info["score"]).all()
    assert np.isnan(fast_info["score"]).all()


def table():
    """A top on four legs: one box over all of it fits the top and nothing else."""
    legs = [[x, y, -0.1] for x in (0.6, -0.6) for y in (0.6, -0.6)]
    return Assembly([0] * 5, [[0, 0, 0.65]] + legs, np.zeros((5, 3)), [[0.7, 0.7, 0.05]] + [[0.05, 0.05, 0.7]] * 4)


def test_volume_split_cuts_a_table_into_top_and_legs():
    from primitive_anything_addon.core.complete import volume_split

    pts, _ = cloud(table(), 1024)
    parts = volume_split(pts)
    assert len(parts) == 5 and sorted(np.concatenate(parts)) == list(range(len(pts)))
    top = max(parts, key=len)
    assert (pts[top, 2] > 0.55).all()
    assert volume_split(cloud(chair().subset([0]), 1024)[0]) [0].size == 1024  # one slab stays whole


def test_one_box_over_a_table_is_replaced():
    """Refinement alone cannot leave this local minimum; replacing the box by the cut-apart
    parts of its points does (HD of the box: the legs' gaps, ~0.6)."""
    truth = table()
    pts, nrm = cloud(truth)
    ref = cloud(truth, 4000, 8)[0]
    box = Assembly([0], [[0, 0, -0.05]], [[0, 0, 0]], [[0.65, 0.65, 0.75]])
    out, info = postprocess(box, pts, nrm)
    assert chamfer(out, ref) < chamfer(truth, ref) + 0.01
    assert 5 <= len(out) <= 9
    for leg in truth.translation[1:, :2]:
        assert np.linalg.norm(out.translation[:, :2] - leg, axis=1).min() < 0.05
    p, _, _ = sample_union_surface(out, 4000, 9)
    assert nearest(p, ref)[1].max() < 0.1 and nearest(ref, p)[1].max() < 0.1


def test_three_boxes_over_three_tables_are_all_replaced():
    """Each box hides a table's legs inside it, so no round sees anything uncovered: only
    replacements help, and one before and one after the rounds leave a box over one table."""
    tops, legs = [], []
    for cx in (-0.6, 0.0, 0.6):
        tops.append([cx, 0, 0.33])
        legs += [[cx + x, y, -0.05] for x in (0.22, -0.22) for y in (0.22, -0.22)]
    truth = Assembly([0] * 15, tops + legs, np.zeros((15, 3)), [[0.25, 0.25, 0.025]] * 3 + [[0.025, 0.025, 0.35]] * 12)
    pts, nrm = cloud(truth)
    ref = cloud(truth, 4000, 8)[0]
    boxes = Assembly([0] * 3, [[-0.6, 0, 0], [0, 0, 0], [0.6, 0, 0]], np.zeros((3, 3)), [[0.25, 0.25, 0.37]] * 3)
    out, _ = complete(boxes, pts, nrm)
    assert chamfer(out, ref) < chamfer(truth, ref) + 0.005  # one table left as a box: + 0.03
    for leg in truth.translation[3:, :2]:
        assert np.linalg.norm(out.translation[:, :2] - leg, axis=1).min() < 0.05


def test_an_answer_from_the_points_alone_competes(monkeypatch):
    """Besides the decoded answer (completed), one built from the points alone is a candidate;
    the one with the least score + cost * count is kept."""
    import primitive_anything_addon.core.postprocess as pp

    monkeypatch.setattr(pp, "BOARDS", False)  # the board answer has its own tests (test_boards.py)
    monkeypatch.setattr(pp, "WHOLE", False)  # ... and so has the decoded one kept whole (test_whole.py)
    truth = table()
    pts, nrm = cloud(truth)
    ref = cloud(truth, 4000, 8)[0]
    wrong = Assembly([2, 2], [[0.3, 0.3, -0.6], [-0.3, 0.3, -0.6]], np.zeros((2, 3)), [[0.1, 0.1, 0.1]] * 2)
    out, info = postprocess(wrong, pts, nrm)
    assert set(info["worth"]) == {"decoded", "completed", "scratch"}
    assert info["source"] == min(info["worth"], key=info["worth"].get)
    assert info["worth"]["scratch"] < info["worth"]["decoded"] - 0.1
    assert chamfer(out, ref) < chamfer(truth, ref) + 0.01 and len(out) <= 9
    kept, info = postprocess(truth, pts, nrm)
    assert info["source"] != "scratch" and len(kept) == 5
    monkeypatch.setattr(pp, "SCRATCH", False)
    assert "scratch" not in postprocess(wrong, pts, nrm)[1]["worth"]


def test_max_primitives_holds_for_every_answer():
    """An input over the limit loses to answers within it; a cluster cut into more parts than
    there is room for is cut less (a table in 3 primitives still beats a wrong pair)."""
    truth = table()
    pts, nrm = cloud(truth)
    ref = cloud(truth, 4000, 8)[0]
    wrong = Assembly([2, 2], [[0.3, 0.3, -0.6], [-0.3, 0.3, -0.6]], np.zeros((2, 3)), [[0.1, 0.1, 0.1]] * 2)
    out, _ = postprocess(wrong, pts, nrm, max_primitives=1)
    assert len(out) == 1
    out, _ = postprocess(wrong, pts, nrm, max_primitives=3)
    assert len(out) <= 3 and chamfer(out, ref) < 0.6 * chamfer(wrong, ref)
