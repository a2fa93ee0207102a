"""Rings: a cluster with a hole through it is cut round the hole, nothing else is.

    .venv/bin/python -m pytest -q tests/test_rings.py
"""
import numpy as np
import pytest
import trimesh

from primitive_anything_addon.core import rings
from primitive_anything_addon.core.complete import complete, fit_cluster, oriented_box, volume_split
from primitive_anything_addon.core.distance import signed_distance
from primitive_anything_addon.core.fit import score
from primitive_anything_addon.core.primitives import Assembly
from primitive_anything_addon.core.symmetry import Mirror, asymmetry

from shapes import cloud  # tests/shapes.py


def surface(mesh, count=2048, seed=3):
    p, faces = trimesh.sample.sample_surface(mesh, count, seed=seed)
    return p, mesh.face_normals[faces]


def torus(major=0.6, minor=0.2, tilt=0.0):
    """A ring in the model frame (longest side 1.6 by default), its axis tilted about x."""
    t = trimesh.creation.torus(major, minor)
    t.apply_transform(trimesh.transformations.rotation_matrix(tilt, [1, 0, 0]))
    return t


def framed(points, normals):
    _, R, _ = oriented_box(points)
    return (points - points.mean(0)) @ R, normals @ R, R


@pytest.mark.parametrize("tilt", [0.0, 0.5, np.pi / 2])
def test_a_torus_is_cut_into_sectors_round_its_hole(tilt):
    p, n = surface(torus(tilt=tilt), 1024)
    parts = volume_split(p, normals=n)
    assert len(parts) == 8 and sorted(np.concatenate(parts)) == list(range(len(p)))
    # each sector is an arc: its points span at most a quarter of the ring's width
    assert max(np.ptp(p[r], axis=0).max() for r in parts) < 0.5 * np.ptp(p, axis=0).max()


@pytest.mark.parametrize("turn", [0.0, 0.3, 1.0])
def test_the_sectors_start_on_a_model_axis_however_the_box_is_turned(turn):
    """A round ring's box may lie at any turn in its plane; the sectors must not, or a mirror
    plane of the model frame would cut through them instead of between them."""
    p, n = surface(torus(), 2048)
    c, s = np.cos(turn), np.sin(turn)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    parts, _ = rings.sectors(p @ R, n @ R, R)
    centres = np.array([p[r].mean(0) for r in parts])
    angles = np.sort(np.degrees(np.arctan2(centres[:, 1], centres[:, 0])) % 360.0)
    assert np.allclose(angles, np.arange(0.0, 360.0, 45.0), atol=3.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_completion_cuts_a_ring_on_the_model_axes(seed):
    p, n = surface(torus(), 1024, seed=seed)
    parts = volume_split(p, normals=n)
    centres = np.array([p[r].mean(0) for r in parts])
    angles = np.degrees(np.arctan2(centres[:, 1], centres[:, 0])) % 45.0
    assert np.all(np.minimum(angles, 45.0 - angles) < 4.0)


def test_a_thinner_ring_gets_no_fewer_sectors():
    thick = rings.sectors(*framed(*surface(torus(0.6, 0.2), 1024)))
    thin = rings.sectors(*framed(*surface(torus(0.7, 0.03), 1024)))
    assert len(thin[0]) > len(thick[0]) == 8
    assert len(rings.sectors(*framed(*surface(torus(0.7, 0.03), 1024)), most=8)[0]) == 8


@pytest.mark.parametrize("mesh", [
    trimesh.creation.box([1.2, 0.8, 0.3]),
    trimesh.creation.icosphere(3, 0.7),
    trimesh.creation.cylinder(0.7, 0.3),  # a disc: its faces cover the middle
])
def test_solids_are_no_rings(mesh):
    assert rings.sectors(*framed(*surface(mesh, 1024))) is None


def test_the_walls_of_a_solid_cut_off_its_ends_are_no_ring():
    """A box's sides with its top and bottom cut away leave the middle as empty as a ring's
    hole would, but face away from it."""
    p, n = surface(trimesh.creation.box([1.2, 1.0, 0.6]), 4096)
    side = np.abs(p[:, 2]) < 0.25
    assert rings.sectors(*framed(p[side], n[side])) is None
    assert rings.sectors(*framed(p[side], -n[side])) is not None  # the same walls round a hole


def test_a_ring_with_a_gap_is_no_ring():
    p, n = surface(torus(), 2048)
    c = np.abs(np.arctan2(p[:, 1], p[:, 0])) > 0.6  # a C: 70 degrees cut away
    assert rings.sectors(*framed(p[c], n[c])) is None


def test_a_square_frame_keeps_its_four_bars():
    bars = Assembly([0] * 4, [[0, 0.6, 0], [0, -0.6, 0], [0.6, 0, 0], [-0.6, 0, 0]], np.zeros((4, 3)),
                    [[0.7, 0.1, 0.1], [0.7, 0.1, 0.1], [0.1, 0.5, 0.1], [0.1, 0.5, 0.1]])
    p, n = cloud(bars, 1024)
    assert rings.sectors(*framed(p, n)) is not None  # it is a ring ...
    assert len(volume_split(p, normals=n)) == 4  # ... but its bars take less volume than sectors would


def test_the_sectors_fit_the_ring_and_leave_its_hole_open():
    p, n = surface(torus(), 2048)
    parts = fit_cluster(p, n)
    assert len(parts) == 8
    assert score(parts, p) < 0.5 * score(fit_cluster(p, n, depth=0), p)  # the disc it was
    assert signed_distance(parts, np.zeros((1, 3))).min() > 0.2  # the hole's middle is outside


def test_a_mirrored_ring_is_completed_exactly_symmetric():
    p, n = surface(torus(), 2048)
    plane = Mirror(np.array([1.0, 0.0, 0.0]), 0.0)
    done, _ = complete(Assembly(), p, n, mirror=plane)
    assert 6 <= len(done) <= 16
    assert asymmetry(done, plane) < 1e-6
    assert signed_distance(done, np.zeros((1, 3))).min() > 0.2
