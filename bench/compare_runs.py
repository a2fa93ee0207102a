"""Compare two bench_pipeline runs object by object: is the candidate's difference more than noise?

    .venv/bin/python bench/bench_pipeline.py --count 160 --first-seed 10700000 --no-images --jobs 2 --out /tmp/a
    .venv/bin/python bench/bench_pipeline.py ... --weights W --out /tmp/b     # the same objects, a candidate
    .venv/bin/python bench/compare_runs.py /tmp/a/results.json /tmp/b/results.json
    .venv/bin/python bench/compare_runs.py /tmp/a/results.json /tmp/b/results.json --method model --json diff.json

The bundling rule (docs/experiments.md) compares means over 160 tuning objects, and its margins
(RI or SC "not worse", CD at most 0.0003 worse) are smaller than what a different draw of objects
moves them.  Both runs score the same objects, so the per-object differences say more than the two
means: this prints, per score, the mean difference B - A, a paired bootstrap 95% interval for it
(objects resampled, the same draw for every score), and on how many objects B is better or worse
by more than a small margin.  Only objects present in both runs are compared.
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from bench_pipeline import SHORT

# score -> (+1 if higher is better, 0 if neither; margin below which an object counts as a tie)
SENSE = {"chamfer": (-1, 0.0005), "hausdorff": (-1, 0.002), "voxel_iou": (+1, 0.005), "rand_index": (+1, 0.005),
         "segmentation_covering": (+1, 0.005), "count_within_30": (+1, 0.5), "primitives": (0, 0.5)}
NAMES = {**SHORT, "count_within_30": "within 30%", "primitives": "primitives"}
SCORES = {key: (NAMES[key], sense, margin) for key, (sense, margin) in SENSE.items()}


def load(path, method):
    with open(path) as fh:
        runs = json.load(fh)
    return {name: r[method] for name, r in runs.items() if method in r}


def compare(a, b, draws=4000, seed=0):
    """Rows (key, short, mean A, mean B, diff, low, high, better, worse) over the shared objects."""
    names = sorted(set(a) & set(b))
    if not names:
        raise ValueError("the two runs share no objects")
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, len(names), size=(draws, len(names)))
    rows = []
    for key, (short, sense, margin) in SCORES.items():
        if not all(key in a[n] and key in b[n] for n in names):
            continue
        va = np.array([a[n][key] for n in names], dtype=float)
        vb = np.array([b[n][key] for n in names], dtype=float)
        d = vb - va
        boot = d[picks].mean(1)
        low, high = np.percentile(boot, [2.5, 97.5])
        gain = d * sense  # > 0 where B is better; unused for the number of primitives (sense 0)
        rows.append(dict(key=key, short=short, a=va.mean(), b=vb.mean(), diff=d.mean(), low=low, high=high,
                         better=int((gain > margin).sum()) if sense else None,
                         worse=int((gain < -margin).sum()) if sense else None))
    return names, rows


def verdict(row):
    """'better' / 'worse' where the interval excludes zero ('more' / 'fewer' for the number of primitives), else 'noise'."""
    sense = SCORES[row["key"]][1]
    if row["low"] <= 0.0 <= row["high"]:
        return "noise"
    up = row["low"] > 0.0
    if not sense:
        return "more" if up else "fewer"
    return "better" if up == (sense > 0) else "worse"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("baseline", help="results.json of the run compared against (A)")
    ap.add_argument("candidate", help="results.json of the candidate (B)")
    ap.add_argument("--method", default="refined", help="which answer of each object: refined, model or box")
    ap.add_argument("--draws", type=int, default=4000, help="bootstrap resamples")
    ap.add_argument("--json", help="also write the rows here")
    args = ap.parse_args(argv)
    try:
        a, b = load(args.baseline, args.method), load(args.candidate, args.method)
        names, rows = compare(a, b, draws=args.draws)
    except (OSError, ValueError, KeyError) as exc:
        print(f"compare_runs: {exc}", file=sys.stderr)
        return 2
    print(f"{len(names)} objects in both runs ({len(a)} in A, {len(b)} in B), method {args.method!r}")
    print(f"{'score':<11} {'A':>8} {'B':>8} {'B - A':>9}  {'95% interval':>21}  {'B better':>8} {'B worse':>7}  verdict")
    for r in rows:
        counts = f"{r['better']:>8} {r['worse']:>7}" if r["better"] is not None else f"{'':>8} {'':>7}"
        print(f"{r['short']:<11} {r['a']:8.4f} {r['b']:8.4f} {r['diff']:+9.4f}  [{r['low']:+9.4f}, {r['high']:+9.4f}]  {counts}  {verdict(r)}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"objects": len(names), "method": args.method, "rows": rows}, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
