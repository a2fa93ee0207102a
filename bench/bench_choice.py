"""Is the choice between answers, or the answers themselves, what limits the result?

    .venv/bin/python bench/bench_choice.py --count 60                     # tuning objects
    .venv/bin/python bench/bench_choice.py --count 60 --weights runs/candidate_7
    .venv/bin/python bench/bench_choice.py --count 160 --jobs 2 --json /tmp/choice.json   # every answer's rows

Post-processing builds up to five answers (postprocess.py: the decoded one refined, the same
completed, one from the points alone, one from the boards, the decoded parts kept whole) and
keeps the one with the least score + cost x count + gap (the whole answer at a lower price).
For synthetic objects (their true primitives known) this prints, per answer, how often it
is kept and its mean scores, then the kept answer against two oracles that see the truth:
the answer with the best Chamfer and the one with the best segmentation covering.  When the
kept answer is close to the oracles, a better choice cannot help: only better answers can (a
better model, or a better geometric pass).

Objects default to the tuning seeds (10,700,000+), where weights and settings are chosen.
"""
from __future__ import annotations

import argparse
import collections
import json
import os
import sys

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from bench.bench_pipeline import TUNING_SEED, count_within_30, run_methods, synthetic_inputs  # noqa: E402
from primitive_anything_addon.core import metrics, normalize, pipeline  # noqa: E402
from primitive_anything_addon.core.sampling import sample_union_surface  # noqa: E402

KEYS = ("chamfer", "hausdorff", "voxel_iou", "rand_index", "segmentation_covering")


def answers(item, args):
    """-> (name, kept source, {source: scores}) for one object."""
    from primitive_anything_addon.core.engine import load_model

    name, v, f, truth = item
    model = load_model(args.weights)
    settings = pipeline.Settings(seed=args.seed, detail=args.detail)
    v, f, M = pipeline.prepare_mesh(v, f)
    ref, _ = metrics.visible_surface_points(normalize.apply(M, v), f, metrics.N_SAMPLES, seed=args.seed)
    tp, _, tl = sample_union_surface(truth.transformed(M), metrics.N_SAMPLES, args.seed)
    info = {}
    _, methods = run_methods(v, f, settings, model, ref, details=info, frame=M)
    kept = methods["refined"][0]
    # The kept answer may differ from its option: completion's additions get their change of kind.
    options = {**info["options"], "kept": kept}
    rows = {}
    for source, a in options.items():
        if len(a):
            r = metrics.score(ref, a, seed=args.seed)
            r.update(metrics.segmentation_scores(tp, tl, a, seed=args.seed))
            rows[source] = {**{k: float(x) for k, x in r.items()}, "primitives": len(a),
                            "within_30": count_within_30(len(a), len(truth)),
                            "worth": float(info["worth"].get(source, np.nan))}
    print(name, info["source"], " ".join(f"{s}: n={r['primitives']} CD {r['chamfer']:.4f} SC "
                                         f"{r['segmentation_covering']:.2f}" for s, r in rows.items()), flush=True)
    return name, info["source"], rows


def _answers_star(work):
    return answers(*work)


def summary(results):
    def line(label, rs):
        print(f"{label:22s} " + " ".join(f"{k[:9]} {np.mean([r[k] for r in rs]):.4f}" for k in KEYS)
              + f" primitives {np.mean([r['primitives'] for r in rs]):5.1f}"
              + f" within 30% {np.mean([r['within_30'] for r in rs]):.0%}")

    kept = collections.Counter(source for _, source, _ in results)
    print(f"\n{len(results)} objects; answers kept: " + ", ".join(f"{s} {n}" for s, n in kept.most_common()))
    for source in ("decoded", "completed", "scratch", "boards", "whole"):
        rs = [rows[source] for _, _, rows in results if source in rows]
        if rs:
            line(f"{source} ({len(rs)} built)", rs)
    line("kept", [rows["kept"] for _, _, rows in results])
    candidates = [[r for s, r in rows.items() if s != "kept"] for _, _, rows in results]
    line("oracle: best CD", [min(c, key=lambda r: r["chamfer"]) for c in candidates])
    line("oracle: best SC", [max(c, key=lambda r: r["segmentation_covering"]) for c in candidates])
    line("oracle: best RI", [max(c, key=lambda r: r["rand_index"]) for c in candidates])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=60, help="synthetic objects")
    ap.add_argument("--first-seed", type=int, default=TUNING_SEED)
    ap.add_argument("--weights", help="model folder (default: the bundled weights)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--detail", type=float, default=pipeline.Settings.detail)
    ap.add_argument("--jobs", type=int, default=1, help="objects in parallel processes")
    ap.add_argument("--json", help="also write every answer's scores, worth and count here")
    args = ap.parse_args(argv)
    work = [(item, args) for item in synthetic_inputs(args.count, args.first_seed)]
    if args.jobs > 1:
        from concurrent.futures import ProcessPoolExecutor

        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
        with ProcessPoolExecutor(args.jobs) as pool:
            results = list(pool.map(_answers_star, work, chunksize=1))
    else:
        results = [answers(*w) for w in work]
    summary(results)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({name: {"kept": source, "answers": rows} for name, source, rows in results}, fh, indent=1)


if __name__ == "__main__":
    main()
