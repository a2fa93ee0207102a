"""How much a right history helps the decoder: free decoding against decoding that continues the truth.

    .venv/bin/python bench/bench_history.py              # the first 60 tuning objects, half the truth given
    .venv/bin/python bench/bench_history.py --share 0.25 --json /tmp/history.json

Training is teacher-forced: the trunk always reads the true primitives so far.  At inference it
reads its own, and a misplaced part early on may mislead every later step (exposure bias).  For
each held-out corpus object (tuning seeds by default, as bench_pipeline.py's --first-seed 10700000)
this decodes greedily twice from the same samples: once freely, once with the first ``--share`` of
the object's true token rows forced (quantized, in the tokenizer's order) and the rest decoded.
It reports, for both, the primitive count against the truth and how far the later parts lie from
the input.  The count is reported three ways: the whole count within 30%; the count after the first
k parts (k the forced ones) within 30% of the truth's after its first k; and the runs to the limit.
The distance is the mean from samples on each part after the first k to the nearest input sample,
with the share of parts within ``PLACED``; the truth's own parts give the floor.  If the
continuation of a true history is much better than free decoding, the gain is in a decoder that
reads its own answers more faithfully (scheduled sampling: training.train --own-history).  If not,
the decoder misreads the shape.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from bench_pipeline import count_within_30, synthetic_inputs  # noqa: E402

from primitive_anything_addon.core import engine, pipeline, tokenizer  # noqa: E402
from primitive_anything_addon.core.decoding import DecodeOptions  # noqa: E402
from primitive_anything_addon.core.fit import nearest  # noqa: E402
from primitive_anything_addon.core.sampling import sample_primitives  # noqa: E402

TUNING_SEED = 10_700_000
PART_SAMPLES = 200  # surface samples per part for its distance to the input
PLACED = 0.03  # model frame: a part this close to the input on average is in place (the floor is ~0.02)


def continue_rows(model, points, normals, forced, max_primitives):
    """Greedy decoding that starts from the token rows ``forced`` -> (n, 10) rows, forced first.

    Uncached (the trunk re-reads the whole sequence each step): slow, but the engine's cached
    decoder stays as it is, and this is a measurement."""
    rows = [np.asarray(r, dtype=np.int64) for r in forced]
    options, rng = DecodeOptions(), np.random.default_rng(0)
    while len(rows) < max_primitives:
        f = model.features(points, normals, np.array(rows, dtype=np.int64).reshape(-1, 10))[-1]
        if rows and model.eos_probability(f) > 0.5:
            break
        rows.append(model.sample_row(f, options, rng))
    return np.array(rows, dtype=np.int64).reshape(-1, 10)


def part_distances(rows, points, seed=0):
    """Mean distance from each decoded part's surface to the nearest input sample -> (n,)."""
    a = tokenizer.decode(rows)
    return np.array([nearest(sample_primitives(a.subset([i]), PART_SAMPLES, seed)[0], points)[1].mean()
                     for i in range(len(a))])


def measure(model, vertices, faces, truth, share, max_primitives, seed=0):
    """One object -> dict of counts and part distances, free and forced."""
    points, normals, M = pipeline.input_samples(vertices, faces, pipeline.Settings(seed=seed))
    sub = pipeline.decoder_samples(points, model, seed)
    p, n = points[sub], normals[sub]
    true_rows = tokenizer.encode(truth.transformed(M))
    k = int(round(share * len(true_rows)))
    free = model.generate(p, n, DecodeOptions(max_primitives=max_primitives))
    forced = continue_rows(model, p, n, true_rows[:k], max_primitives)
    row = {"true": len(true_rows), "forced_rows": k}
    for name, rows in (("free", free), ("forced", forced), ("truth", true_rows)):
        row[name] = len(rows)
        row[f"{name}_within_30"] = count_within_30(len(rows), len(true_rows))
        # what follows the first k parts, against what follows them in the truth: the forced
        # prefix alone cannot put a count within 30%, and free decoding is judged the same way
        row[f"{name}_later_within_30"] = count_within_30(max(0, len(rows) - k), len(true_rows) - k)
        row[f"{name}_at_limit"] = float(len(rows) >= max_primitives)
        d = part_distances(rows[k:], points)
        row[f"{name}_distance"] = float(d.mean()) if len(d) else float("nan")
        row[f"{name}_placed"] = float((d < PLACED).mean()) if len(d) else float("nan")
    return row


def summary(rows):
    keys = ["true", "free", "forced"] + [f"{m}_{k}" for k in ("within_30", "later_within_30", "at_limit", "distance", "placed")
                                         for m in ("free", "forced")] + ["truth_distance", "truth_placed"]
    return {k: float(np.nanmean([r[k] for r in rows.values()])) for k in keys}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=60, help="corpus objects (those with fewer than --min-parts are skipped)")
    ap.add_argument("--first-seed", type=int, default=TUNING_SEED)
    ap.add_argument("--share", type=float, default=0.5, help="fraction of the true rows forced (0 to 1)")
    ap.add_argument("--min-parts", type=int, default=8, help="skip objects with fewer true parts")
    ap.add_argument("--max-primitives", type=int, default=pipeline.Settings.max_primitives)
    ap.add_argument("--weights", help="model folder (default: the bundled weights)")
    ap.add_argument("--json", help="write every object's row and the means here")
    args = ap.parse_args(argv)
    if not 0 <= args.share <= 1:
        ap.error("--share must be between 0 and 1")

    model = engine.load_model(args.weights)
    rows, t = {}, time.perf_counter()
    for name, v, f, truth in synthetic_inputs(args.count, args.first_seed):
        if not args.min_parts <= len(truth) <= args.max_primitives:
            continue
        r = rows[name] = measure(model, v, f, truth, args.share, args.max_primitives)
        print(f"{name:28s} true {r['true']:3d} | free {r['free']:3d} parts, {r['free_distance']:.4f} away"
              f" | forced {r['forced_rows']:3d} + {r['forced'] - r['forced_rows']:3d} parts, {r['forced_distance']:.4f} away",
              flush=True)
    if not rows:
        sys.exit("no object had between --min-parts and --max-primitives true parts")
    s = summary(rows)
    print(f"\n{len(rows)} objects, {args.share:.0%} of the truth forced, {time.perf_counter() - t:.0f} s")
    print("| decoding | primitives | count within 30% | parts after the first k within 30% | runs to the limit |"
          " distance of those parts to the input | share of them in place |")
    print("|---|---|---|---|---|---|---|")
    for label, m in (("free (greedy)", "free"), (f"the truth's first {args.share:.0%}, then greedy", "forced")):
        print(f"| {label} | {s[m]:.1f} | {s[m + '_within_30']:.0%} | {s[m + '_later_within_30']:.0%} |"
              f" {s[m + '_at_limit']:.0%} | {s[m + '_distance']:.4f} | {s[m + '_placed']:.0%} |")
    print(f"| the truth | {s['true']:.1f} | 100% | 100% | – | {s['truth_distance']:.4f} | {s['truth_placed']:.0%} |")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"args": vars(args), "means": s, "objects": rows}, fh, indent=1)
    return s


if __name__ == "__main__":
    main()
