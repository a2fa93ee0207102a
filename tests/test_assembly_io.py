"""The JSON assembly format and mesh export of core.assembly_io.

Run: .venv/bin/python -m pytest -q tests/test_assembly_io.py
"""
import copy
import json

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from primitive_anything_addon.core.assembly_io import (
    FORMAT,
    KIND_COLORS,
    Z_UP_TO_Y_UP,
    AssemblyFormatError,
    assembly_to_trimesh,
    export_mesh,
    from_dict,
    read_json,
    to_dict,
    write_json,
)
from primitive_anything_addon.core.primitives import CUBOID, CYLINDER, ELLIPSOID, KINDS, Assembly, euler_to_matrix


def chair():
    n = 4
    return Assembly(
        [CUBOID, CYLINDER, ELLIPSOID, CUBOID],
        [[0, 0, 0.35], [-0.3, -0.3, 0.15], [0.3, 0.3, 0.15], [12.5, -3.0, 100.0]],  # user coordinates
        Rotation.random(n, random_state=0).as_euler("xyz"),
        [[0.4, 0.4, 0.05], [0.05, 0.05, 0.15], [0.05, 0.07, 0.15], [20.0, 3.0, 0.5]],
    )


def valid_dict():
    return to_dict(chair(), {"source": "chair.obj"})


def assert_same(a, b):
    np.testing.assert_array_equal(a.kinds, b.kinds)
    for name in ("translation", "rotation", "scale"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


# ---- Round trips ------------------------------------------------------------------------


def test_json_round_trip_is_exact(tmp_path):
    a = chair()
    path = tmp_path / "chair.json"
    write_json(path, a, {"source": "chair.obj", "seed": 3})
    b, meta = read_json(path)
    assert_same(a, b)
    assert meta == {"source": "chair.obj", "seed": 3}


def test_file_layout(tmp_path):
    path = tmp_path / "a.json"
    write_json(path, chair())
    data = json.loads(path.read_text())
    assert data["format"] == FORMAT and data["version"] == 1 and data["rotation_mode"] == "XYZ"
    assert data["metadata"] == {}
    first = data["primitives"][0]
    assert set(first) == {"kind", "translation", "rotation", "scale", "matrix"}
    assert first["kind"] == "cuboid"
    M = np.array(first["matrix"])
    R = euler_to_matrix(first["rotation"])
    np.testing.assert_allclose(M[:3, :3], R * np.array(first["scale"]))  # row-major, R @ diag(s)
    np.testing.assert_allclose(M[:3, 3], first["translation"])
    np.testing.assert_allclose(M[3], [0, 0, 0, 1])


def test_empty_assembly_round_trips():
    a, meta = from_dict(to_dict(Assembly()))
    assert len(a) == 0 and meta == {}


def test_metadata_is_optional_when_reading():
    d = valid_dict()
    del d["metadata"]
    assert from_dict(d)[1] == {}


def test_integers_are_accepted_as_numbers():
    d = to_dict(Assembly([0], [[1, 2, 3]], [[0, 0, 0]], [[1, 1, 1]]))
    p = d["primitives"][0]
    p["translation"], p["scale"] = [1, 2, 3], [1, 1, 1]
    p["matrix"] = [[1, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]]
    a, _ = from_dict(d)
    np.testing.assert_array_equal(a.translation, [[1.0, 2.0, 3.0]])


# ---- Rejections -------------------------------------------------------------------------


def edited(change):
    d = copy.deepcopy(valid_dict())
    change(d)
    return d


def set_in(key, value, index=1):
    def change(d):
        d["primitives"][index][key] = value

    return change


BAD = {
    "not an object": (lambda d: d.clear() or d.update({"x": 1}), "'format'"),
    "wrong format": (lambda d: d.update(format="something.else"), "not a primitive assembly"),
    "wrong version": (lambda d: d.update(version=2), "unsupported version 2"),
    "bool version": (lambda d: d.update(version=True), "unsupported version True"),
    "wrong rotation mode": (lambda d: d.update(rotation_mode="ZYX"), "'rotation_mode'"),
    "no primitives": (lambda d: d.pop("primitives"), "missing key 'primitives'"),
    "primitives not a list": (lambda d: d.update(primitives={}), "must be a list"),
    "metadata not an object": (lambda d: d.update(metadata=[1]), "'metadata' must be a JSON object"),
    "primitive not an object": (lambda d: d["primitives"].append(3), "primitive 4: expected an object"),
    "missing matrix": (lambda d: d["primitives"][1].pop("matrix"), "primitive 1: missing key 'matrix'"),
    "missing kind": (lambda d: d["primitives"][0].pop("kind"), "primitive 0: missing key 'kind'"),
    "unknown kind": (set_in("kind", "cone"), "unknown kind 'cone'"),
    "kind as index": (set_in("kind", 1), "unknown kind 1"),
    "short translation": (set_in("translation", [0, 1]), "'translation' must be a list of 3 numbers"),
    "string in rotation": (set_in("rotation", [0, "1", 0]), "'rotation' must be a list of 3 numbers"),
    "bool in scale": (set_in("scale", [True, 1, 1]), "'scale' must be a list of 3 numbers"),
    "NaN translation": (set_in("translation", [0.0, float("nan"), 0.0]), "NaN or infinity"),
    "infinite rotation": (set_in("rotation", [0.0, float("inf"), 0.0]), "NaN or infinity"),
    "zero scale": (set_in("scale", [0.1, 0.0, 0.1]), "'scale' must be positive"),
    "negative scale": (set_in("scale", [0.1, -0.2, 0.1]), "'scale' must be positive"),
    "matrix of 3 rows": (set_in("matrix", [[1, 0, 0, 0]] * 3), "4 rows of 4 numbers"),
    "matrix row of 3": (set_in("matrix", [[1, 0, 0]] * 4), "'matrix' row 0 must be a list of 4"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_malformed_dicts_are_rejected(name):
    change, message = BAD[name]
    with pytest.raises(AssemblyFormatError, match=message) as info:
        from_dict(edited(change))
    assert "\n" not in str(info.value)
    assert isinstance(info.value, ValueError)


def test_matrix_disagreeing_with_parameters_is_rejected():
    def transpose(d):  # the classic row/column-major mix-up
        m = d["primitives"][0]["matrix"]
        d["primitives"][0]["matrix"] = [list(r) for r in zip(*m)]

    with pytest.raises(AssemblyFormatError, match="primitive 0: 'matrix' disagrees"):
        from_dict(edited(transpose))

    def intrinsic(d):  # the release's R = Rx @ Ry @ Rz instead of Blender's
        p = d["primitives"][2]
        R = Rotation.from_euler("XYZ", p["rotation"]).as_matrix() * np.array(p["scale"])
        p["matrix"] = np.r_[np.c_[R, p["translation"]], [[0, 0, 0, 1]]].tolist()

    with pytest.raises(AssemblyFormatError, match="primitive 2: 'matrix' disagrees"):
        from_dict(edited(intrinsic))


def test_matrix_rounding_is_tolerated():
    def round_matrix(d):
        p = d["primitives"][0]
        p["matrix"] = np.round(np.array(p["matrix"]), 8).tolist()

    from_dict(edited(round_matrix))


def test_read_json_errors_name_the_file(tmp_path):
    broken = tmp_path / "broken.json"
    broken.write_text('{"format": ')
    with pytest.raises(AssemblyFormatError, match="broken.json: not valid JSON"):
        read_json(broken)
    nan = tmp_path / "nan.json"
    d = valid_dict()
    d["primitives"][0]["translation"][0] = float("nan")
    nan.write_text(json.dumps(d))  # Python writes NaN unless told not to
    with pytest.raises(AssemblyFormatError, match=r"nan.json: primitive 0: 'translation' contains NaN"):
        read_json(nan)
    binary = tmp_path / "binary.json"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(AssemblyFormatError, match="not a UTF-8"):
        read_json(binary)


def test_writing_an_invalid_assembly_fails_early(tmp_path):
    bad = chair()
    bad.scale[1, 0] = 0.0
    with pytest.raises(AssemblyFormatError, match="primitive 1: 'scale' must be positive"):
        write_json(tmp_path / "bad.json", bad)
    assert not (tmp_path / "bad.json").exists()
    bad = chair()
    bad.translation[0, 0] = np.nan
    with pytest.raises(AssemblyFormatError, match="NaN"):
        to_dict(bad)


# ---- Meshes -----------------------------------------------------------------------------


def test_trimesh_has_one_closed_shell_per_primitive():
    a = chair()
    mesh = assembly_to_trimesh(a, sections=16)
    parts = mesh.split(only_watertight=False)
    assert len(parts) == len(a) and all(part.is_watertight for part in parts)
    assert mesh.visual.kind == "vertex"


def test_trimesh_shapes_sit_where_the_primitives_are():
    a = Assembly(
        [CUBOID, CYLINDER, ELLIPSOID],
        [[0, 0, 0], [3, 0, 0], [6, 0, 0]],
        Rotation.random(3, random_state=1).as_euler("xyz"),
        [[0.5, 0.2, 0.1], [0.3, 0.2, 0.4], [0.3, 0.2, 0.4]],
    )
    parts = assembly_to_trimesh(a, sections=64).split(only_watertight=True)
    parts = sorted(parts, key=lambda m: m.centroid[0])
    volumes = [p.volume for p in parts]
    exact = [8 * 0.01, np.pi * 0.06 * 0.8, 4 / 3 * np.pi * 0.024]
    np.testing.assert_allclose(volumes, exact, rtol=0.02)  # positive: outward-facing
    np.testing.assert_allclose([p.centroid for p in parts], a.translation, atol=1e-6)
    inside = a.contains(np.concatenate([p.vertices for p in parts]), margin=1e-9)
    assert inside.any(1).all()  # every vertex lies on (inside-or-on) a primitive


def test_vertex_colours_by_kind():
    a = Assembly([CYLINDER], [[0, 0, 0]], [[0, 0, 0]], [[1, 1, 1]])
    colours = assembly_to_trimesh(a).visual.vertex_colors
    np.testing.assert_array_equal(np.unique(colours, axis=0), [KIND_COLORS["cylinder"]])


def test_empty_assembly_gives_an_empty_mesh():
    assert len(assembly_to_trimesh(Assembly()).faces) == 0


@pytest.mark.parametrize("suffix", [".glb", ".obj", ".ply"])
def test_export_and_reload(tmp_path, suffix):
    a = chair()
    path = tmp_path / f"chair{suffix}"
    export_mesh(path, a, sections=16)
    loaded = trimesh.load(path, force="mesh", process=False)
    expected = assembly_to_trimesh(a, sections=16)
    assert len(loaded.faces) == len(expected.faces)
    np.testing.assert_allclose(loaded.bounds, expected.bounds, atol=1e-4)


def test_export_y_up_for_gltf(tmp_path):
    a = Assembly([CUBOID], [[0, 0, 5]], [[0, 0, 0]], [[1, 2, 3]])  # tall along z, deep along y
    path = tmp_path / "up.glb"
    export_mesh(path, a, up="Y")
    loaded = trimesh.load(path, force="mesh", process=False)
    np.testing.assert_allclose(loaded.bounds, [[-1, 2, -2], [1, 8, 2]], atol=1e-5)  # (x, z, -y)
    export_mesh(path, a)  # default: coordinates untouched
    np.testing.assert_allclose(trimesh.load(path, force="mesh").bounds, [[-1, -2, 2], [1, 2, 8]], atol=1e-5)


def test_glb_has_a_node_per_primitive_sharing_a_mesh_per_kind(tmp_path):
    a = chair()
    path = tmp_path / "chair.glb"
    export_mesh(path, a, up="Y")
    scene = trimesh.load(path, process=False)
    nodes = sorted(scene.graph.nodes_geometry)
    kinds = [KINDS[k] for k in a.kinds]
    assert nodes == [f"chair_{i:02d}_{k}" for i, k in enumerate(kinds)]
    assert sorted(scene.geometry) == sorted(set(kinds))
    for node, M in zip(nodes, a.matrices()):
        placed, _ = scene.graph[node]
        np.testing.assert_allclose(placed, Z_UP_TO_Y_UP @ M @ Z_UP_TO_Y_UP.T, atol=1e-6)
    raw = path.read_bytes()
    nodes = json.loads(raw[20 : 20 + int.from_bytes(raw[12:16], "little")])["nodes"]
    assert [n["extras"] for n in nodes] == [{"primitive_anything_kind": k, "primitive_anything_index": i}
                                            for i, k in enumerate(kinds)]
    many = Assembly(np.full(60, ELLIPSOID), np.arange(180).reshape(60, 3) * 0.1, np.zeros((60, 3)), np.full((60, 3), 0.05))
    export_mesh(tmp_path / "many.glb", many)
    export_mesh(tmp_path / "merged.ply", many)
    assert (tmp_path / "many.glb").stat().st_size < 60_000  # 60 spheres: one sphere mesh and 60 nodes
    assert (tmp_path / "merged.ply").stat().st_size > 20 * (tmp_path / "many.glb").stat().st_size


def test_export_rejects_bad_requests(tmp_path):
    with pytest.raises(ValueError, match="'.stl'"):
        export_mesh(tmp_path / "a.stl", chair())
    with pytest.raises(ValueError, match="up must be"):
        export_mesh(tmp_path / "a.glb", chair(), up="X")
    with pytest.raises(ValueError, match="empty"):
        export_mesh(tmp_path / "a.glb", Assembly())
