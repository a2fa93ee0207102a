"""Surface samplers of core.sampling: area weighting, normals, union outer surface, seeds.

Run: .venv/bin/python -m pytest -q tests/test_sampling.py
"""
import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from primitive_anything_addon.core.primitives import CUBOID, CYLINDER, ELLIPSOID, Assembly, exact_bounds
from primitive_anything_addon.core.sampling import (
    CONTACT_EPS,
    covered,
    farthest_point_order,
    primitive_areas,
    sample_mesh_surface,
    sample_primitives,
    sample_union_surface,
)


def sigma_tolerance(p, n, k=5.0):
    """k standard deviations of a binomial fraction p estimated from n samples."""
    return k * np.sqrt(p * (1 - p) / n)


def single(kind, scale, rotation=(0.0, 0.0, 0.0), translation=(0.0, 0.0, 0.0)):
    return Assembly([kind], [translation], [rotation], [scale])


def seat_on_leg():
    """A 0.8 x 0.8 x 0.1 seat resting exactly on a cylindrical leg (radius 0.05, top z = 0.3)."""
    return Assembly(
        [CUBOID, CYLINDER],
        [[0.0, 0.0, 0.35], [0.0, 0.0, 0.15]],
        np.zeros((2, 3)),
        [[0.4, 0.4, 0.05], [0.05, 0.05, 0.15]],
    )


# ---- Triangle meshes --------------------------------------------------------------------


def test_mesh_box_counts_follow_face_area():
    box = trimesh.creation.box(extents=(2.0, 1.0, 1.0))
    n = 20_000
    p, nrm = sample_mesh_surface(box.vertices, box.faces, n, seed=0)
    axis = np.abs(nrm).argmax(1)
    frac = np.bincount(axis, minlength=3) / n
    want = np.array([2.0, 4.0, 4.0]) / 10.0  # x faces 1 x 1, y and z faces 2 x 1
    np.testing.assert_allclose(frac, want, atol=sigma_tolerance(0.4, n))


def test_mesh_triangle_counts_follow_area():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 0, 0], [8, 0, 0], [5, 1, 0]], dtype=float)
    f = np.array([[0, 1, 2], [3, 4, 5]])  # areas 0.5 and 1.5
    n = 20_000
    p, _ = sample_mesh_surface(v, f, n, seed=1)
    assert abs((p[:, 0] >= 5).mean() - 0.75) < sigma_tolerance(0.75, n)


def test_mesh_points_on_surface_and_normals_outward():
    box = trimesh.creation.box(extents=(2.0, 1.0, 0.5))
    p, nrm = sample_mesh_surface(box.vertices, box.faces, 5000, seed=2)
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0)
    half = np.array([1.0, 0.5, 0.25])
    assert np.all(np.abs(p) <= half + 1e-12)
    on_face = np.abs(np.abs(p) - half).min(1)
    assert on_face.max() < 1e-12
    axis = np.abs(nrm).argmax(1)
    np.testing.assert_array_equal(np.sign(nrm[np.arange(5000), axis]), np.sign(p[np.arange(5000), axis]))


def test_mesh_sampling_rejects_empty_and_flat():
    with pytest.raises(ValueError, match="no faces"):
        sample_mesh_surface(np.zeros((3, 3)), np.zeros((0, 3), dtype=int), 10)
    with pytest.raises(ValueError, match="no surface area"):
        sample_mesh_surface(np.zeros((3, 3)), [[0, 1, 2]], 10)


# ---- Primitives -------------------------------------------------------------------------


def test_primitive_areas_against_closed_forms_and_meshes():
    a = Assembly(
        [CUBOID, CYLINDER, ELLIPSOID, CYLINDER, ELLIPSOID],
        np.zeros((5, 3)),
        np.zeros((5, 3)),
        [[1.0, 0.5, 0.25], [0.5, 0.5, 1.0], [0.7, 0.7, 0.7], [1.0, 0.2, 0.5], [1.0, 0.5, 0.25]],
    )
    area = primitive_areas(a)
    assert np.isclose(area[0], 8 * (0.5 + 0.125 + 0.25))
    assert np.isclose(area[1], 2 * np.pi * 0.5 * 2 + 2 * np.pi * 0.25)
    assert np.isclose(area[2], 4 * np.pi * 0.49)
    cylinder = trimesh.creation.cylinder(radius=1.0, height=2.0, sections=512)
    cylinder.apply_scale([1.0, 0.2, 0.5])
    assert abs(area[3] / cylinder.area - 1) < 1e-3
    ellipsoid = trimesh.creation.icosphere(subdivisions=5)
    ellipsoid.apply_scale([1.0, 0.5, 0.25])
    assert abs(area[4] / ellipsoid.area - 1) < 5e-3  # Thomsen's formula is within ~1%


def test_cuboid_faces_get_area_proportional_counts():
    n = 20_000
    p, nrm, owner = sample_primitives(single(CUBOID, [1.0, 0.5, 0.5]), n, seed=3)  # a 2 x 1 x 1 box
    frac = np.bincount(np.abs(nrm).argmax(1), minlength=3) / n
    np.testing.assert_allclose(frac, [0.2, 0.4, 0.4], atol=sigma_tolerance(0.4, n))
    np.testing.assert_array_equal(owner, 0)


def test_primitives_get_area_proportional_counts():
    a = Assembly([CUBOID, CUBOID, ELLIPSOID], [[0, 0, 0], [5, 0, 0], [-5, 0, 0]], np.zeros((3, 3)),
                 [[1, 1, 1], [0.5, 0.5, 0.5], [0.5, 0.5, 0.5]])
    n = 20_000
    _, _, owner = sample_primitives(a, n, seed=4)
    area = np.array([24.0, 6.0, np.pi])
    np.testing.assert_allclose(np.bincount(owner) / n, area / area.sum(), atol=sigma_tolerance(0.25, n))


def kind_assembly(kind, n=300, seed=5):
    rng = np.random.default_rng(seed)
    return Assembly(np.full(n, kind), rng.uniform(-1, 1, (n, 3)), Rotation.random(n, random_state=seed).as_euler("xyz"),
                    rng.uniform(0.05, 1.0, (n, 3)))


def expected_normals(kind, q, s, R):
    """Outward normals from the implicit surface's gradient, (m, 3) canonical q -> world."""
    if kind == CUBOID:
        axis = np.abs(q).argmax(1)
        g = np.zeros_like(q)
        g[np.arange(len(q)), axis] = np.sign(q[np.arange(len(q)), axis])
    elif kind == CYLINDER:
        cap = np.abs(np.abs(q[:, 2]) - 1) < 1e-12
        g = np.where(cap[:, None], np.c_[0 * q[:, :2], np.sign(q[:, 2])], np.c_[q[:, :2], 0 * q[:, 2]])
    else:
        g = q
    n = np.einsum("mij,mj->mi", R, g / s)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


@pytest.mark.parametrize("kind", [CUBOID, CYLINDER, ELLIPSOID])
def test_primitive_samples_on_surface_with_unit_outward_normals(kind):
    a = kind_assembly(kind)
    p, nrm, owner = sample_primitives(a, 20_000, seed=6)
    q = a.to_local(p)[np.arange(len(p)), owner]  # own canonical frame
    if kind == CUBOID:
        level = np.abs(q).max(1)
    elif kind == CYLINDER:
        level = np.maximum(np.hypot(q[:, 0], q[:, 1]), np.abs(q[:, 2]))
    else:
        level = np.linalg.norm(q, axis=1)
    np.testing.assert_allclose(level, 1.0, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0)
    s, R = a.scale[owner], a.rotations()[owner]
    np.testing.assert_allclose(nrm, expected_normals(kind, q, s, R), atol=1e-9)
    assert np.all(np.einsum("mi,mi->m", nrm, p - a.translation[owner]) > 0)  # convex: outward


@pytest.mark.parametrize(
    "kind,scale",
    [
        (ELLIPSOID, [1.0, 0.5, 0.25]),
        (ELLIPSOID, [1.0, 1.0, 0.05]),  # a disc: most area on the two flat sides
        (CYLINDER, [1.0, 0.25, 0.5]),
        (CYLINDER, [1.0, 0.05, 0.5]),  # a thin elliptical blade
    ],
)
def test_curved_primitives_are_sampled_uniformly_by_area(kind, scale):
    # Reference: a fine triangle mesh of the same shape, sampled by area.
    if kind == ELLIPSOID:
        mesh = trimesh.creation.icosphere(subdivisions=6)
    else:
        mesh = trimesh.creation.cylinder(radius=1.0, height=2.0, sections=1024)
    mesh.apply_scale(scale)
    n = 200_000
    ref, _ = sample_mesh_surface(mesh.vertices, mesh.faces, n, seed=7)
    got, _, _ = sample_primitives(single(kind, scale), n, seed=8)
    for axis in range(3):
        h_ref = np.histogram(ref[:, axis] / scale[axis], bins=8, range=(-1, 1))[0] / n
        h_got = np.histogram(got[:, axis] / scale[axis], bins=8, range=(-1, 1))[0] / n
        np.testing.assert_allclose(h_got, h_ref, atol=0.005, err_msg=f"axis {axis}")


def test_empty_assembly_raises():
    with pytest.raises(ValueError, match="empty"):
        sample_primitives(Assembly(), 10)


# ---- Outer surface of a union -----------------------------------------------------------


def test_union_drops_coplanar_contact():
    a = seat_on_leg()
    p, nrm, owner = sample_union_surface(a, 20_000, seed=9)
    radial = np.hypot(p[:, 0], p[:, 1])
    on_contact_plane = np.abs(p[:, 2] - 0.3) < 1e-9
    assert not np.any(on_contact_plane & (radial < 0.05 * (1 - 1e-6)))  # nothing on the disc
    assert not np.any((owner == 1) & (p[:, 2] > 0.3 - 1e-9) & (radial < 0.05 - 1e-9))  # no leg cap
    seat_bottom = on_contact_plane & (owner == 0)
    assert seat_bottom.sum() > 1000  # the rest of the seat's underside is outer surface
    assert np.any((owner == 1) & (p[:, 2] < 1e-9))  # the leg's foot is outer surface


def test_union_without_contact_keeps_everything():
    a = seat_on_leg()
    a.translation[0, 2] += 0.01  # lift the seat: the leg's top cap is visible again
    p, _, owner = sample_union_surface(a, 40_000, seed=10)
    radial = np.hypot(p[:, 0], p[:, 1])
    assert np.any((owner == 1) & (np.abs(p[:, 2] - 0.3) < 1e-9) & (radial < 0.04))


def test_buried_primitive_gets_no_samples():
    a = Assembly([CUBOID, ELLIPSOID, CYLINDER], np.zeros((3, 3)), [[0, 0, 0], [0.3, 0.2, 0.1], [0.5, 0, 0]],
                 [[1, 1, 1], [0.3, 0.4, 0.5], [0.2, 0.2, 0.6]])
    p, nrm, owner = sample_union_surface(a, 10_000, seed=11)
    np.testing.assert_array_equal(owner, 0)
    assert len(p) == 10_000
    np.testing.assert_allclose(np.abs(p).max(1), 1.0, atol=1e-9)


def test_union_samples_lie_outside_the_other_primitives():
    a = kind_assembly(CUBOID, n=12, seed=12)
    a.kinds[:] = np.arange(12) % 3
    p, nrm, owner = sample_union_surface(a, 5000, seed=13)
    # Shrunk by 10% (>= 5e-3 here, beyond the 2e-3 contact nudge) no other primitive holds them.
    inside = a.contains(p, margin=-0.1)
    inside[np.arange(len(p)), owner] = False
    assert not inside.any()
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0)


def test_broad_phase_covered_matches_every_pair_test():
    """covered() skips pairs whose bounds cannot meet; the answer equals testing every pair."""
    rng = np.random.default_rng(0)
    cases = [seat_on_leg()]
    for n in (1, 7, 30):
        cases.append(Assembly(rng.integers(0, 3, n), rng.uniform(-0.5, 0.5, (n, 3)), rng.uniform(-1, 1, (n, 3)), rng.uniform(0.05, 0.3, (n, 3))))
    for a in cases:
        for seed in (0, 1):
            p, nrm, owner = sample_primitives(a, 700, seed=seed)
            inside = a.contains(p + CONTACT_EPS * nrm)  # (m, n), every pair
            inside[np.arange(len(p)), owner] = False
            cache = {}
            assert np.array_equal(covered(a, p, nrm, owner, cache=cache), inside.any(1))
            assert np.array_equal(covered(a, p, nrm, owner, cache=cache), inside.any(1))  # cache reused


def test_exact_bounds_are_tight():
    a = kind_assembly(CUBOID, n=12, seed=3)
    a.kinds[:] = np.arange(12) % 3
    lo, hi = exact_bounds(a)
    p, _, owner = sample_primitives(a, 40_000, seed=4)
    assert (p >= lo[owner] - 1e-12).all() and (p <= hi[owner] + 1e-12).all()
    for i in range(len(a)):  # samples come near each side of the box (box corners are rarely hit)
        mine = p[owner == i]
        np.testing.assert_allclose(mine.min(0), lo[i], atol=0.1 * a.scale[i].max())
        np.testing.assert_allclose(mine.max(0), hi[i], atol=0.1 * a.scale[i].max())


def test_coincident_faces_stay_outer_surface():
    # Two identical boxes: their shared faces are outer surface, nothing is in contact.
    a = Assembly([CUBOID, CUBOID], np.zeros((2, 3)), np.zeros((2, 3)), np.ones((2, 3)))
    p, _, _ = sample_union_surface(a, 1000, seed=14)
    np.testing.assert_allclose(np.abs(p).max(1), 1.0, atol=1e-12)


# ---- Seeds and ordering -----------------------------------------------------------------


def test_same_seed_same_samples():
    a = seat_on_leg()
    box = trimesh.creation.box()
    for sampler in (
        lambda s: sample_primitives(a, 500, seed=s),
        lambda s: sample_union_surface(a, 500, seed=s),
        lambda s: sample_mesh_surface(box.vertices, box.faces, 500, seed=s),
    ):
        first, again, other = sampler(7), sampler(7), sampler(8)
        for x, y in zip(first, again):
            np.testing.assert_array_equal(x, y)
        assert not np.array_equal(first[0], other[0])
        from_generator = sampler(np.random.default_rng(7))
        np.testing.assert_array_equal(from_generator[0], first[0])


def test_farthest_point_order():
    rng = np.random.default_rng(15)
    clusters = np.concatenate([rng.normal(0, 0.01, (50, 3)), rng.normal(5, 0.01, (50, 3))])
    order = farthest_point_order(clusters, 2, seed=0)
    assert sorted(order.tolist()) == list(range(100))  # a permutation
    assert (order[0] < 50) != (order[1] < 50)  # one from each cluster
    np.testing.assert_array_equal(order, farthest_point_order(clusters, 2, seed=0))
    assert len(farthest_point_order(clusters[:5], 10, seed=0)) == 5


def test_farthest_points_spread_better_than_random():
    p = np.random.default_rng(16).uniform(-1, 1, (2000, 3))
    k = 64
    fps = p[farthest_point_order(p, k, seed=0)[:k]]
    rand = p[:k]

    def min_gap(x):
        d = np.linalg.norm(x[:, None] - x[None], axis=-1)
        return d[np.triu_indices(len(x), 1)].min()

    assert min_gap(fps) > 3 * min_gap(rand)
