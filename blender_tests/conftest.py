"""Shared setup for tests that run Blender's own Python module (PyPI ``bpy``).

Blender reads and writes user preferences, extensions and caches under its user resource
directory.  Tests must never touch the real one, and Blender reads BLENDER_USER_RESOURCES
once, when bpy is first imported: so this conftest points it at a fresh temporary
directory at import time, before any test module can import bpy.
"""
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

USER_RESOURCES = Path(tempfile.mkdtemp(prefix="primitive_anything_blender_user_"))
os.environ["BLENDER_USER_RESOURCES"] = str(USER_RESOURCES)


def pytest_unconfigure(config):
    shutil.rmtree(USER_RESOURCES, ignore_errors=True)


@pytest.fixture(scope="session")
def blender_user_resources():
    """The temporary directory Blender uses as its user resources (config, extensions)."""
    return USER_RESOURCES


@pytest.fixture(scope="session")
def bpy():
    """The bpy module, imported after the user directory is redirected."""
    import bpy as module

    assert Path(module.utils.resource_path("USER")).resolve() == USER_RESOURCES.resolve()
    return module


@pytest.fixture
def empty_scene(bpy):
    """A fresh empty file per test (read_factory_settings would disable add-ons)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy.context.scene
