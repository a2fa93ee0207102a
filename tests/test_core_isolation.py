"""The core must import in a stock Blender: NumPy and the standard library only.

Every module of primitive_anything_addon.core is imported in a fresh interpreter where
torch, bpy (and Blender's other modules), scipy, trimesh and embreex are blocked;
modules that use scipy or trimesh import them inside the functions that need them.

Run: .venv/bin/python -m pytest -q tests/test_core_isolation.py
"""
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "primitive_anything_addon" / "core"
BLOCKED = ("torch", "bpy", "mathutils", "bmesh", "gpu", "scipy", "trimesh", "embreex")

SCRIPT = """
import importlib, sys
for name in {blocked!r}:
    sys.modules[name] = None  # any import of it raises ImportError
for module in {modules!r}:
    importlib.import_module(module)
{extra}
"""


def core_modules():
    names = [m.name for m in pkgutil.iter_modules([str(CORE)])]
    return ["primitive_anything_addon.core"] + [f"primitive_anything_addon.core.{n}" for n in sorted(names)]


def run_isolated(modules, extra=""):
    script = SCRIPT.format(blocked=BLOCKED, modules=modules, extra=extra)
    return subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120)


def test_core_has_the_expected_modules():
    names = set(core_modules())
    for required in ("primitives", "canonical", "tokenizer", "normalize", "sampling", "metrics", "assembly_io"):
        assert f"primitive_anything_addon.core.{required}" in names


@pytest.mark.parametrize("module", core_modules())
def test_imports_without_heavy_dependencies(module):
    result = run_isolated([module])
    assert result.returncode == 0, f"{module} needs a blocked module:\n{result.stderr[-2000:]}"


def test_blocking_works():
    # Guard against a silent pass: the same harness must fail on a blocked import.
    result = run_isolated(["torch"])
    assert result.returncode != 0 and "import of torch halted" in result.stderr


def test_metrics_fall_back_to_numpy_without_scipy():
    check = (
        "import numpy as np\n"
        "from primitive_anything_addon.core.metrics import chamfer, hausdorff\n"
        "a = np.zeros((1, 3)); b = np.array([[0.0, 0, 0], [1.0, 0, 0]])\n"
        "assert abs(chamfer(a, b) - 0.5) < 1e-12 and hausdorff(a, b) == 1.0\n"
    )
    result = run_isolated(["primitive_anything_addon.core.metrics"], extra=check)
    assert result.returncode == 0, result.stderr[-2000:]
