"""Boards: a box per flat panel, found from the samples' planes; the hollow bookshelf it is for.

    .venv/bin/python -m pytest -q tests/test_boards.py
"""
import numpy as np

from primitive_anything_addon.core.boards import board_boxes
from primitive_anything_addon.core.postprocess import postprocess
from primitive_anything_addon.core.primitives import Assembly, euler_to_matrix
from primitive_anything_addon.core.sampling import sample_union_surface

from shapes import chamfer  # tests/shapes.py


def bookshelf():
    """Back, two sides, bottom, top and two shelves, 0.04 thick: open at the front (-y)."""
    t = 0.02
    centres = [[0, 0.28, 0], [-0.48, 0, 0], [0.48, 0, 0], [0, 0, -0.68], [0, 0, 0.68], [0, 0, -0.22], [0, 0, 0.22]]
    halves = [[0.5, t, 0.7], [t, 0.3, 0.7], [t, 0.3, 0.7]] + [[0.46, 0.26, t]] * 4
    return Assembly([0] * 7, centres, np.zeros((7, 3)), halves)


def cloud(a, count=4096, seed=3):
    p, n, _ = sample_union_surface(a, count, seed)
    return p, n


def test_every_board_of_a_bookshelf_is_found():
    truth = bookshelf()
    found = board_boxes(*cloud(truth))
    assert 7 <= len(found) <= 9  # a shelf's front edge may pair with nothing; nothing else is extra
    for c, h in zip(truth.translation, truth.scale):
        d = np.linalg.norm(found.translation - c, axis=1)
        i = int(np.argmin(d))
        assert d[i] < 0.04
        # the same board up to the frame's axis order (a seed: extents are trimmed percentiles)
        assert np.allclose(np.sort(np.abs(found.scale[i])), np.sort(h), atol=0.06)  # percentile extents


def test_normal_signs_do_not_matter():
    p, n = cloud(bookshelf())
    flip = np.where(np.random.default_rng(0).random(len(n)) < 0.5, -1.0, 1.0)[:, None]
    a, b = board_boxes(p, n), board_boxes(p, n * flip)
    assert len(a) == len(b) and np.allclose(a.translation, b.translation)


def test_solid_and_round_shapes_have_no_boards():
    cube = Assembly([0], [[0, 0, 0]], [[0, 0, 0]], [[0.5, 0.4, 0.3]])
    ball = Assembly([2], [[0, 0, 0]], [[0, 0, 0]], [[0.5, 0.5, 0.5]])
    can = Assembly([1], [[0, 0, 0]], [[0, 0, 0]], [[0.3, 0.3, 0.6]])
    for shape in (cube, ball, can):
        assert len(board_boxes(*cloud(shape))) == 0
    assert len(board_boxes(cloud(cube)[0], None)) == 0


def test_boards_facing_across_a_narrow_gap_stay_apart():
    """Nearest faces pair first: two 0.04 boards 0.06 apart are two boards, not one slab."""
    pair = Assembly([0, 0], [[0, 0, -0.05], [0, 0, 0.05]], np.zeros((2, 3)), [[0.5, 0.4, 0.02]] * 2)
    found = board_boxes(*cloud(pair))
    assert len(found) == 2
    assert np.allclose(np.sort(found.translation[:, 2]), [-0.05, 0.05], atol=0.01)
    assert np.all(np.min(np.abs(found.scale), axis=1) < 0.03)


def test_a_hollow_bookshelf_is_not_one_box():
    """The decoded answer is one box over the whole shelf: completion sees nothing uncovered and
    the points-alone answer is a box too; the board answer wins and has the shelves."""
    truth = bookshelf()
    pts, nrm = cloud(truth)
    ref = cloud(truth, 4000, 8)[0]
    one_box = Assembly([0], [[0, 0, 0]], [[0, 0, 0]], [[0.5, 0.3, 0.7]])
    out, info = postprocess(one_box, pts, nrm)
    assert info["source"] == "boards" and "boards" in info["options"]
    assert 6 <= len(out) <= 10
    assert chamfer(out, ref) < chamfer(one_box, ref) * 0.6
    assert chamfer(out, ref) < chamfer(truth, ref) + 0.01


def test_legs_flush_with_a_table_top_make_no_panel():
    """The legs' outer faces and the top's edge share a plane and touch: one patch that does not
    fill its footprint, so it is no board (it used to become a wall from leg to leg)."""
    legs = [[x, y, -0.2] for x in (0.46, -0.46) for y in (0.46, -0.46)]
    table = Assembly([0] * 5, [[0, 0, 0.47]] + legs, np.zeros((5, 3)), [[0.5, 0.5, 0.03]] + [[0.04, 0.04, 0.64]] * 4)
    found = board_boxes(*cloud(table))
    assert len(found) >= 1  # the top
    wide = np.sort(np.abs(found.scale), axis=1)[:, 1] > 0.2  # two long sides: a panel
    assert np.all(found.translation[wide, 2] > 0.4)  # every panel is the top, none spans the legs


def test_tilted_boards_are_found_in_their_own_direction():
    """A lean-to: two boards tilted 35 degrees either way about x, off the shape's box axes."""
    tilt = np.radians(35.0)
    lean = Assembly([0, 0], [[0, -0.3, 0], [0, 0.3, 0]], [[tilt, 0, 0], [-tilt, 0, 0]], [[0.5, 0.02, 0.45]] * 2)
    found = board_boxes(*cloud(lean))
    assert len(found) == 2
    for i in range(2):
        j = int(np.argmin(np.linalg.norm(found.translation - lean.translation[i], axis=1)))
        assert np.linalg.norm(found.translation[j] - lean.translation[i]) < 0.04
        thin = euler_to_matrix(found.rotation[j])[:, int(np.argmin(found.scale[j]))]
        assert abs(thin @ euler_to_matrix(lean.rotation[i])[:, 1]) > 0.99  # the same board normal
        assert np.min(found.scale[j]) < 0.03
