"""Build the extension zip, install it headless through the extension system, (un)register.

    .venv/bin/python -m pytest blender_tests -q
"""
import sys
import zipfile

from addon_fixtures import *  # noqa: F401,F403  (first: it redirects Blender's user folder)
from addon_fixtures import EXT_ID, ensure_enabled

import bpy
import pytest


def test_zip_holds_the_package_and_nothing_else(addon_zip):
    names = zipfile.ZipFile(addon_zip).namelist()
    assert "blender_manifest.toml" in names and "__init__.py" in names
    assert "blender/operators.py" in names and "core/primitives.py" in names
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]
    assert not [n for n in names if n.startswith(("tests/", "training/", "blender_tests/"))]
    assert "cli.py" not in names and "__main__.py" not in names  # the trimesh CLI, not for Blender


def test_zip_bundles_the_weights_when_present(addon_zip):
    import build_addon

    names = zipfile.ZipFile(addon_zip).namelist()
    if not (build_addon.PACKAGE / "weights").is_dir():
        pytest.skip("no weights in the checkout yet")
    assert "weights/model.npz" in names and "weights/model.json" in names


def test_blender_validator_rejects_a_bad_manifest(tmp_path):
    import build_addon

    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "__init__.py").write_text("")
    (bad / "blender_manifest.toml").write_text('schema_version = "1.0.0"\nid = "x"\n')
    rc, out = build_addon.run_tool(build_addon.find_blender_ext(), "validate", str(bad))
    assert rc == 1 and "Error" in out


def test_installed_as_extension(installed):
    assert installed.__name__ == f"bl_ext.user_default.{EXT_ID}"
    assert hasattr(bpy.types, "OBJECT_OT_primitive_anything_abstract")
    assert hasattr(bpy.types.Scene, "primitive_anything")
    assert "VIEW3D_PT_primitive_anything" in dir(bpy.types)


def test_operator_is_in_the_object_menu(installed):
    fns = bpy.types.VIEW3D_MT_object._dyn_ui_initialize()
    assert any(getattr(f, "__module__", "").startswith(installed.__name__) for f in fns)
    for menu in (bpy.types.TOPBAR_MT_file_import, bpy.types.TOPBAR_MT_file_export):
        assert any(getattr(f, "__module__", "").startswith(installed.__name__) for f in menu._dyn_ui_initialize())


def test_register_unregister_twice(installed, clean_scene):
    for _ in range(2):
        installed.unregister()
        assert not hasattr(bpy.types, "OBJECT_OT_primitive_anything_abstract")
        assert not hasattr(bpy.types.Scene, "primitive_anything")
        installed.register()
        assert hasattr(bpy.types, "OBJECT_OT_primitive_anything_abstract")
    fns = bpy.types.VIEW3D_MT_object._dyn_ui_initialize()
    assert sum(getattr(f, "__module__", "").startswith(installed.__name__) for f in fns) == 1


def test_disable_and_enable_through_addon_utils(installed, clean_scene):
    import addon_utils

    addon_utils.disable(installed.__name__, default_set=True)
    assert not hasattr(bpy.types, "OBJECT_OT_primitive_anything_abstract")
    module = ensure_enabled()
    assert module.__name__ in sys.modules
    assert hasattr(bpy.types, "OBJECT_OT_primitive_anything_abstract")


def test_poll_messages(clean_scene):
    with pytest.raises(RuntimeError, match="Select one or more"):
        bpy.ops.object.primitive_anything_abstract()
    bpy.ops.object.empty_add()
    with pytest.raises(RuntimeError, match="Select a mesh"):
        bpy.ops.object.primitive_anything_abstract()
    bpy.ops.mesh.primitive_cube_add()
    bpy.ops.object.mode_set(mode="EDIT")
    with pytest.raises(RuntimeError, match="Object Mode"):
        bpy.ops.object.primitive_anything_abstract()
    bpy.ops.object.mode_set(mode="OBJECT")
