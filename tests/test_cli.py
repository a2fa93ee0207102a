"""The command line: outputs in the file's own coordinates, up-axis handling, folders,
and one-line errors with a non-zero exit for bad input."""
import importlib.util
import json
import os
import subprocess
import sys

import numpy as np
import pytest

trimesh = pytest.importorskip("trimesh")

from primitive_anything_addon import cli  # noqa: E402
from primitive_anything_addon.core.assembly_io import read_json  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_cli(args, weights):
    env = dict(os.environ, PRIMITIVE_ANYTHING_WEIGHTS=str(weights))
    return subprocess.run([sys.executable, "-m", "primitive_anything_addon", "abstract", *args, "--points", "1024", "--no-refine"],
                          cwd=ROOT, capture_output=True, text=True, env=env, timeout=300)


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    d = tmp_path_factory.mktemp("meshes")
    box = trimesh.creation.box(bounds=[[10, 0, 0], [12, 1, 4]])  # tall along z
    box.export(d / "box.ply")
    box.export(d / "box.stl")
    trimesh.creation.icosphere(subdivisions=2).export(d / "ball.off")
    y_up = box.copy()
    y_up.apply_transform([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]])
    y_up.export(d / "box.glb")
    (d / "garbage.obj").write_text("this is not a mesh\x00\x01")
    (d / "empty.ply").write_text("ply\nformat ascii 1.0\nelement vertex 0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n")
    tri = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], process=False)
    tri.export(d / "triangle.stl")
    nan = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, np.nan]], [[0, 1, 2], [0, 1, 3]], process=False)
    nan.export(d / "nan.ply")
    return d


def test_one_file_writes_json_and_glb_in_file_coordinates(meshes, tiny_weights, tmp_path):
    out = tmp_path / "box.json"
    r = run_cli([str(meshes / "box.ply"), "-o", str(out), "--glb", str(tmp_path / "box.glb")], tiny_weights)
    assert r.returncode == 0, r.stderr
    assembly, meta = read_json(out)
    assert meta["up_axis"] == "z" and len(assembly) >= 1
    # the primitives sit where the box is, in the file's own frame
    assert np.all(np.abs(assembly.translation - [11, 0.5, 2]) < 2.5)
    scene = trimesh.load(tmp_path / "box.glb", force="mesh")
    assert len(scene.faces) > 0


def test_gltf_is_read_y_up_and_written_back_in_its_own_frame(meshes, tiny_weights, tmp_path):
    r = run_cli([str(meshes / "box.glb"), "-o", str(tmp_path / "g.json")], tiny_weights)
    assert r.returncode == 0, r.stderr
    assembly, meta = read_json(tmp_path / "g.json")
    assert meta["up_axis"] == "y"
    assert np.all(np.abs(assembly.translation - [11, 2, -0.5]) < 2.5)  # the file's Y-up coordinates


def test_up_axis_conversions_are_rotations():
    for R in cli.UP_TO_WORLD.values():
        np.testing.assert_allclose(R @ R.T, np.eye(3))
        assert np.isclose(np.linalg.det(R), 1.0)
    np.testing.assert_allclose(cli.UP_TO_WORLD["y"] @ [0, 1, 0], [0, 0, 1])
    np.testing.assert_allclose(cli.UP_TO_WORLD["x"] @ [1, 0, 0], [0, 0, 1])


def test_auto_up_picks_a_candidate(meshes, tiny_weights, tmp_path):
    r = run_cli([str(meshes / "box.stl"), "-o", str(tmp_path / "a.json"), "--up", "auto"], tiny_weights)
    assert r.returncode == 0, r.stderr
    assert read_json(tmp_path / "a.json")[1]["up_axis"] in ("x", "y", "z")


def test_folder_in_parallel_with_errors_reported(meshes, tiny_weights, tmp_path):
    out = tmp_path / "out"
    r = run_cli([str(meshes), "-o", str(out), "-j", "2"], tiny_weights)
    assert r.returncode == 1  # some inputs are bad
    # box.ply, box.stl and box.glb keep their suffix rather than race for out/box.json
    for good in ("box.ply", "box.stl", "box.glb", "ball"):
        assert (out / f"{good}.json").exists() and (out / f"{good}.glb").exists()
    assert not (out / "box.json").exists()
    errors = [line for line in r.stderr.splitlines() if ": error: " in line]
    assert len(errors) == 4, r.stderr
    assert "Traceback" not in r.stderr


def test_an_unreadable_file_names_its_format(tiny_weights, tmp_path):
    broken = tmp_path / "broken.off"
    broken.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")  # the header promises more than the file holds
    r = run_cli([str(broken), "-o", str(tmp_path / "x.json")], tiny_weights)
    assert r.returncode != 0 and r.stderr.strip().splitlines() == [r.stderr.strip()]
    assert "not a readable OFF file" in r.stderr, r.stderr


def compressed_gltf(path, extension):
    """A glTF file that says its geometry is compressed (the header is all the CLI reads)."""
    doc = json.dumps({"asset": {"version": "2.0"}, "extensionsUsed": [extension],
                      "extensionsRequired": [extension]}).encode()
    if path.suffix == ".gltf":
        path.write_bytes(doc)
        return path
    doc += b" " * (-len(doc) % 4)
    chunk = len(doc).to_bytes(4, "little") + b"JSON" + doc
    path.write_bytes(b"glTF" + (2).to_bytes(4, "little") + (12 + len(chunk)).to_bytes(4, "little") + chunk)
    return path


@pytest.mark.parametrize("name, extension, message", [
    ("draco.glb", "KHR_draco_mesh_compression", "Draco-compressed"),
    ("draco.gltf", "KHR_draco_mesh_compression", "pip install DracoPy"),
    ("meshopt.glb", "EXT_meshopt_compression", "meshopt-compressed"),
])
def test_compressed_gltf_says_what_to_do(tiny_weights, tmp_path, name, extension, message):
    path = compressed_gltf(tmp_path / name, extension)
    if extension.startswith("KHR_draco") and importlib.util.find_spec("DracoPy") is not None:
        pytest.skip("DracoPy is installed: trimesh decodes Draco here")
    r = run_cli([str(path), "-o", str(tmp_path / "x.json")], tiny_weights)
    lines = r.stderr.strip().splitlines()
    assert r.returncode != 0 and len(lines) == 1 and message in lines[0] and "Blender" in lines[0], r.stderr
    assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize("name, message", [("missing.ply", "not found"), ("garbage.obj", ""), ("empty.ply", ""),
                                            ("triangle.stl", "flat"), ("nan.ply", "")])
def test_bad_input_one_line_error(meshes, tiny_weights, tmp_path, name, message):
    r = run_cli([str(meshes / name), "-o", str(tmp_path / "x.json")], tiny_weights)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0] and message in lines[0], r.stderr
    assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize("name, message", [
    ("chair.fbx", "FBX files are not read here: export the mesh as OBJ"),
    ("scene.blend", "scripts/batch_abstract.py"),
    ("chair", "no file extension"),
])
def test_a_format_it_does_not_read_says_what_to_do(tiny_weights, tmp_path, name, message):
    path = tmp_path / name
    path.write_bytes(b"Kaydara FBX Binary  \x00")  # the contents are never read
    r = run_cli([str(path), "-o", str(tmp_path / "x.json")], tiny_weights)
    lines = r.stderr.strip().splitlines()
    assert r.returncode != 0 and len(lines) == 1 and message in lines[0], r.stderr


def test_a_point_cloud_is_told_apart_from_an_empty_file(tiny_weights, tmp_path):
    trimesh.PointCloud(np.random.default_rng(0).random((200, 3))).export(tmp_path / "scan.ply")
    r = run_cli([str(tmp_path / "scan.ply"), "-o", str(tmp_path / "x.json")], tiny_weights)
    lines = r.stderr.strip().splitlines()
    assert r.returncode != 0 and len(lines) == 1 and "200 points but no faces" in lines[0], r.stderr


def test_huge_mesh_finishes(tmp_path, tiny_weights):
    grid = trimesh.creation.icosphere(subdivisions=8)  # 1.3M faces
    grid.export(tmp_path / "huge.ply")
    r = run_cli([str(tmp_path / "huge.ply"), "-o", str(tmp_path / "h.json")], tiny_weights)
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "h.json").read_text())["primitives"]


def test_png_writes_a_picture(meshes, tiny_weights, tmp_path):
    png = tmp_path / "box.png"
    r = run_cli([str(meshes / "box.ply"), "-o", str(tmp_path / "box.json"), "--png", str(png)], tiny_weights)
    assert r.returncode == 0, r.stderr
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1024


@pytest.mark.parametrize("extra, message", [
    (["box.ply", "sub/box.ply"], "two inputs are called box.ply"),  # out/box.json twice, silently
    (["box.ply", "ball.off", "-o", "FILE"], "is a file; several inputs need an output folder"),  # was a traceback
    (["box.ply", "--glb", "x.fbx"], "unknown mesh format"),  # was found after the JSON was written
    (["box.ply", "--png", "x.jpg"], "name it .png"),  # was PNG bytes in a .jpg file
    (["box.ply", "ball.off", "--points", "10"], "n_points must be between 256 and 200000"),  # was one line per file
    (["box.ply", "--detail", "2"], "detail must be between 0 and 1"),
])
def test_command_problems_stop_before_any_work(meshes, tmp_path, capsys, extra, message):
    (tmp_path / "FILE").write_text("")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "box.ply").write_bytes((meshes / "box.ply").read_bytes())
    args = [str(tmp_path / a) if a.startswith("sub/") else str(meshes / a) if a.endswith((".ply", ".off")) else a
            for a in extra]
    args = [str(tmp_path / a) if a in ("FILE", "x.fbx") else a for a in args]
    if "-o" not in args:
        args += ["-o", str(tmp_path / "out")]
    assert cli.main(["abstract", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "out").exists()


def test_outputs_go_into_new_folders(meshes, tiny_weights, tmp_path):
    json_path, glb = tmp_path / "new" / "a" / "box.json", tmp_path / "other" / "box.glb"
    r = run_cli([str(meshes / "box.ply"), "-o", str(json_path), "--glb", str(glb)], tiny_weights)
    assert r.returncode == 0, r.stderr
    assert json_path.exists() and glb.exists()
    folder = tmp_path / "folder"
    folder.mkdir()
    r = run_cli([str(meshes / "box.ply"), "-o", str(folder)], tiny_weights)  # one input, -o an existing folder
    assert r.returncode == 0, r.stderr
    assert (folder / "box.json").exists() and (folder / "box.glb").exists()


def test_an_unexpected_failure_is_one_line_and_the_batch_goes_on(meshes, tmp_path, monkeypatch):
    def broken(path, *args, **kwargs):
        raise KeyError("boom")

    monkeypatch.setattr(cli, "abstract_file", broken)
    args = cli.build_parser().parse_args(["abstract", str(meshes / "box.ply"), "-o", str(tmp_path / "x.json")])
    ok, line = cli.run_one(str(meshes / "box.ply"), args, many=False)
    assert not ok and line.endswith("error: internal error (KeyError: 'boom')")


def test_a_killed_worker_is_one_line(meshes, tiny_weights, tmp_path, monkeypatch, capsys):
    class DyingPool:  # what the executor does when the OOM killer takes a worker
        def __init__(self, *a, **k):
            pass

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def map(self, *a, **k):
            raise cli.BrokenProcessPool("A process in the process pool was terminated abruptly")

    monkeypatch.setenv("PRIMITIVE_ANYTHING_WEIGHTS", str(tiny_weights))
    monkeypatch.setattr(cli, "ProcessPoolExecutor", DyingPool)
    code = cli.main(["abstract", str(meshes / "box.ply"), str(meshes / "ball.off"), "-o", str(tmp_path / "out"), "-j", "2"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "worker process died" in err[0], err


def test_a_broken_model_is_one_line_before_any_file(meshes, tmp_path):
    """It was the same error once per input file, exit code 1."""
    r = run_cli([str(meshes / "box.ply"), str(meshes / "ball.off"), "-o", str(tmp_path / "out")], tmp_path / "no_model")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "model file missing" in lines[0], r.stderr


@pytest.mark.parametrize("name, up", [("box.ply", "y"), ("box.glb", "z"), ("box.ply", "default"), ("box.glb", "default")])
def test_glb_lines_up_with_the_input_whatever_up_the_model_used(meshes, tiny_weights, tmp_path, name, up):
    """The GLB is Y-up glTF of the input as viewers show it (PLY Z-up, glTF Y-up); it followed
    --up instead, so a PLY read with --up y came out turned by 90 degrees."""
    from primitive_anything_addon.core.assembly_io import Z_UP_TO_Y_UP, assembly_to_trimesh, importer_up, up_to_z_matrix

    r = run_cli([str(meshes / name), "-o", str(tmp_path / "a.json"), "--glb", str(tmp_path / "a.glb"), "--up", up],
                tiny_weights)
    assert r.returncode == 0, r.stderr
    assembly, _ = read_json(tmp_path / "a.json")  # the file's own coordinates
    expected = assembly_to_trimesh(assembly)
    expected.apply_transform(Z_UP_TO_Y_UP @ up_to_z_matrix(importer_up(name)))
    glb = trimesh.load(tmp_path / "a.glb", force="mesh")
    np.testing.assert_allclose(glb.bounds, expected.bounds, atol=1e-4)


def test_parallel_workers_get_one_blas_thread_each(meshes, tiny_weights, tmp_path, monkeypatch):
    """N workers with a BLAS thread per core each would ask N times the CPU: the pool spawns
    (forked workers keep the parent's threads) with the thread variables at 1, restored after."""
    seen = {}

    class RecordingPool:
        def __init__(self, workers, mp_context=None):
            seen["start"] = mp_context.get_start_method()

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def map(self, fn, files, *rest):
            seen["env"] = {k: os.environ.get(k) for k in cli.THREAD_VARIABLES}
            return [(True, f) for f in files]

    monkeypatch.setenv("PRIMITIVE_ANYTHING_WEIGHTS", str(tiny_weights))
    monkeypatch.setenv("OMP_NUM_THREADS", "7")
    monkeypatch.delenv("MKL_NUM_THREADS", raising=False)
    monkeypatch.setattr(cli, "ProcessPoolExecutor", RecordingPool)
    code = cli.main(["abstract", str(meshes / "box.ply"), str(meshes / "ball.off"), "-o", str(tmp_path / "out"), "-j", "2"])
    assert code == 0 and seen["start"] == "spawn"
    assert set(seen["env"].values()) == {"1"}
    assert os.environ["OMP_NUM_THREADS"] == "7" and "MKL_NUM_THREADS" not in os.environ


def test_command_line_defaults_are_the_pipeline_defaults():
    """No second copy of the defaults: the parsed defaults give Settings() exactly."""
    from primitive_anything_addon.core.pipeline import Settings

    args = cli.build_parser().parse_args(["abstract", "x.obj"])
    assert cli._settings(args) == Settings()


def test_a_terminal_sees_the_stage_and_then_only_the_result(meshes, tiny_weights, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PRIMITIVE_ANYTHING_WEIGHTS", str(tiny_weights))
    args = [str(meshes / "box.ply"), "-o", str(tmp_path / "box.json"), "--points", "1024"]
    assert cli.main(["abstract", *args]) == 0
    assert capsys.readouterr().err == ""  # a pipe or a file gets no progress lines
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert cli.main(["abstract", *args]) == 0
    captured = capsys.readouterr()
    assert "box.ply: fitting the primitives (4%)" in captured.err and "filling missed parts" in captured.err
    assert captured.err.endswith("\r") and "\n" not in captured.err  # one line, erased at the end
    assert captured.out.startswith(f"{meshes / 'box.ply'}: ") and "\r" not in captured.out
