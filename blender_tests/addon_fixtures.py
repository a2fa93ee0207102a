"""Fixtures and helpers for the add-on tests (real bpy module, extension installed headless).

The zip is built once per session, installed through Blender's extension system into a
temporary user folder (BLENDER_USER_RESOURCES), and enabled as bl_ext.user_default.<id>.
Each test starts from ``read_homefile(use_empty=True)`` (read_factory_settings would
disable the extension).  Import the fixtures into a test module with
``from addon_fixtures import *``.
"""
import importlib
import importlib.util
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

# conftest.py points Blender's user folder at a temporary one before bpy is imported; do the
# same when this module is used without it (see also _sync_user_repo_path).
if "BLENDER_USER_RESOURCES" not in os.environ:
    os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="pa_blender_user_")

import bpy  # noqa: E402

from helpers.scenes import make_chair  # noqa: E402

EXT_ID = "primitive_anything"
MODULE = f"bl_ext.user_default.{EXT_ID}"
KIND_PROP = "primitive_anything_kind"
INDEX_PROP = "primitive_anything_index"
SOURCE_PROP = "primitive_anything_source"

__all__ = [
    "MODULE", "KIND_PROP", "INDEX_PROP", "SOURCE_PROP", "addon_zip", "installed", "clean_scene",
    "bundled_model", "tiny_model_dir", "tiny", "set_weights_dir", "core", "counts", "world_triangles",
    "make_chair", "make_mesh_object", "run_abstract", "primitives_of", "snapshot", "ensure_enabled",
]


def _sync_user_repo_path():
    """Point bl_ext.user_default at the redirected user folder.

    Blender fixes that package's __path__ when bpy is first imported; if something imported
    bpy before this module set BLENDER_USER_RESOURCES, the repository's directory (which
    follows the variable) and the package disagree, and the install could not be imported.
    """
    import bl_ext.user_default as pkg

    repo = next(r for r in bpy.context.preferences.extensions.repos if r.module == "user_default")
    if list(pkg.__path__) != [repo.directory]:
        pkg.__path__[:] = [repo.directory]


def _install(zip_path):
    _sync_user_repo_path()
    bpy.ops.extensions.package_install_files(filepath=str(zip_path), repo="user_default",
                                             enable_on_install=True)


def ensure_enabled():
    import addon_utils

    if not addon_utils.check(MODULE)[1]:
        addon_utils.enable(MODULE, default_set=True, handle_error=None)
    return sys.modules[MODULE]


# Each test module imports these fixtures, which makes per-module copies of them: the work
# itself is cached here so that the session builds, installs and exports only once.
_ONCE = {}


def _once(key, make):
    if key not in _ONCE:
        _ONCE[key] = make()
    return _ONCE[key]


@pytest.fixture(scope="session")
def addon_zip(tmp_path_factory):
    import build_addon

    return _once("zip", lambda: build_addon.build(tmp_path_factory.mktemp("dist")))


@pytest.fixture(scope="session")
def installed(addon_zip):
    """The enabled extension's top-level module."""
    _once("install", lambda: _install(addon_zip) or True)
    return ensure_enabled()


@pytest.fixture
def clean_scene(installed):
    bpy.ops.wm.read_homefile(use_empty=True)
    ensure_enabled()
    yield bpy.context.scene
    bpy.ops.wm.read_homefile(use_empty=True)


def core(name):
    """A core module of the installed extension (the same code the operator runs)."""
    return importlib.import_module(f"{MODULE}.core.{name}")


@pytest.fixture(scope="session")
def bundled_model(installed):
    engine = core("engine")
    try:
        return engine.load_model()
    except engine.WeightsError as e:
        pytest.skip(f"no usable bundled weights yet: {e}")


# A random model of the real architecture, tiny and fast, that never stops early (EOS bias
# -8): every test with it gets exactly min(max_primitives, 12) primitives, whatever the
# bundled weights are.  Exported by the training code in a separate process (torch).
_TINY_MODEL = """
import sys
import numpy as np, torch
sys.path.insert(0, sys.argv[2])
from training.export import export_model
from training.model import ModelConfig, PrimitiveTransformer
torch.manual_seed(0)
m = PrimitiveTransformer(ModelConfig(n_points=512, n_latents=32, max_primitives=12, width=32,
                                     depth=2, heads=2, fourier=3, class_dim=8, value_dim=4))
with torch.no_grad():
    m.head_eos.proj.bias.fill_(-8.0)
export_model(m, sys.argv[1], {"note": "random tiny model for tests"}, dtype=np.float32)
"""


def _torch_python():
    """An interpreter with torch for the export: this one, or the project's .venv when the
    tests run under another Blender's Python (bpy 5.1+ is Python 3.13, with no torch)."""
    venv = ROOT / ".venv" / "bin" / "python"
    return sys.executable if importlib.util.find_spec("torch") or not venv.exists() else str(venv)


@pytest.fixture(scope="session")
def tiny_model_dir(tmp_path_factory):
    def export():
        out = tmp_path_factory.mktemp("tiny_model")
        proc = subprocess.run([_torch_python(), "-c", _TINY_MODEL, str(out), str(ROOT)],
                              capture_output=True, text=True, timeout=300)
        return out, proc

    out, proc = _once("tiny", export)
    if proc.returncode != 0:
        pytest.skip(f"could not export a tiny model (torch needed): {proc.stderr.strip()[-300:]}")
    return out


def set_weights_dir(path):
    """Point the installed extension at a model folder ('' for the bundled one)."""
    bpy.context.preferences.addons[MODULE].preferences.weights_dir = str(path)


@pytest.fixture
def tiny(clean_scene, tiny_model_dir):
    """A clean scene whose operator runs use the tiny model; yields the core Model."""
    set_weights_dir(tiny_model_dir)
    yield core("engine").load_model(str(tiny_model_dir))
    set_weights_dir("")


def counts():
    d = bpy.data
    return {"objects": len(d.objects), "collections": len(d.collections), "meshes": len(d.meshes),
            "materials": len(d.materials), "curves": len(d.curves)}


def world_triangles(obj):
    """Evaluated world-space vertices (float64) and loop triangles of obj, read independently."""
    dg = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(dg)
    mesh = ev.to_mesh()
    try:
        co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
        mesh.vertices.foreach_get("co", co)
        mesh.calc_loop_triangles()
        tris = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int32)
        mesh.loop_triangles.foreach_get("vertices", tris)
    finally:
        ev.to_mesh_clear()
    M = np.array(ev.matrix_world, dtype=np.float64)
    world = co.reshape(-1, 3).astype(np.float64) @ M[:3, :3].T + M[:3, 3]
    return world, tris.reshape(-1, 3).astype(np.int64)


def make_mesh_object(name, vertices, faces, collection=None):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(v) for v in vertices], [], [tuple(f) for f in faces])
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    (collection or bpy.context.scene.collection).objects.link(obj)
    return obj


def select_only(objs):
    vl = bpy.context.view_layer
    for o in vl.objects:
        o.select_set(o in objs)
    vl.objects.active = objs[0] if objs else None


def run_abstract(objs, **kwargs):
    """Select objs and run the operator (RuntimeError on an error report)."""
    select_only(objs)
    with bpy.context.temp_override(selected_objects=list(objs), active_object=objs[0] if objs else None):
        return bpy.ops.object.primitive_anything_abstract(**kwargs)


def primitives_of(source_name):
    colls = [c for c in bpy.data.collections if c.get(SOURCE_PROP) == source_name]
    assert len(colls) == 1, f"expected one result collection for {source_name}, found {len(colls)}"
    coll = colls[0]
    return coll, sorted(coll.objects, key=lambda o: o[INDEX_PROP])


def snapshot(obj):
    """What must not change on the source: transform, data, modifiers, evaluated geometry."""
    v, f = world_triangles(obj)
    return {"matrix": np.array(obj.matrix_world), "data": obj.data.name if obj.data else None,
            "modifiers": [m.name for m in obj.modifiers], "v": v, "f": f, "name": obj.name,
            "hidden": obj.hide_get(), "parent": obj.parent}
