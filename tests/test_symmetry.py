"""Mirror planes: found when there, absent when not; symmetrized assemblies are exact.

    .venv/bin/python -m pytest -q tests/test_symmetry.py
"""
import numpy as np
import pytest

from primitive_anything_addon.core.fit import score
from primitive_anything_addon.core.primitives import Assembly, euler_to_matrix
from primitive_anything_addon.core.sampling import sample_primitives
from primitive_anything_addon.core.symmetry import (Mirror, asymmetry, detect_mirror, reflect,
                                                    symmetrize)
from primitive_anything_addon.core.tokenizer import decode, encode

from shapes import cloud  # tests/shapes.py


def chair():
    legs = [[x, y, -0.4] for x in (0.3, -0.3) for y in (0.3, -0.3)]
    return Assembly([0, 0] + [1] * 4, [[0, 0, 0], [0, -0.35, 0.4]] + legs, np.zeros((6, 3)),
                    [[0.4, 0.4, 0.05], [0.4, 0.05, 0.35]] + [[0.04, 0.04, 0.35]] * 4)


def turned(a, angle):
    M = np.eye(4)
    M[:3, :3] = euler_to_matrix([0.0, 0.0, angle])
    return a.transformed(M)


def scattered(n, seed):
    rng = np.random.default_rng(seed)
    return Assembly(rng.choice(3, n), rng.uniform(-0.5, 0.5, (n, 3)), rng.uniform(-np.pi, np.pi, (n, 3)),
                    rng.uniform(0.05, 0.2, (n, 3)))


def noisy(a, seed, dt=0.02, dr=0.05, ds=0.08):
    rng = np.random.default_rng(seed)
    return Assembly(a.kinds, a.translation + rng.normal(0, dt, (len(a), 3)),
                    a.rotation + rng.normal(0, dr, (len(a), 3)), a.scale * np.exp(rng.normal(0, ds, (len(a), 3))))


def test_detects_the_frame_plane_of_a_chair():
    plane = detect_mirror(*cloud(chair()))
    assert plane is not None
    assert abs(plane.normal[0]) > 0.999 and abs(plane.offset) < 0.01


def test_detects_a_turned_plane():
    plane = detect_mirror(*cloud(turned(chair(), 0.5)))
    truth = euler_to_matrix([0.0, 0.0, 0.5])[:, 0]
    assert plane is not None and abs(plane.normal @ truth) > np.cos(np.radians(3.0))


def test_no_plane_for_asymmetric_shapes():
    assert detect_mirror(*cloud(scattered(10, 3))) is None
    post = Assembly([0, 0], [[0, 0, 0], [0.35, 0, 0.35]], np.zeros((2, 3)), [[0.6, 0.1, 0.1], [0.1, 0.1, 0.3]])
    plane = detect_mirror(*cloud(post))  # y = 0 is a plane of this one
    assert plane is not None and abs(plane.normal[1]) > 0.999
    post.rotation[1] = [0.0, 0.0, 0.4]  # ... but no longer with the post turned
    assert detect_mirror(*cloud(post)) is None
    post.rotation[1] = 0.0
    post.translation[1, 1] = 0.06  # ... or moved sideways
    assert detect_mirror(*cloud(post)) is None


PLANES = [Mirror(np.array([1.0, 0.0, 0.0]), 0.0), Mirror(np.array([0.0, 1.0, 0.0]), 0.05),
          Mirror(np.array([0.6, 0.8, 0.0]), -0.1), Mirror(np.array([2.0, -1.0, 2.0]) / 3.0, 0.07)]


@pytest.mark.parametrize("plane", PLANES, ids=["x", "y", "xy", "oblique"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_symmetrize_is_exact(plane, seed):
    """Random primitives (pairs, lone ones, ones across the plane) come out exactly mirrored."""
    a = decode(encode(scattered(9, seed)))
    out = symmetrize(a, plane)
    assert asymmetry(out, plane) < 1e-9
    # The check itself, spelled out: each reflected matrix is some primitive's matrix
    # up to a signed permutation (a symmetry of the canonical shape).
    F = plane.matrix()
    M = out.matrices()
    for i in range(len(out)):
        target = F @ M[i]
        found = False
        for j in np.flatnonzero(out.kinds == out.kinds[i]):
            G = np.linalg.inv(M[j]) @ target
            found |= bool(np.allclose(np.abs(G[:3, :3]).sum(0), 1.0, atol=1e-9)
                          and np.allclose(np.round(G), G, atol=1e-9) and np.allclose(G[:3, 3], 0, atol=1e-9))
        assert found, i


def test_symmetrize_exact_in_solids_too():
    plane = PLANES[3]
    out = symmetrize(scattered(7, 5), plane)
    p, _, _ = sample_primitives(out, 3000, 1)
    assert out.contains(plane.reflect(p), margin=1e-7).any(1).all()


def test_symmetrize_fixes_a_noisy_chair_and_keeps_its_fit():
    truth = chair()
    pts, _ = cloud(truth)
    plane = detect_mirror(pts)
    a = noisy(truth, 4)
    out = symmetrize(a, plane)
    assert len(out) == len(truth)
    assert asymmetry(a, plane) > 1e-2 and asymmetry(out, plane) < 1e-9
    assert score(out, pts) < score(a, pts)  # averaging mirror pairs cancels part of the noise


def test_symmetric_input_is_left_alone():
    truth = chair()
    plane = Mirror(np.array([1.0, 0.0, 0.0]), 0.0)
    out = symmetrize(truth, plane)
    assert len(out) == len(truth)
    p, _, _ = sample_primitives(truth, 2000, 2)
    q, _, _ = sample_primitives(out, 2000, 2)
    assert out.contains(p, margin=1e-7).any(1).all() and truth.contains(q, margin=1e-7).any(1).all()


def test_lone_part_gets_a_mirror_partner():
    a = Assembly([0], [[0.4, 0.0, 0.0]], [[0.0, 0.0, 0.2]], [[0.1, 0.05, 0.05]])
    plane = Mirror(np.array([1.0, 0.0, 0.0]), 0.0)
    out = symmetrize(a, plane)
    assert len(out) == 2 and asymmetry(out, plane) < 1e-9
    assert np.allclose(sorted(out.translation[:, 0]), [-0.4, 0.4])


def test_part_across_the_plane_is_centred_on_it():
    a = Assembly([0], [[0.02, 0.1, 0.0]], [[0.0, 0.0, 0.1]], [[0.3, 0.05, 0.05]])
    plane = Mirror(np.array([1.0, 0.0, 0.0]), 0.0)
    out = symmetrize(a, plane)
    assert len(out) == 1 and asymmetry(out, plane) < 1e-9
    assert abs(out.translation[0, 0]) < 1e-12
    assert len(reflect(out, plane)) == 1


def test_partners_and_enforce_restore_exact_pairs():
    from primitive_anything_addon.core.symmetry import enforce, mirror_partners

    plane = PLANES[2]
    a = symmetrize(scattered(8, 4), plane)
    partner = mirror_partners(a, plane)
    assert np.all(partner >= 0) and np.array_equal(partner[partner], np.arange(len(a)))
    moved = noisy(a, 1, dt=0.005, dr=0.01, ds=0.02)  # each primitive on its own, as a step does
    assert asymmetry(moved, plane) > 1e-3
    assert asymmetry(enforce(moved, plane, partner), plane) < 1e-9
