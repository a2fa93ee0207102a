"""Benchmark the full pipeline on a folder of meshes or on held-out synthetic objects.

    .venv/bin/python bench/bench_pipeline.py                          # 12 corpus objects
    .venv/bin/python bench/bench_pipeline.py --meshes ../shared/meshes
    .venv/bin/python bench/bench_pipeline.py --count 4 --weights /tmp/w --out /tmp/report
    .venv/bin/python bench/bench_pipeline.py --count 200 --images 24 --out reports/benchmark_synthetic
    .venv/bin/python bench/bench_pipeline.py --count 160 --first-seed 10700000 --quality best --no-images
    .venv/bin/python bench/bench_pipeline.py --count 160 --first-seed 10700000 --decoder truth --no-images
    .venv/bin/python bench/bench_pipeline.py --meshes ../shared/meshes --inside-out --no-images
    .venv/bin/python bench/bench_pipeline.py --meshes ../shared/meshes --turn 30 --no-images [--no-square]
    .venv/bin/python bench/bench_pipeline.py --count 160 --first-seed 10700000 --model-only --no-images --jobs 2 --weights W

Methods, each scored in the model frame with metrics.score (DESIGN_NOTES section 2):

    model      the pipeline with refinement, symmetry and snapping off
    refined    the same decoded tokens, then the pipeline's own post-processing
    box        one oriented bounding box of the reference points (the floor)

``--decoder truth`` (synthetic objects only) puts a perfect decoder in the model's place: the
object's own primitives, as the tokenizer quantizes them, are the decoded answer that
post-processing starts from.  "model" is then the truth itself and "refined" what the
pipeline makes of it: how far the post-processing would let a better-trained decoder go.
``--model-only`` skips post-processing (no "refined" rows): the same "model" scores as a full
run's, for 160 tuning objects in under 2 minutes instead of about 25, a training candidate's
first screen.

Synthetic objects come from ``training.corpus.make_sample`` with seeds >= 10_500_000
(never used for training; ``--first-seed 10700000`` gives the tuning objects, on which
weights and settings are chosen); their true primitives are known, so RI / VOI / SC are
reported too.  Meshes given with --meshes are read in place, never copied.

Writes <out>/README.md (tables + one picture per mesh: input, model, refined) and
<out>/results.json (rewritten after every object, so a run cut short keeps what it scored;
``compare_runs.py`` compares two of them); prints the same numbers.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from primitive_anything_addon.core import metrics  # noqa: E402
from primitive_anything_addon.core import normalize, pipeline, postprocess  # noqa: E402
from primitive_anything_addon.core.primitives import Assembly, decompose_matrix  # noqa: E402
from primitive_anything_addon.core.sampling import sample_union_surface  # noqa: E402

TEST_SEED = 10_500_000  # held out from training (data.py) and apart from its validation seeds
TUNING_SEED = 10_700_000  # held out too: weights and settings are chosen on these, not on the test seeds
MESH_SUFFIXES = (".obj", ".glb", ".gltf", ".ply", ".stl", ".off")
METHODS = ("model", "refined", "box")
SHAPE_KEYS = ("chamfer", "emd", "hausdorff", "voxel_iou")
SEG_KEYS = ("rand_index", "variation_of_information", "segmentation_covering")
SHORT = {"chamfer": "CD", "emd": "EMD", "hausdorff": "HD", "voxel_iou": "IoU", "rand_index": "RI",
         "variation_of_information": "VOI", "segmentation_covering": "SC"}
IMAGE_SIZE = 200


# ----------------------------------------------------------------------------- inputs
def synthetic_inputs(count, first_seed=TEST_SEED):
    """(name, vertices, faces, true assembly in the mesh's frame) for held-out corpus objects."""
    from training.corpus import make_sample

    from primitive_anything_addon.core.assembly_io import assembly_to_trimesh
    from primitive_anything_addon.core.tokenizer import decode

    for seed in range(first_seed, first_seed + count):
        s = make_sample(seed, n_points=256)
        truth = decode(s.tokens)
        mesh = assembly_to_trimesh(truth)
        yield f"{seed}_{s.family}", np.asarray(mesh.vertices), np.asarray(mesh.faces), truth


def mesh_inputs(folder):
    import trimesh

    for name in sorted(os.listdir(folder)):
        if not name.lower().endswith(MESH_SUFFIXES):
            continue
        from primitive_anything_addon.core.assembly_io import UP_TO_Z, importer_up

        mesh = trimesh.load(os.path.join(folder, name), force="mesh")
        # Z-up as the CLI and Blender's importers read the file (glTF/OBJ are Y-up); the
        # scores do not depend on it (the model frame's extents are the same), the model does.
        v = np.asarray(mesh.vertices) @ UP_TO_Z[importer_up(name)].T
        yield os.path.splitext(name)[0], v, np.asarray(mesh.faces), None


# ----------------------------------------------------------------------------- methods
def oriented_box(points):
    """One box: trimesh's minimum-volume oriented bounds of the points."""
    import trimesh

    to_origin, extents = trimesh.bounds.oriented_bounds(points)
    M = np.linalg.inv(to_origin) @ np.diag(np.append(np.asarray(extents) / 2.0, 1.0))
    t, r, s = decompose_matrix(M)
    return Assembly([0], [t], [r], [s])


def run_methods(vertices, faces, settings, model, points_ref, details=None, decoded=None, frame=None, refine=True):
    """-> (the model-only pipeline.Result, {method: (assembly, seconds)}); ``details`` receives
    post-processing's info (postprocess_stage); ``decoded`` (model frame), when given, replaces
    the model's answer (``--decoder truth``); ``refine`` False: no "refined" method (``--model-only``).

    frame : 4x4, input coordinates -> the frame the scores are taken in (``points_ref``'s);
        the answers, and the ones ``details`` lists, are mapped into it from the pipeline's own
        (turned square, Settings.square).  None: the pipeline's frame.
    """
    fast = pipeline.Settings(**{**vars(settings), "refine": False, "symmetry": False, "snap": False})
    t = time.perf_counter()
    res = pipeline.abstract_mesh(vertices, faces, fast, model)
    t_model = time.perf_counter() - t
    to_ref = np.eye(4) if frame is None else frame @ np.linalg.inv(res.matrix)
    if decoded is not None:
        res.normalized = decoded.transformed(np.linalg.inv(to_ref))
    out = {"model": (res.normalized.transformed(to_ref), t_model)}
    if refine:
        t = time.perf_counter()
        refined = pipeline.postprocess_stage(res.normalized.copy(), res.points, res.normals, settings, {}, details)
        out["refined"] = (refined.transformed(to_ref), t_model + time.perf_counter() - t)
    if details is not None and "options" in details:
        details["options"] = {k: o.transformed(to_ref) for k, o in details["options"].items()}
    t = time.perf_counter()
    box = oriented_box(points_ref)
    t_box = time.perf_counter() - t
    out["box"] = (box, t_box)
    return res, out


def turned(vertices, truth, degrees):
    """An input and its truth (or None) turned about z by ``degrees``."""
    R = normalize.turn_about_z(np.radians(degrees))
    return normalize.apply(R, vertices), None if truth is None else truth.transformed(R)


def count_within_30(count, true_count):
    """The model issue's count target for one object: 1.0 when within 30% of the truth."""
    return float(abs(count - true_count) <= 0.3 * true_count)


def scores(assembly, ref, truth_points=None, truth_labels=None, seed=0):
    row = metrics.score(ref, assembly, seed=seed)
    if truth_points is not None:
        row.update(metrics.segmentation_scores(truth_points, truth_labels, assembly, seed=seed))
    return row


# ----------------------------------------------------------------------------- report
def picture(path, points, normals, assemblies):
    from primitive_anything_addon.preview import render_assembly, render_points, side_by_side, write_png

    panels = [render_points(points, normals, size=IMAGE_SIZE)]
    panels += [render_assembly(a, size=IMAGE_SIZE) for a in assemblies]
    write_png(path, side_by_side(panels))


def fmt(v):
    return f"{v:.4f}" if abs(v) < 10 else f"{v:.2f}"


def table(rows, keys, methods):
    head = "| mesh | method | " + " | ".join(SHORT.get(k, k) for k in keys) + " | primitives | time (s) |"
    lines = [head, "|" + "---|" * (len(keys) + 4)]
    for name, by_method in rows:
        for m in methods:
            r = by_method[m]
            vals = " | ".join(fmt(r[k]) if k in r else "–" for k in keys)
            lines.append(f"| {name} | {m} | {vals} | {r['primitives']} | {r['seconds']:.2f} |")
    return "\n".join(lines)


def averages(rows, keys, methods):
    counted = all("count_within_30" in r[m] for _, r in rows for m in methods)
    extra = " count within 30% |" if counted else ""
    lines = ["| method | " + " | ".join(SHORT.get(k, k) for k in keys) + " | primitives |" + extra + " time mean / median (s) |",
             "|" + "---|" * (len(keys) + 3 + bool(counted))]
    for m in methods:
        vals = [np.mean([r[m][k] for _, r in rows if k in r[m]]) for k in keys]
        prim = np.mean([r[m]["primitives"] for _, r in rows])
        sec = [r[m]["seconds"] for _, r in rows]
        share = f" {100 * np.mean([r[m]['count_within_30'] for _, r in rows]):.0f}% |" if counted else ""
        lines.append(f"| {m} | " + " | ".join(fmt(v) for v in vals) + f" | {prim:.1f} |{share} {np.mean(sec):.2f} / {np.median(sec):.2f} |")
    return "\n".join(lines)


def write_report(out, rows, source, settings, keys, device, pictured, methods=METHODS):
    body = [
        "# Pipeline benchmark",
        "",
        f"Inputs: {source}. Command: `.venv/bin/python bench/bench_pipeline.py {' '.join(sys.argv[1:])}`.",
        f"Settings: {json.dumps(vars(settings))}. Machine: {device}.",
        "",
        "Scores in the model frame (bounding box centred, longest side 1.6) against 10,000 visible-surface",
        "points of the input mesh: CD (Chamfer, both directions summed), EMD (1,000 points), HD (Hausdorff),",
        "IoU (surface voxels, 32^3); lower is better except IoU, RI, SC. With 10k samples a perfect answer",
        "scores CD ~ 0.02 (sampling floor). Time: model = sampling + decoding; refined = model + post-processing",
        "(refinement, symmetry, coverage completion, fusion, snapping); box = fitting the box. Count within 30%: share of",
        "objects whose primitive count is within 30% of the true count.",
        "",
        "## Averages",
        "",
        averages(rows, keys, methods),
        "",
        "## Per mesh",
        "",
        table(rows, keys, methods),
        "",
    ]
    if pictured:
        shown = " | ".join(m for m in methods if m != "box")
        body += [f"## Pictures (input: visible-surface samples | {shown})", "",
                 f"The first {pictured} of {len(rows)} inputs." if pictured < len(rows) else "", ""]
        body += [f"**{name}**\n\n![{name}](images/{name}.png)\n" for name, _ in rows[:pictured]]
    with open(os.path.join(out, "README.md"), "w", encoding="utf-8") as fh:
        fh.write("\n".join(body))


# ----------------------------------------------------------------------------- main
def settings_of(args):
    return pipeline.Settings(n_points=args.points, seed=args.seed, detail=args.detail, quality=args.quality,
                             attempts=args.attempts, max_primitives=args.max_primitives,
                             complete=not getattr(args, "no_complete", False), square=not getattr(args, "no_square", False))


def evaluate(item, args, draw=True):
    """Score every method on one input; returns (name, {method: scores})."""
    from primitive_anything_addon.core.engine import load_model

    name, v, f, truth = item
    if args.turn:  # as the input might stand in a scene: turned about the vertical
        v, truth = turned(v, truth, args.turn)
    pipeline.COUNT_PRICE, pipeline.COUNT_CAP = args.count_price, not args.no_count_cap
    postprocess.VOLUME_WEIGHT = args.volume_weight
    model = load_model(args.weights)  # cached per process
    settings = settings_of(args)
    v, f, M = pipeline.prepare_mesh(v, f)
    vm = normalize.apply(M, v)
    ref, ref_normals = metrics.visible_surface_points(vm, f, metrics.N_SAMPLES, seed=args.seed)
    tp = tl = None
    if truth is not None:
        tp, _, tl = sample_union_surface(truth.transformed(M), metrics.N_SAMPLES, args.seed)
    details = {}
    # --inside-out: the pipeline reads every face wound the other way (an object mirrored by
    # its transform, an export with flipped normals); the reference stays the input's own.
    res, results = run_methods(v, f[:, ::-1] if args.inside_out else f, settings, model, ref, details,
                               decoded=truth.transformed(M) if args.decoder == "truth" else None, frame=M,
                               refine=not args.model_only)
    by_method = {}
    for m, (a, sec) in results.items():
        by_method[m] = {**scores(a, ref, tp, tl, args.seed), "primitives": len(a), "seconds": sec}
        if truth is not None:  # the target: a count within 30% of the truth
            by_method[m]["count_within_30"] = count_within_30(len(a), len(truth))
            by_method[m]["true_primitives"] = len(truth)
    if "refined" in by_method:
        by_method["refined"]["source"] = details.get("source")  # which answer post-processing kept
    print(name, " ".join(f"{m}: CD {r['chamfer']:.4f} IoU {r['voxel_iou']:.3f} n={r['primitives']} "
                         f"{r['seconds']:.1f}s" for m, r in by_method.items()), flush=True)
    if draw:
        picture(os.path.join(args.out, "images", f"{name}.png"), ref, ref_normals,
                [results[m][0] for m in ("model", "refined") if m in results])
    return name, by_method


def save_results(out, rows):
    """results.json after every object: a run killed halfway (sessions end) still leaves what it scored."""
    path = os.path.join(out, "results.json")
    with open(path + ".part", "w", encoding="utf-8") as fh:
        json.dump({name: r for name, r in rows}, fh, indent=1)
    os.replace(path + ".part", path)


def _evaluate_star(work):
    return evaluate(*work)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshes", help="folder of meshes (default: synthetic held-out corpus objects)")
    ap.add_argument("--count", type=int, default=12, help="synthetic objects")
    ap.add_argument("--first-seed", type=int, default=TEST_SEED,
                    help=f"first synthetic seed (default {TEST_SEED}, the test objects; choose weights and "
                         f"settings on {TUNING_SEED}.., the tuning objects)")
    ap.add_argument("--weights", help="model folder (default: the bundled weights)")
    ap.add_argument("--count-price", type=float, nargs=2, metavar=("N0", "BETA"), default=pipeline.COUNT_PRICE,
                    help="price per part x (N0 / n) ** BETA for a decoded answer of n > N0 parts (pipeline.COUNT_PRICE; BETA 0: one price)")
    ap.add_argument("--no-count-cap", action="store_true",
                    help="parts beyond the decoder's count pay the lowered price too (pipeline.COUNT_CAP off)")
    ap.add_argument("--volume-weight", type=float, default=postprocess.VOLUME_WEIGHT,
                    help="weight of the volume an answer misses or adds in the choice (postprocess.VOLUME_WEIGHT; 0: off)")
    ap.add_argument("--out", default=os.path.join(ROOT, "reports", "benchmark"))
    ap.add_argument("--points", type=int, default=pipeline.Settings.n_points)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--detail", type=float, default=pipeline.Settings.detail, help="refinement's Detail setting")
    ap.add_argument("--quality", choices=pipeline.QUALITY_MODES, default=pipeline.Settings.quality,
                    help="decoding: fast, or best of several candidates per step")
    ap.add_argument("--attempts", type=int, default=pipeline.Settings.attempts, help="whole answers decoded, the best-fitting kept")
    ap.add_argument("--max-primitives", type=int, default=pipeline.Settings.max_primitives,
                    help="upper bound on the decoded and refined answers (the add-on's Max Primitives)")
    ap.add_argument("--no-square", action="store_true",
                    help="read an object turned about the vertical as it lies (Settings.square off)")
    ap.add_argument("--no-complete", action="store_true",
                    help="Fill Missed Parts off: refinement, symmetry and snapping only (a quick draft)")
    ap.add_argument("--inside-out", action="store_true",
                    help="abstract each input with every face wound the other way (normals inward), scored against the input as it is")
    ap.add_argument("--turn", type=float, default=0.0, metavar="DEGREES",
                    help="turn every input (and its truth) about the vertical first, as an object might stand in a scene")
    ap.add_argument("--decoder", choices=("model", "truth"), default="model",
                    help="truth: start post-processing from the true primitives (a perfect decoder; synthetic only)")
    ap.add_argument("--model-only", action="store_true",
                    help="the decoder's answer alone, no post-processing (no 'refined' rows): a candidate's quick screen")
    ap.add_argument("--images", type=int, help="pictures of the first N inputs only (default: all)")
    ap.add_argument("--no-images", action="store_true", help="no pictures (as --images 0)")
    ap.add_argument("--jobs", type=int, default=1, help="inputs scored in parallel processes (times are per process)")
    args = ap.parse_args(argv)
    if args.decoder == "truth" and args.meshes:
        ap.error("--decoder truth needs synthetic objects (their true primitives), not --meshes")
    settings = settings_of(args)
    os.makedirs(os.path.join(args.out, "images"), exist_ok=True)
    inputs = list(mesh_inputs(args.meshes) if args.meshes else synthetic_inputs(args.count, args.first_seed))
    source = f"meshes in `{args.meshes}`" if args.meshes else \
        f"{args.count} synthetic objects (training.corpus.make_sample, seeds {args.first_seed}..)"
    if args.decoder == "truth":
        source += "; decoder: the true primitives (a perfect decoder), so 'model' is the truth itself"
    if args.turn:
        source += f"; each turned {args.turn:g} degrees about the vertical"
    if args.inside_out:
        source += "; read inside out (every face wound the other way), scored against the inputs as they are"
    keys = SHAPE_KEYS if args.meshes else SHAPE_KEYS + SEG_KEYS
    if args.jobs > 1:
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core per process, fair timings
    pictured = 0 if args.no_images else len(inputs) if args.images is None else min(args.images, len(inputs))
    work = [(item, args, k < pictured) for k, item in enumerate(inputs)]
    rows = []
    with ProcessPoolExecutor(args.jobs) if args.jobs > 1 else contextlib.nullcontext() as pool:
        for row in pool.map(_evaluate_star, work, chunksize=1) if pool else map(_evaluate_star, work):
            rows.append(row)
            save_results(args.out, rows)
    device = f"{os.cpu_count()} CPU cores, NumPy inference, {args.jobs} process(es)"
    methods = tuple(m for m in METHODS if not (args.model_only and m == "refined"))
    write_report(args.out, rows, source, settings, keys, device, pictured, methods)
    print()
    print(averages(rows, keys, methods))


if __name__ == "__main__":
    main()
