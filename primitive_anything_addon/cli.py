"""Command line: abstract mesh files into primitives (outside Blender; needs trimesh).

    python -m primitive_anything_addon abstract chair.glb -o chair.json --glb chair_prims.glb --png chair.png
    python -m primitive_anything_addon abstract meshes/ -o out/            # a folder, in parallel
    python -m primitive_anything_addon abstract a.obj b.ply -o out/ --up auto

In a folder, outputs are named after the inputs (out/a.json, out/a.glb); inputs that share
a stem keep their suffix (box.ply.json, box.stl.json) rather than overwrite each other.

Up axis: the model works in Blender's Z-up world.  glTF is Y-up by specification and OBJ
is Y-up by habit, so (like Blender's importers) those are turned Z-up first; PLY, STL and
OFF are read as Z-up.  --up x|y|z overrides that, --up auto tries all three and keeps the
best-scoring result.  Results are always written in the file's own coordinates (JSON),
and as Y-up glTF (GLB), so that they line up with the input in any viewer.
"""
from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager

import numpy as np

from .core.assembly_io import UP_TO_Z, importer_up, up_to_z_matrix
from .core.primitives import count_text

EXTENSIONS = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")
READS = "OBJ, PLY, STL, OFF, GLB and glTF"  # EXTENSIONS, as a person names them
MAX_FILE_BYTES = 2 * 1024**3

UP_TO_WORLD = UP_TO_Z  # file axes -> Z-up world, as Blender's importers turn them
# Parallel workers get one BLAS thread each: N workers each starting a thread per core would
# ask N times the CPU (the parent's own NumPy has loaded already and keeps its threads).
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


class CliError(Exception):
    """A one-line, user-facing failure for one input file."""


# glTF geometry compression that trimesh decodes only with an extra module, if at all: without
# it the positions come back as zeros (a warning, then "the mesh has zero size").
GLTF_COMPRESSION = {"KHR_draco_mesh_compression": ("Draco", "DracoPy"), "EXT_meshopt_compression": ("meshopt", None)}


def gltf_extensions(path):
    """The extensions a .glb/.gltf file says it uses (empty when its header cannot be read)."""
    import json
    import struct

    try:
        with open(path, "rb") as fh:
            head = fh.read(20)
            if head[:4] == b"glTF" and len(head) == 20 and head[16:20] == b"JSON":
                doc = json.loads(fh.read(struct.unpack("<I", head[12:16])[0]))
            else:
                fh.seek(0)
                doc = json.load(fh)
    except (OSError, ValueError, UnicodeDecodeError, struct.error):
        return set()
    if not isinstance(doc, dict):
        return set()
    return set(doc.get("extensionsUsed") or []) | set(doc.get("extensionsRequired") or [])


def check_gltf_compression(path):
    """CliError for geometry compressed in a way this machine cannot decode."""
    import importlib.util

    for name in sorted(gltf_extensions(path) & set(GLTF_COMPRESSION)):
        kind, module = GLTF_COMPRESSION[name]
        if module is None or importlib.util.find_spec(module) is None:
            also = f", or pip install {module}" if module else ""
            raise CliError(f"its geometry is {kind}-compressed ({name}), which this reader cannot decode: "
                           f"export it without compression, abstract it in Blender (its glTF importer decodes it){also}")


def check_format(path):
    """One line naming what to do with a file this command does not read (trimesh would say
    "file_type 'fbx' not supported", or ask for a module, and a .blend wants Blender)."""
    ext = os.path.splitext(path)[1].lower()
    if ext in EXTENSIONS:
        return
    if ext == ".blend":
        raise CliError("a .blend file is read by Blender: run scripts/batch_abstract.py on it "
                       f'(docs/blender.md, "Headless"); this command reads {READS}')
    if not ext:
        raise CliError(f"no file extension, so no known format: name it {', '.join(EXTENSIONS[:-1])} or {EXTENSIONS[-1]}")
    raise CliError(f"{ext[1:].upper()} files are not read here: export the mesh as {READS.replace(' and ', ' or ')}, "
                   "or import it into Blender and use the add-on")


def _point_count(path):
    """Vertices in a file that holds no faces (force="mesh" drops a point cloud's points)."""
    import trimesh

    try:
        loaded = trimesh.load(path, process=False)
    except Exception:
        return 0
    parts = loaded.geometry.values() if isinstance(loaded, trimesh.Scene) else [loaded]
    return sum(len(getattr(g, "vertices", ())) for g in parts)


def load_mesh(path):
    """(vertices, faces) of a mesh file, scenes flattened with their node transforms."""
    import trimesh

    if not os.path.isfile(path):
        raise CliError("file not found")
    if os.path.getsize(path) > MAX_FILE_BYTES:
        raise CliError("file is larger than 2 GB")
    check_format(path)
    if path.lower().endswith((".glb", ".gltf")):
        check_gltf_compression(path)
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for unreadable files
        kind = os.path.splitext(path)[1].lstrip(".").upper() or "mesh"
        detail = str(exc).splitlines()[0] if str(exc) else "unknown error"
        raise CliError(f"not a readable {kind} file ({type(exc).__name__}: {detail})") from None
    if not hasattr(mesh, "faces") or len(getattr(mesh, "faces", [])) == 0:
        points = _point_count(path)
        if points >= 3:  # a scan's PLY, or an OBJ of lines: the model needs a surface to sample
            raise CliError(f"the file holds {points} points but no faces (a point cloud or lines); "
                           "primitives need a surface: mesh it first, e.g. by Poisson reconstruction")
        raise CliError("the file holds no triangles")
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def default_up(path):
    return importer_up(path)


def abstract_file(path, settings, up="default", model=None):
    """Abstract one file.  Returns (assembly in file coordinates, result, up used, score)."""
    from .core.metrics import chamfer
    from .core.pipeline import abstract_mesh
    from .core.sampling import sample_union_surface

    v, f = load_mesh(path)
    candidates = ("z", "y", "x") if up == "auto" else (default_up(path) if up == "default" else up,)
    best = None
    for axis in candidates:
        to_world = up_to_z_matrix(axis)
        result = abstract_mesh(v @ to_world[:3, :3].T, f, settings, model)
        score = 0.0
        if len(candidates) > 1:
            pred, _, _ = sample_union_surface(result.normalized, 4096, seed=settings.seed)
            # in the file's units: each candidate's frame is its own (turned square, then scaled)
            score = chamfer(result.points, pred) / np.cbrt(abs(np.linalg.det(result.matrix[:3, :3])))
        if best is None or score < best[3]:
            best = (result.assembly.transformed(np.linalg.inv(to_world)), result, axis, score)
    return best


def _outputs(path, args, many):
    name = os.path.basename(path)
    stem = name if name in getattr(args, "keep_suffix", ()) else os.path.splitext(name)[0]
    if many:
        out_dir = args.output
        return (os.path.join(out_dir, stem + ".json"), os.path.join(out_dir, stem + ".glb") if args.glb is not False else None,
                os.path.join(out_dir, stem + ".png") if args.png is not False else None)
    json_path = args.output or stem + ".primitives.json"
    return json_path, args.glb or None, args.png or None


def _settings(args):
    from .core.pipeline import Settings

    return Settings(n_points=args.points, seed=args.seed, temperature=args.temperature, top_k=args.top_k, top_p=args.top_p,
                    max_primitives=args.max_primitives, quality=args.quality, attempts=args.attempts, refine=not args.no_refine,
                    refine_strength=args.refine_strength, detail=args.detail, symmetry=not args.no_symmetry, snap=not args.no_snap,
                    complete=not args.no_complete)


def run_one(path, args, many):
    """Process one file; returns a status line.  Never raises for bad input."""
    from .core.assembly_io import export_mesh, write_json
    from .core.engine import WeightsError
    from .core.pipeline import InputError

    t0 = time.perf_counter()
    try:
        json_path, glb_path, png_path = _outputs(path, args, many)
        assembly, result, axis, _ = abstract_file(path, _settings(args), args.up)
        for out in (json_path, glb_path, png_path):
            if out and os.path.dirname(out):
                os.makedirs(os.path.dirname(out), exist_ok=True)
        meta = {"source": os.path.basename(path), "up_axis": axis, "seed": args.seed, "seconds": round(result.seconds, 3)}
        write_json(json_path, assembly, metadata=meta)
        if glb_path:
            # as viewers show the input, which is by its format's convention, not by --up
            export_mesh(glb_path, assembly.transformed(up_to_z_matrix(importer_up(path))), up="Y")
        if png_path:
            from .preview import render_comparison

            render_comparison(png_path, result.points, result.normalized, normals=result.normals)
    except (CliError, InputError, WeightsError, OSError, ValueError) as exc:
        return False, f"{path}: error: {exc}"
    except Exception as exc:  # a bug: still one line, and the other files of a batch go on
        return False, f"{path}: error: internal error ({type(exc).__name__}: {exc})"
    return True, f"{path}: {count_text(len(assembly))} in {time.perf_counter() - t0:.2f} s -> {json_path}"


def expand_inputs(inputs):
    files = []
    for item in inputs:
        if os.path.isdir(item):
            files += sorted(os.path.join(item, n) for n in os.listdir(item) if n.lower().endswith(EXTENSIONS))
        else:
            files.append(item)
    return files


def build_parser():
    from .core.pipeline import QUALITY_MODES, Settings

    ap = argparse.ArgumentParser(prog="python -m primitive_anything_addon", description="Abstract meshes into cubes, cylinders and spheres.")
    sub = ap.add_subparsers(dest="command", required=True)
    a = sub.add_parser("abstract", help="abstract mesh files (OBJ/PLY/STL/OFF/GLB) into primitives")
    a.add_argument("inputs", nargs="+", help="mesh files or folders")
    a.add_argument("-o", "--output", help="JSON file (one input) or output folder (several, or an existing folder / a path ending in /)")
    a.add_argument("--glb", nargs="?", const=True, default=None, help="also write the primitives as GLB (path for one input)")
    a.add_argument("--png", nargs="?", const=True, default=None, help="also write a picture: input beside result")
    a.add_argument("--up", choices=("default", "x", "y", "z", "auto"), default="default")
    d = Settings()  # one source for the defaults: the panel and the batch script read it too
    a.add_argument("--points", type=int, default=d.n_points, help="surface samples")
    a.add_argument("--seed", type=int, default=d.seed)
    a.add_argument("--temperature", type=float, default=d.temperature)
    a.add_argument("--top-k", type=int, default=d.top_k)
    a.add_argument("--top-p", type=float, default=d.top_p)
    a.add_argument("--max-primitives", type=int, default=d.max_primitives)
    a.add_argument("--quality", choices=QUALITY_MODES, default=d.quality)
    a.add_argument("--attempts", type=int, default=d.attempts,
                   help=f"answers the model makes; the best-fitting one is kept (default {d.attempts})")
    a.add_argument("--no-refine", action="store_true")
    a.add_argument("--refine-strength", type=float, default=d.refine_strength)
    a.add_argument("--detail", type=float, default=d.detail,
                   help=f"0: fewer, bigger blocks ... 1: more, smaller parts (default {d.detail})")
    a.add_argument("--no-symmetry", action="store_true")
    a.add_argument("--no-snap", action="store_true")
    a.add_argument("--no-complete", action="store_true", help="do not add primitives for uncovered parts, split one over several or make plates solid")
    a.add_argument("-j", "--jobs", type=int, default=0, help="parallel processes for several files (0 = CPU count)")
    return ap


def _is_folder(path):
    return bool(path) and (os.path.isdir(path) or path.endswith(("/", os.sep)))


def _same_stems(files):
    """Names of inputs that share a stem (box.ply, box.stl): their outputs keep the suffix
    (box.ply.json, box.stl.json) instead of overwriting each other's box.json."""
    by_stem = {}
    for path in files:
        name = os.path.basename(path)
        by_stem.setdefault(os.path.splitext(name)[0], set()).add(name)
    return {name for names in by_stem.values() if len(names) > 1 for name in names}


def _repeated(files):
    """Input files named more than once: the same outputs, written twice."""
    seen, again = set(), []
    for path in files:
        key = os.path.basename(path)
        if key in seen:
            again.append(path)
        seen.add(key)
    return again


def _usage_error(args, files, many):
    """A one-line problem with the command as a whole (before any file is read), or None."""
    from .core.assembly_io import MESH_FORMATS

    if many and not args.output:
        return "several inputs need -o OUTPUT_FOLDER"
    if many and os.path.exists(args.output) and not os.path.isdir(args.output):
        return f"-o {args.output} is a file; several inputs need an output folder"
    again = _repeated(files) if many else []
    if again:
        return f"two inputs are called {os.path.basename(again[0])}: their outputs would overwrite each other"
    if isinstance(args.glb, str) and not many and os.path.splitext(args.glb)[1].lower() not in MESH_FORMATS:
        return f"--glb {args.glb}: unknown mesh format (use {', '.join(MESH_FORMATS)})"
    if isinstance(args.png, str) and not many and os.path.splitext(args.png)[1].lower() != ".png":
        return f"--png {args.png}: the picture is written as PNG, name it .png"
    from .core.pipeline import InputError

    try:
        _settings(args).check()  # once, not once per file
    except InputError as exc:
        return str(exc)
    return None


def _model_error():
    """The model's one-line problem, or None; loaded once here (forked workers share it)."""
    from .core.engine import WeightsError, load_model

    try:
        load_model()
    except WeightsError as exc:
        return str(exc)
    return None


def main(argv=None):
    args = build_parser().parse_args(argv)
    files = expand_inputs(args.inputs)
    if not files:
        print("error: no mesh files found", file=sys.stderr)
        return 2
    many = len(files) > 1 or any(os.path.isdir(i) for i in args.inputs) or _is_folder(args.output)
    problem = _usage_error(args, files, many) or _model_error()
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        return 2
    if many:
        args.keep_suffix = _same_stems(files)
        try:
            os.makedirs(args.output, exist_ok=True)
        except OSError as exc:
            print(f"error: cannot make the output folder {args.output} ({exc.strerror or exc})", file=sys.stderr)
            return 2
        args.glb = True if args.glb is None else args.glb
        args.png = False if args.png is None else args.png
    elif args.glb is True or args.png is True:
        stem = os.path.splitext(args.output or os.path.basename(files[0]))[0]
        args.glb = stem + ".glb" if args.glb is True else args.glb
        args.png = stem + ".png" if args.png is True else args.png
    jobs = args.jobs or os.cpu_count() or 1
    failed = 0
    try:
        if len(files) > 1 and jobs > 1:
            with _single_threaded_workers(), ProcessPoolExecutor(
                    min(jobs, len(files)), mp_context=multiprocessing.get_context("spawn")) as pool:
                outcomes = pool.map(run_one, files, [args] * len(files), [many] * len(files))
                failed = _report(outcomes)
        else:
            failed = _report(_with_progress(run_one, f, args, many) for f in files)
    except BrokenProcessPool:  # a worker was killed (usually for memory); the rest cannot finish
        print("error: a worker process died (out of memory?); run again with fewer -j jobs", file=sys.stderr)
        return 1
    return 1 if failed else 0


@contextmanager
def _single_threaded_workers():
    """THREAD_VARIABLES set to 1 while the pool runs: spawned workers read them as NumPy
    loads (forked ones would inherit the parent's thread pool, so the pool spawns)."""
    saved = {k: os.environ.get(k) for k in THREAD_VARIABLES}
    os.environ.update(dict.fromkeys(THREAD_VARIABLES, "1"))
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _with_progress(run, path, args, many):
    """run(path, args, many), showing its stage on a terminal's stderr as it goes (a run takes
    seconds, tens of them for a detailed mesh): one line, rewritten, and erased at the end."""
    if not sys.stderr.isatty():
        return run(path, args, many)
    from .core import progress

    width = [0]

    def show(stage):
        if stage is not None:
            line = f"{path}: {progress.LABELS[stage]} ({round(100 * progress.fraction(stage))}%)"
            print(f"\r{line:<{width[0]}}", end="", file=sys.stderr, flush=True)
            width[0] = max(width[0], len(line))

    try:
        with progress.reporting(show):
            return run(path, args, many)
    finally:
        if width[0]:
            print(f"\r{'':<{width[0]}}\r", end="", file=sys.stderr, flush=True)


def _report(outcomes):
    """Print each file's line as soon as it is done (in input order); -> number failed."""
    failed = 0
    for ok, line in outcomes:
        print(line, file=sys.stdout if ok else sys.stderr, flush=True)
        failed += not ok
    return failed
