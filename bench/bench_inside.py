"""How well volume.Solid reads an input's inside from its samples, against the truth.

    .venv/bin/python bench/bench_inside.py                       # first 60 tuning objects
    .venv/bin/python bench/bench_inside.py --count 200 --first-seed 10500000 --rule nearest

For each synthetic object the samples are drawn and subsampled as the pipeline draws them
for the choice (pipeline.input_samples, then refine.subsample), a Solid is built from them,
and its inside at the Solid's own probes is compared with the union of the object's true
primitives there: volume IoU per object, then mean, median, min and how many fall below 0.6.
``--soften`` tries another softening of the winding kernel; ``--rule nearest`` scores the
rule the winding number replaced (inside when behind the nearest sample's normal) at the
same probes.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_pipeline import TUNING_SEED, synthetic_inputs  # noqa: E402

from primitive_anything_addon.core import pipeline, volume  # noqa: E402
from primitive_anything_addon.core.fit import nearest  # noqa: E402
from primitive_anything_addon.core.refine import subsample  # noqa: E402


def nearest_rule(solid, points, normals):
    """The previous rule: behind the nearest sample's normal (normals turned round by the
    divergence sum's sign when they point inward on the whole)."""
    if float(((points - points.mean(0)) * normals).sum()) < 0:
        normals = -normals
    j, _ = nearest(solid.probes, points, exact=False)
    return ((solid.probes - points[j]) * normals[j]).sum(1) < 0


def evaluate(count, first_seed, rule="winding"):
    """(name, volume IoU with the truth, seconds for the rule) for each synthetic object."""
    settings = pipeline.Settings()
    for name, v, f, truth in synthetic_inputs(count, first_seed):
        points, normals, M = pipeline.input_samples(v, f, settings)
        few, few_normals = subsample(points, normals, settings.seed)
        t = time.perf_counter()
        solid = volume.Solid(few, few_normals, settings.seed)
        inside = solid.inside
        if rule == "nearest":
            t = time.perf_counter()
            inside = nearest_rule(solid, few, few_normals)
        seconds = time.perf_counter() - t  # the rule's own time
        true_inside = truth.transformed(M).contains(solid.probes).any(1)
        yield name, volume.mask_iou(inside, true_inside), seconds


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--count", type=int, default=60)
    ap.add_argument("--first-seed", type=int, default=TUNING_SEED)
    ap.add_argument("--rule", choices=("winding", "nearest"), default="winding")
    ap.add_argument("--soften", type=float, default=volume.SOFTEN, help="the winding kernel's softening, in spacings")
    args = ap.parse_args(argv)
    volume.SOFTEN = args.soften
    scores, seconds = [], []
    for name, score, t in evaluate(args.count, args.first_seed, args.rule):
        scores.append(score)
        seconds.append(t)
        print(f"{name:32s} IoU {score:.3f}  {t:.3f} s", flush=True)
    s = np.array(scores)
    print(f"{args.rule}: {len(s)} objects, volume IoU mean {s.mean():.3f} median {np.median(s):.3f} "
          f"min {s.min():.3f}, {np.count_nonzero(s < 0.6)} below 0.6; median {np.median(seconds):.3f} s per inside")

if __name__ == "__main__":
    main()
