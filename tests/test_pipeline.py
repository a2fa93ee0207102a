"""The shared pipeline: validation, frames, determinism, and clear errors for bad geometry."""
import numpy as np
import pytest

from primitive_anything_addon.core.engine import load_model
from primitive_anything_addon.core.pipeline import InputError, Settings, abstract_mesh, check_mesh, input_samples

FAST = dict(refine=False, symmetry=False, snap=False)


def box_mesh(lo=(0, 0, 0), hi=(1, 2, 3)):
    import trimesh

    m = trimesh.creation.box(bounds=[lo, hi])
    return np.asarray(m.vertices), np.asarray(m.faces)


@pytest.fixture(scope="module")
def model(tiny_weights):
    return load_model(str(tiny_weights))


def test_result_is_in_input_coordinates(model):
    v, f = box_mesh((100, 200, 300), (110, 220, 330))
    r = abstract_mesh(v, f, Settings(n_points=1024, **FAST), model)
    # the normalized result mapped through the frame's inverse is the user-space result
    back = r.normalized.transformed(np.linalg.inv(r.matrix))
    np.testing.assert_allclose(back.matrices(), r.assembly.matrices(), atol=1e-9)
    assert np.all(np.abs(r.assembly.translation - [105, 210, 315]) < 40)
    assert 1 <= len(r.assembly) <= 16


@pytest.mark.parametrize("outer_only", [True, False])
def test_a_mesh_inside_out_is_sampled_with_outward_normals(outer_only):
    v, f = box_mesh((0, 0, 0), (1, 2, 3))
    for faces in (f, f[:, ::-1]):  # as made, and every face wound the other way
        points, normals, _ = input_samples(v, faces, Settings(n_points=1024, outer_only=outer_only))
        assert ((points - points.mean(0)) * normals).sum(1).min() > 0


def test_same_seed_same_answer(model):
    v, f = box_mesh()
    s = Settings(n_points=1024, seed=3, temperature=1.0, **FAST)
    a = abstract_mesh(v, f, s, model).assembly
    b = abstract_mesh(v, f, s, model).assembly
    np.testing.assert_array_equal(a.matrices(), b.matrices())


def test_full_postprocessing_runs(model):
    v, f = box_mesh()
    r = abstract_mesh(v, f, Settings(n_points=1024), model)
    assert len(r.assembly) >= 1 and np.all(np.isfinite(r.assembly.matrices()))
    assert set(r.timings) >= {"sampling", "model", "refine"}


@pytest.mark.parametrize(
    "vertices, faces, message",
    [
        (np.zeros((0, 3)), np.zeros((0, 3), int), "no vertices"),
        (np.eye(3), np.zeros((0, 3), int), "no faces"),
        (np.array([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]]), [[0, 1, 2]], "NaN"),
        (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), [[0, 1, 2]], "flat"),
        (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]), [[0, 1, 2], [1, 3, 2]], "flat"),
        (np.array([[0, 0, 0], [1e30, 0, 0], [0, 1e30, 0], [0, 0, 1e30]]), [[0, 1, 2], [0, 1, 3]], "too large"),
        (np.eye(3), [[0, 1, 5]], "do not exist"),
    ],
)
def test_bad_geometry_gets_a_clear_error(vertices, faces, message):
    with pytest.raises(InputError, match=message):
        check_mesh(vertices, faces)


def test_a_speck_far_from_the_origin_is_an_input_error(model):
    """It passed check_mesh and then failed in normalize with a bare ValueError (the add-on
    reported that as 'Primitive Anything failed')."""
    v, f = box_mesh((1e6, 1e6, 1e6), (1e6 + 1e-7, 1e6 + 2e-7, 1e6 + 3e-7))
    with pytest.raises(InputError, match="zero size at this distance from the origin"):
        abstract_mesh(v, f, Settings(**FAST), model)


def test_bad_settings_are_rejected(model):
    v, f = box_mesh()
    with pytest.raises(InputError, match="quality"):
        abstract_mesh(v, f, Settings(quality="nope"), model)
    with pytest.raises(InputError, match="seed must be a whole number >= 0"):  # was numpy's "expected non-negative integer"
        abstract_mesh(v, f, Settings(seed=-1), model)


def test_refine_strength_is_range_checked(model):
    v, f = box_mesh()
    with pytest.raises(InputError, match="refine_strength"):
        abstract_mesh(v, f, Settings(refine_strength=2.0), model)


def test_reexported_weights_are_reloaded(tmp_path):
    import os
    import shutil
    import time

    from tests.conftest import _export_tiny_model

    _export_tiny_model(tmp_path)
    first = load_model(str(tmp_path))
    assert load_model(str(tmp_path)) is first
    time.sleep(0.01)
    for name in ("model.json", "model.npz"):
        shutil.copy(tmp_path / name, tmp_path / (name + ".bak"))
        os.replace(tmp_path / (name + ".bak"), tmp_path / name)
        os.utime(tmp_path / name, (time.time() + 5, time.time() + 5))
    assert load_model(str(tmp_path)) is not first


def turned_about_z(v, degrees):
    from scipy.spatial.transform import Rotation

    return v @ Rotation.from_euler("z", degrees, degrees=True).as_matrix().T


def test_an_object_turned_about_the_vertical_is_read_square():
    # The same samples, the same frame: the model reads the turned box as it reads the square one.
    v, f = box_mesh((0, 0, 0), (1, 0.6, 0.4))
    s = Settings(n_points=1024)
    square, square_normals, M = input_samples(v, f, s)
    turned, turned_normals, T = input_samples(turned_about_z(v, 30.0), f, s)
    np.testing.assert_allclose(turned, square, atol=1e-9)
    np.testing.assert_allclose(turned_normals, square_normals, atol=1e-9)
    np.testing.assert_allclose(T[:3, :3], M[:3, :3] @ np.linalg.inv(turned_about_z(np.eye(3), 30.0).T), atol=1e-9)
    as_it_lies, _, _ = input_samples(turned_about_z(v, 30.0), f, Settings(n_points=1024, square=False))
    assert np.abs(as_it_lies - square).max() > 0.1


def test_a_turned_object_s_result_comes_back_turned(model):
    v, f = box_mesh((0, 0, 0), (1, 0.6, 0.4))
    s = Settings(n_points=1024, **FAST)
    square = abstract_mesh(v, f, s, model)
    turned = abstract_mesh(turned_about_z(v, 30.0), f, s, model)
    np.testing.assert_allclose(turned.normalized.matrices(), square.normalized.matrices(), atol=1e-6)
    R = np.eye(4)
    R[:3, :3] = turned_about_z(np.eye(3), 30.0).T
    np.testing.assert_allclose(turned.assembly.matrices(), R @ square.assembly.matrices(), atol=1e-6)
