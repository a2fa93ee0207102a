"""overlap.py: two primitives that are one solid become one."""
import numpy as np

from primitive_anything_addon.core.overlap import collapse_duplicates, join_pieces
from primitive_anything_addon.core.primitives import Assembly
from primitive_anything_addon.core.symmetry import Mirror, asymmetry, reflect

X = Mirror(np.array([1.0, 0.0, 0.0]), 0.0)


def test_the_later_of_two_equal_primitives_goes():
    box = Assembly([0], [[0.1, 0.2, 0.0]], [[0.0, 0.0, 0.3]], [[0.4, 0.2, 0.1]])
    other = Assembly([0], [[0.6, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[0.1, 0.1, 0.1]])
    same = box.copy()
    same.rotation[0, 2] += np.pi  # the same box, its axes the other way round
    out, gone = collapse_duplicates(Assembly.concatenate([box, other, same]))
    assert gone == 1 and len(out) == 2
    np.testing.assert_allclose(out.translation, [box.translation[0], other.translation[0]])


def test_a_mirror_pair_that_is_one_disc_becomes_one_on_the_plane():
    # a round disc across the plane, turned and tilted a little, and its mirror image: what a
    # square box's mirror pair becomes when both turn into cylinders (a torus's middle)
    disc = Assembly([1], [[0.012, 0.0, 0.0]], [[0.02, 0.02, 0.18]], [[0.79, 0.79, 0.13]])
    leg = Assembly([0], [[0.5, 0.0, -0.5]], [[0.0, 0.0, 0.0]], [[0.05, 0.05, 0.3]])
    pair = Assembly.concatenate([disc, reflect(disc, X), leg, reflect(leg, X)])
    assert asymmetry(pair, X) < 1e-9
    out, gone = collapse_duplicates(pair, X)
    assert gone == 1 and len(out) == 3
    assert asymmetry(out, X) < 1e-6  # still exactly symmetric: the disc is its own image
    assert abs(out.translation[0, 0]) < 1e-9


def test_primitives_that_only_overlap_stay():
    a = Assembly([0, 0], [[0.0, 0.0, 0.0], [0.15, 0.0, 0.0]], np.zeros((2, 3)), [[0.5, 0.3, 0.2]] * 2)
    out, gone = collapse_duplicates(a)
    assert gone == 0 and out is a
    ball = Assembly([2], [[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[0.5, 0.5, 0.5]])
    box = Assembly([0], [[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[0.45, 0.45, 0.45]])
    assert collapse_duplicates(Assembly.concatenate([ball, box]))[1] == 0  # each sticks out of the other


def test_a_primitive_inside_another_goes():
    body = Assembly([1], [[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[0.3, 0.3, 0.6]])
    core = Assembly([1], [[0.0, 0.0, 0.15]], [[0.0, 0.0, 0.0]], [[0.29, 0.29, 0.3]])  # the same axis, shorter
    lid = Assembly([0], [[0.0, 0.0, 0.7]], [[0.0, 0.0, 0.0]], [[0.2, 0.2, 0.15]])  # half out of the body
    out, gone = collapse_duplicates(Assembly.concatenate([core, body, lid]))
    assert gone == 1 and len(out) == 2
    np.testing.assert_allclose(out.scale, [body.scale[0], lid.scale[0]])


def test_a_mirror_pair_sunk_in_a_body_goes_with_its_image():
    body = Assembly([1], [[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[0.4, 0.4, 0.6]])
    disc = Assembly([1], [[0.15, 0.0, 0.3]], [[0.0, 0.4, 0.0]], [[0.1, 0.1, 0.01]])
    arm = Assembly([0], [[0.5, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[0.2, 0.05, 0.05]])  # it sticks out
    pair = Assembly.concatenate([body, disc, reflect(disc, X), arm, reflect(arm, X)])
    assert asymmetry(pair, X) < 1e-9
    out, gone = collapse_duplicates(pair, X)
    assert gone == 2 and len(out) == 3
    assert asymmetry(out, X) < 1e-9


def _rod(lengths, width=0.0015, turns=None, widths=None, axis=1):
    """Boxes end to end along ``axis`` from -0.8, as the decoder lays out a thin rod: pieces of
    different lengths, each turned a little and a little wider or narrower than the next."""
    n = len(lengths)
    turns = np.zeros(n) if turns is None else np.asarray(turns)
    widths = np.full(n, width) if widths is None else np.asarray(widths)
    ends = -0.8 + np.concatenate([[0.0], np.cumsum(lengths)])
    t, r, s = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    t[:, axis] = (ends[:-1] + ends[1:]) / 2
    r[:, 2] = turns
    s[:] = widths[:, None]
    s[:, axis] = np.asarray(lengths) / 2
    return Assembly([0] * n, t, r, s)


def test_the_pieces_of_a_thin_rod_become_one_bar():
    lengths = [0.07, 0.1, 0.05, 0.2, 0.04, 0.12, 0.3, 0.08, 0.16, 0.48]
    rod = _rod(lengths, turns=[0.001, -0.002, 0.0, 0.0015, -0.001, 0.002, 0.0, -0.0005, 0.001, 0.0],
               widths=[0.0014, 0.0015, 0.0016, 0.0014, 0.0015, 0.0014, 0.0016, 0.0015, 0.0014, 0.0015])
    out, joined = join_pieces(rod)
    assert joined == 9 and len(out) == 1
    np.testing.assert_allclose(np.sort(out.scale[0]), [0.0014, 0.0016, 0.8], atol=2e-4)
    np.testing.assert_allclose(out.translation[0], [0.0, 0.0, 0.0], atol=1e-3)


def test_a_rod_across_or_along_the_mirror_plane_stays_exactly_symmetric():
    lengths = [0.2, 0.4, 0.2, 0.2, 0.4, 0.2]  # pieces in mirror pairs about y = 0 (their own ends' middle)
    rod = _rod(lengths)
    Y = Mirror(np.array([0.0, 1.0, 0.0]), 0.0)
    assert asymmetry(rod, Y) < 1e-9
    out, joined = join_pieces(rod, Y)
    assert len(out) == 1 and asymmetry(out, Y) < 1e-9
    lying = _rod([0.1, 0.5, 0.2, 0.8], widths=[0.006, 0.0065, 0.006, 0.007])  # on the plane x = 0: each piece its own image
    assert asymmetry(lying, X) < 1e-9
    out, joined = join_pieces(lying, X)
    assert joined == 3 and len(out) == 1 and asymmetry(out, X) < 1e-9


def test_pieces_side_by_side_and_bars_of_other_widths_stay():
    pickets = Assembly([0] * 4, [[x, 0.0, 0.0] for x in (-0.3, -0.1, 0.1, 0.3)], np.zeros((4, 3)), [[0.1, 0.01, 0.5]] * 4)
    drawers = Assembly([0] * 2, [[0.0, 0.0, 0.1], [0.0, 0.0, 0.3]], np.zeros((2, 3)), [[0.4, 0.3, 0.1]] * 2)
    cubes = Assembly([0] * 2, [[0.0, 0.0, 0.0], [0.2, 0.0, 0.0]], np.zeros((2, 3)), [[0.1, 0.1, 0.1]] * 2)
    leg_and_post = _rod([0.6, 0.6], widths=[0.008, 0.004])  # a post on a leg twice its width
    wagons = _rod([0.5, 0.55, 0.55], widths=[0.1, 0.1, 0.1])  # wide: a train's wagons, a tower's tiers are parts
    elbow = Assembly([0] * 2, [[0.0, 0.0, 0.0], [0.25, 0.0, 0.0]], [[0.0, 0.0, 0.0], [0.0, 0.0, 0.3]], [[0.2, 0.005, 0.005]] * 2)
    for a in (pickets, drawers, cubes, leg_and_post, wagons, elbow):
        out, joined = join_pieces(a)
        assert joined == 0 and out is a


def test_cylinders_join_along_their_axis_only():
    along = Assembly([1] * 3, [[0.0, 0.0, z] for z in (-0.5, -0.1, 0.45)], np.zeros((3, 3)),
                     [[0.008, 0.008, 0.1], [0.008, 0.008, 0.3], [0.008, 0.008, 0.25]])  # a cable
    out, joined = join_pieces(along)
    assert joined == 2 and len(out) == 1 and out.kinds[0] == 1
    np.testing.assert_allclose(out.scale[0], [0.008, 0.008, 0.65], atol=1e-9)
    np.testing.assert_allclose(out.translation[0], [0.0, 0.0, 0.05], atol=1e-9)
    across = Assembly([1] * 2, [[0.0, 0.0, 0.0], [0.03, 0.0, 0.0]], np.zeros((2, 3)), [[0.015, 0.002, 0.002]] * 2)
    assert join_pieces(across)[0] is across  # flat discs edge to edge: no cylinder spans them


def test_a_thin_rod_comes_out_as_one_bar():
    # the bundled decoder lays a 1 mm x 1 m rod out as 16 boxes end to end, of 0.02 to 0.1 each
    # (README, Where it goes wrong); rows.py calls them a row, and refinement's merges stop at five
    import trimesh

    from primitive_anything_addon.core.engine import load_model
    from primitive_anything_addon.core.pipeline import Settings, abstract_mesh

    rod = trimesh.creation.cylinder(radius=0.001, height=1.0, sections=24)
    rod.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    out = abstract_mesh(np.asarray(rod.vertices), np.asarray(rod.faces), Settings(), load_model()).assembly
    assert len(out) == 1
    assert np.sort(out.scale[0])[-1] > 0.49  # the whole metre, in the input's coordinates
