"""core.primitives against Blender's own mathutils and objects.

Run: .venv/bin/python -m pytest -q blender_tests/test_euler_blender.py
"""
import numpy as np
import pytest

from primitive_anything_addon.core.primitives import compose_matrix, decompose_matrix, euler_to_matrix

ATOL = 2e-6  # mathutils computes in float32


@pytest.fixture(scope="module")
def mathutils(bpy):
    import mathutils as module  # only importable once bpy is loaded

    return module


def random_cases(n=200, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-5, 5, (n, 3)), rng.uniform(-2 * np.pi, 2 * np.pi, (n, 3)), rng.uniform(0.01, 3, (n, 3))


def test_euler_matches_mathutils(mathutils):
    _, rotations, _ = random_cases()
    for r in rotations:
        blender = np.array(mathutils.Euler(r.tolist(), "XYZ").to_matrix())
        np.testing.assert_allclose(euler_to_matrix(r), blender, atol=ATOL)


def test_compose_matches_loc_rot_scale(mathutils):
    for t, r, s in zip(*random_cases(seed=1)):
        blender = mathutils.Matrix.LocRotScale(
            mathutils.Vector(t.tolist()), mathutils.Euler(r.tolist(), "XYZ"), mathutils.Vector(s.tolist())
        )
        np.testing.assert_allclose(compose_matrix(t, r, s), np.array(blender), atol=ATOL * 20)


def test_decompose_matches_blender(mathutils):
    for t, r, s in zip(*random_cases(seed=2)):
        M = compose_matrix(t, r, s)
        loc, quat, scale = mathutils.Matrix(M.tolist()).decompose()
        t2, r2, s2 = decompose_matrix(M)
        np.testing.assert_allclose(t2, np.array(loc), atol=ATOL * 10)
        np.testing.assert_allclose(s2, np.array(scale), atol=ATOL * 10)
        np.testing.assert_allclose(euler_to_matrix(r2), np.array(quat.to_matrix()), atol=ATOL * 10)


def test_object_matrix_world_uses_the_same_convention(bpy, empty_scene):
    # An object with rotation_mode 'XYZ' (Blender's default) gets exactly compose_matrix().
    obj = bpy.data.objects.new("probe", None)
    empty_scene.collection.objects.link(obj)
    for t, r, s in zip(*random_cases(n=20, seed=3)):
        obj.rotation_mode = "XYZ"
        obj.location, obj.rotation_euler, obj.scale = t.tolist(), r.tolist(), s.tolist()
        bpy.context.view_layer.update()
        np.testing.assert_allclose(np.array(obj.matrix_world), compose_matrix(t, r, s), atol=ATOL * 20)


@pytest.mark.parametrize(
    "operator,kwargs",
    [
        ("primitive_cube_add", {"size": 2.0}),
        ("primitive_cylinder_add", {"radius": 1.0, "depth": 2.0}),
        ("primitive_uv_sphere_add", {"radius": 1.0}),
    ],
)
def test_blender_primitives_fill_the_canonical_cube(bpy, empty_scene, operator, kwargs):
    # The canonical shapes are Blender's defaults, so object scale == half-extents.
    getattr(bpy.ops.mesh, operator)(**kwargs)
    verts = np.array([v.co[:] for v in bpy.context.object.data.vertices])
    np.testing.assert_allclose(verts.min(0), -1.0, atol=1e-6)
    np.testing.assert_allclose(verts.max(0), 1.0, atol=1e-6)
    if operator == "primitive_cylinder_add":  # the axis is z: only the caps reach |z| = 1
        caps = np.abs(np.abs(verts[:, 2]) - 1.0) < 1e-6
        np.testing.assert_allclose(np.hypot(verts[:, 0], verts[:, 1]), 1.0, atol=1e-6)
        assert caps.all()
