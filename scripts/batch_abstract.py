"""Abstract objects of a .blend file headless; save the result as .blend, JSON and/or GLB.

Inside Blender (the extension installed, or run from a checkout of this repository):

    blender -b scene.blend --python-exit-code 1 --python scripts/batch_abstract.py -- \
        --objects Chair Table --out result.blend

With the bpy module from PyPI (the repository's .venv):

    .venv/bin/python scripts/batch_abstract.py scene.blend --objects Chair --out chair.json chair.glb

Without --objects every mesh object in the scene is abstracted.  Each --out path is saved by
its extension: .blend (the scene with the primitives; the source file is not overwritten
unless named), .json (the core's assembly JSON: the path itself for one source, else one
``<stem>_<source>.json`` per source beside it, "/" and the like in names made "_"), .glb / .gltf (the primitives only).
Settings not given on the command line come from the scene's panel settings.
Exit code 0 on success, 1 on any error (one line on stderr, no traceback).
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
from pathlib import Path

import bpy

REPO = Path(__file__).resolve().parents[1]
OPERATOR_CLASS = "OBJECT_OT_primitive_anything_abstract"
FORMATS = (".blend", ".json", ".glb", ".gltf")
OPTION_NAMES = {"n_points": "points"}  # operator property -> command-line option, where they differ

# Blender's bpy module (not the Blender program) fails at exit while a script's classes are
# still registered (4.5 hangs, 4.2 crashes with SIGSEGV), so what main() registers it
# unregisters again.  4.2's module also crashes on exit after any glTF export, its own
# exporter's classes included, so there the process leaves without Python's teardown.
_EXIT_UNDO = []
_GLTF_EXPORTED = []


def leave(code):
    if _GLTF_EXPORTED and not bpy.app.binary_path and bpy.app.version < (4, 3):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="batch_abstract.py", description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", help=".blend file to open (default: the file Blender opened)")
    ap.add_argument("--objects", nargs="+", metavar="NAME", help="objects to abstract (default: all meshes; collection instances by name)")
    ap.add_argument("--out", nargs="+", required=True, metavar="PATH", help="result files: .blend .json .glb")
    ap.add_argument("--weights", metavar="DIR", help="model folder (model.json + model.npz) instead of the bundled one")
    ap.add_argument("--seed", type=int)
    ap.add_argument("--points", dest="n_points", type=int, help="surface points")
    ap.add_argument("--max-primitives", type=int)
    ap.add_argument("--quality", choices=("fast", "best"))
    ap.add_argument("--attempts", type=int, help="answers the model makes; the best-fitting one is kept")
    ap.add_argument("--temperature", type=float)
    ap.add_argument("--top-k", type=int)
    ap.add_argument("--top-p", type=float)
    ap.add_argument("--refine-strength", type=float)
    ap.add_argument("--detail", type=float, help="0: fewer, bigger blocks ... 1: more, smaller parts")
    ap.add_argument("--no-refine", dest="refine", action="store_false", default=None)
    ap.add_argument("--no-symmetry", dest="symmetry", action="store_false", default=None)
    ap.add_argument("--no-snap", dest="snap", action="store_false", default=None, help="keep small gaps")
    ap.add_argument("--no-complete", dest="complete", action="store_false", default=None, help="do not add primitives for missed parts")
    ap.add_argument("--no-parent", dest="parent_to_source", action="store_false", default=None)
    ap.add_argument("--hide-source", action="store_true", default=None)
    ap.add_argument("--color-per-primitive", action="store_true", default=None)
    ap.add_argument("--name-prefix", help="put this before every primitive's name")
    args = ap.parse_args(argv)
    for out in args.out:
        if Path(out).suffix.lower() not in FORMATS:
            ap.error(f"--out {out}: unknown format (use {', '.join(FORMATS)})")
    return args


def script_argv():
    """Arguments for this script: after '--' inside Blender, else the Python command line."""
    return sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]


def addon_package():
    """The add-on's package name, registering it from this checkout when Blender has not
    (and unregistering it again at exit, _EXIT_UNDO)."""
    cls = getattr(bpy.types, OPERATOR_CLASS, None)
    if cls is None:
        sys.path.insert(0, str(REPO))
        import primitive_anything_addon

        primitive_anything_addon.register()
        _EXIT_UNDO.append(primitive_anything_addon.unregister)
        cls = getattr(bpy.types, OPERATOR_CLASS)
    return cls.__module__.rsplit(".blender", 1)[0]


def pick_objects(scene, names, package):
    if names is None:
        return [o for o in scene.objects if o.type == "MESH" and "primitive_anything_kind" not in o]
    missing = [n for n in names if scene.objects.get(n) is None]
    if missing:
        raise RuntimeError(f"no object named {', '.join(missing)} in scene {scene.name!r}")
    objs = [scene.objects[n] for n in names]
    has_surface = importlib.import_module(f"{package}.blender.mesh_input").has_geometry_type  # the add-on's own rule
    flat = [f"{o.name} ({o.type.lower()})" for o in objs if not has_surface(o)]
    if flat:
        raise RuntimeError(f"no surface to abstract in {', '.join(flat)}")
    return objs


def check_ranges(kwargs):
    """RuntimeError for a value outside the operator's limits (Blender would clamp it silently)."""
    properties = bpy.ops.object.primitive_anything_abstract.get_rna_type().properties
    for name, value in kwargs.items():
        prop = properties[name]
        if prop.type in {"INT", "FLOAT"} and not prop.hard_min <= value <= prop.hard_max:
            option = "--" + OPTION_NAMES.get(name, name).replace("_", "-")
            raise RuntimeError(f"{option} {value:g}: must be between {prop.hard_min:g} and {prop.hard_max:g}")


def file_stem(name, taken):
    """An object name as a file name part: no path separators or characters Windows refuses."""
    stem = "".join("_" if c in '/\\:*?"<>|' or ord(c) < 32 else c for c in name)
    base, k = stem, 2
    while stem in taken:
        stem, k = f"{base}_{k}", k + 1
    taken.add(stem)
    return stem


def operator_kwargs(args):
    names = ("seed", "n_points", "max_primitives", "quality", "attempts", "temperature", "top_k", "top_p",
             "refine_strength", "detail", "refine", "symmetry", "snap", "complete", "parent_to_source", "hide_source", "color_per_primitive", "name_prefix")
    return {n: getattr(args, n) for n in names if getattr(args, n) is not None}


def abstract(context, objs, kwargs):
    """Run the operator on objs; returns {source name: result collection}."""
    view_layer = context.view_layer
    for obj in view_layer.objects:
        obj.select_set(obj in objs)
    before = {c.as_pointer() for c in bpy.data.collections}
    with context.temp_override(selected_objects=objs, active_object=objs[0], object=objs[0]):
        bpy.ops.object.primitive_anything_abstract(**kwargs)  # RuntimeError on error reports
    made = [c for c in bpy.data.collections if c.as_pointer() not in before]
    return {c["primitive_anything_source"]: c for c in made if "primitive_anything_source" in c}


def save_json(package, path, collections):
    assembly_io = importlib.import_module(package + ".core.assembly_io")
    objects = importlib.import_module(package + ".blender.objects")
    written, taken = [], set()
    for source, coll in collections.items():
        target = path if len(collections) == 1 else path.with_name(f"{path.stem}_{file_stem(source, taken)}{path.suffix}")
        prims = [o for o in coll.objects if objects.is_primitive(o)]
        meta = {"source": source, "blend": bpy.data.filepath or None}
        assembly_io.write_json(str(target), objects.assembly_from_objects(prims), meta)
        written.append(target)
    return written


def save_gltf(context, path, collections):
    prims = [o for c in collections.values() for o in c.objects]
    for obj in context.view_layer.objects:
        obj.select_set(obj in prims)
    fmt = "GLB" if path.suffix.lower() == ".glb" else "GLTF_SEPARATE"
    bpy.ops.export_scene.gltf(filepath=str(path), export_format=fmt, use_selection=True)
    _GLTF_EXPORTED.append(path)
    return [path]


def save(context, package, outs, collections):
    written = []
    for out in outs:
        path = Path(out).resolve()
        path.parent.mkdir(parents=True, exist_ok=True)
        ext = path.suffix.lower()
        if ext == ".json":
            written += save_json(package, path, collections)
        elif ext in (".glb", ".gltf"):
            written += save_gltf(context, path, collections)
        else:
            bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
            written.append(path)
    return written


def main(argv):
    args = parse_args(argv)
    if args.weights:
        os.environ["PRIMITIVE_ANYTHING_WEIGHTS"] = str(Path(args.weights).resolve())
    try:
        if args.scene:
            bpy.ops.wm.open_mainfile(filepath=str(Path(args.scene).resolve()))
        package = addon_package()
        kwargs = operator_kwargs(args)
        check_ranges(kwargs)
        context = bpy.context
        objs = pick_objects(context.scene, args.objects, package)
        if not objs:
            raise RuntimeError("the scene has no mesh objects to abstract")
        collections = abstract(context, objs, kwargs)
        written = save(context, package, args.out, collections)
    except (RuntimeError, OSError) as e:
        message = str(e).strip()
        message = message[len("Error: "):] if message.startswith("Error: ") else message  # Blender's prefix
        print(f"error: {message}", file=sys.stderr)
        return 1
    except Exception as e:  # a bug: still one line and exit code 1, as promised above
        print(f"error: internal error ({type(e).__name__}: {e})", file=sys.stderr)
        return 1
    finally:
        while _EXIT_UNDO:
            _EXIT_UNDO.pop()()
    count = sum(len(c.objects) for c in collections.values())
    print(f"abstracted {len(objs)} object(s) into {count} primitives")
    for path in written:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    leave(main(script_argv()))
