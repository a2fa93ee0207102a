"""Build the installable Blender extension zip and validate it with Blender's own tool.

    .venv/bin/python build_addon.py                  # -> dist/primitive_anything-<version>.zip
    .venv/bin/python build_addon.py --output-dir out --require-weights

Stages primitive_anything_addon/ (code, bundled weights under weights/) and
blender_manifest.toml in a temporary folder, leaving out caches and anything Blender
does not load, then runs the extension CLI that ships with Blender (the PyPI ``bpy``
wheel carries it as bpy/<ver>/scripts/addons_core/bl_pkg/cli/blender_ext.py):
``build --source-dir STAGE --output-dir DIR`` and ``validate ZIP``.  Exit code 1 on error.
The same works with a Blender binary: ``blender --command extension build --source-dir STAGE``.
"""
from __future__ import annotations

import argparse
import importlib.util
import shutil
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent
PACKAGE = ROOT / "primitive_anything_addon"
MANIFEST = ROOT / "blender_manifest.toml"
# Not needed inside Blender: caches, editor litter, tests and training leftovers.
EXCLUDE = ("__pycache__", "*.pyc", "*.pyo", ".*", "*~", "tests", "*.blend1", "*.pt", "*.ckpt")
# The command line tool (python -m primitive_anything_addon) needs trimesh; Blender never loads it.
EXCLUDE_TOP = ("cli.py", "__main__.py")


def find_blender_ext():
    """Path of blender_ext.py inside the installed bpy module, or None."""
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        return None
    for base in spec.submodule_search_locations:
        hits = sorted(Path(base).glob("*/scripts/addons_core/bl_pkg/cli/blender_ext.py"))
        if hits:
            return hits[-1]
    return None


def stage(dest: Path):
    """Copy the extension's files into dest; returns the list of staged relative paths."""
    shutil.copytree(PACKAGE, dest, ignore=shutil.ignore_patterns(*EXCLUDE), dirs_exist_ok=True)
    for name in EXCLUDE_TOP:
        (dest / name).unlink(missing_ok=True)
    shutil.copy2(MANIFEST, dest / MANIFEST.name)
    return sorted(str(p.relative_to(dest)) for p in dest.rglob("*") if p.is_file())


def has_weights(files):
    return any(f.startswith("weights/") and f.endswith(".npz") for f in files)


def run_tool(tool: Path, *args):
    proc = subprocess.run([sys.executable, str(tool), *args], capture_output=True, text=True)
    out = (proc.stdout + proc.stderr).strip()
    return proc.returncode, out


def build(output_dir: Path, tool: Path | None = None, require_weights=False, verbose=False) -> Path:
    """Build and validate; returns the zip path.  Raises SystemExit(1) with a message on error."""
    tool = tool or find_blender_ext()
    if tool is None or not Path(tool).is_file():
        raise SystemExit("error: Blender's blender_ext.py not found (pip install bpy, or pass --blender-ext)")
    manifest = tomllib.loads(MANIFEST.read_text())
    output_dir.mkdir(parents=True, exist_ok=True)
    zip_path = output_dir / f"{manifest['id']}-{manifest['version']}.zip"
    with tempfile.TemporaryDirectory(prefix="pa_stage_") as tmp:
        files = stage(Path(tmp))
        if not has_weights(files):
            msg = "no bundled weights under primitive_anything_addon/weights/ (the add-on will report it)"
            if require_weights:
                raise SystemExit("error: " + msg)
            print("warning: " + msg, file=sys.stderr)
        if verbose:
            print("\n".join(files))
        zip_path.unlink(missing_ok=True)
        rc, out = run_tool(tool, "build", "--source-dir", tmp, "--output-filepath", str(zip_path))
        if rc != 0 or not zip_path.is_file():
            raise SystemExit(f"error: extension build failed:\n{out}")
    rc, out = run_tool(tool, "validate", str(zip_path))
    if rc != 0:
        raise SystemExit(f"error: extension validation failed:\n{out}")
    return zip_path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output-dir", type=Path, default=ROOT / "dist")
    ap.add_argument("--blender-ext", type=Path, default=None, help="path of blender_ext.py")
    ap.add_argument("--require-weights", action="store_true", help="fail when no weights are bundled")
    ap.add_argument("--verbose", action="store_true", help="list the staged files")
    args = ap.parse_args(argv)
    try:
        zip_path = build(args.output_dir, args.blender_ext, args.require_weights, args.verbose)
    except SystemExit as e:
        print(e, file=sys.stderr)
        return 1
    print(zip_path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
