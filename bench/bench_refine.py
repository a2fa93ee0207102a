"""Refinement speed and effect on synthetic cases (no model needed).

    .venv/bin/python bench/bench_refine.py                 # timing + corpus cases
    .venv/bin/python bench/bench_refine.py --cases 32 --augmented

Timing: a 50-primitive assembly, 2048 input points, best of --repeat runs (the machine
is shared, so the best run is the honest one).  Cases: corpus objects (seeds >= 10^7,
never seen in training), perturbed like a decoder's errors (noise on t / r / s, then
quantized to token bins), refined against clean samples of the true object (or the
corpus' augmented samples with --augmented); Chamfer against the truth with 10k points.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from primitive_anything_addon.core.metrics import chamfer  # noqa: E402
from primitive_anything_addon.core.primitives import Assembly  # noqa: E402
from primitive_anything_addon.core.refine import refine  # noqa: E402
from primitive_anything_addon.core.sampling import sample_union_surface  # noqa: E402
from primitive_anything_addon.core.tokenizer import decode, encode  # noqa: E402

TEST_SEED = 10_500_000  # held out from training (data.py) and apart from its validation seeds


def perturbed(a: Assembly, seed, dt=0.015, dr=0.03, ds=0.06):
    """Decoder-like errors: Gaussian noise on every parameter, then token quantization."""
    rng = np.random.default_rng(seed)
    noisy = Assembly(a.kinds, a.translation + rng.normal(0, dt, (len(a), 3)),
                     a.rotation + rng.normal(0, dr, (len(a), 3)), a.scale * np.exp(rng.normal(0, ds, (len(a), 3))))
    return decode(encode(noisy))


def fifty(seed=5):
    rng = np.random.default_rng(seed)
    n = 50
    rot = rng.normal(0, 0.3, (n, 3)) * (rng.random((n, 1)) < 0.4)
    return Assembly(rng.choice(3, n, p=[0.8, 0.15, 0.05]), rng.uniform(-0.6, 0.6, (n, 3)), rot,
                    rng.uniform(0.03, 0.2, (n, 3)))


def time_fifty(repeat):
    truth = fifty()
    pts, nrm, _ = sample_union_surface(truth, 2048, 7)
    start = perturbed(truth, 3, 0.01, 0.03, 0.05)
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = refine(start, pts, nrm)
        times.append(time.perf_counter() - t)
    ref = sample_union_surface(truth, 10_000, 8)[0]
    cd = [chamfer(ref, sample_union_surface(a, 10_000, 9)[0]) for a in (truth, start, out)]
    print(f"50 primitives, 2048 points: best {min(times):.3f} s, median {np.median(times):.3f} s "
          f"over {repeat} runs; {len(start)} -> {len(out)} primitives; "
          f"CD truth {cd[0]:.4f}, start {cd[1]:.4f}, refined {cd[2]:.4f}")


def corpus_cases(count, augmented):
    from training.corpus import make_sample

    rows = []
    print(f"{'seed':>9} {'family':16} {'n':>4} {'n out':>5} {'truth':>7} {'start':>7} {'refined':>7} {'time':>6}")
    for seed in range(TEST_SEED, TEST_SEED + count):
        s = make_sample(seed, n_points=2048)
        truth = decode(s.tokens)
        if augmented:
            pts, nrm = np.asarray(s.points, float), np.asarray(s.normals, float)
        else:
            pts, nrm, _ = sample_union_surface(truth, 2048, 3)
        start = perturbed(truth, seed)
        t = time.perf_counter()
        out = refine(start, pts, nrm)
        dt = time.perf_counter() - t
        ref = sample_union_surface(truth, 10_000, 1)[0]
        cd = [chamfer(ref, sample_union_surface(a, 10_000, 2)[0]) for a in (truth, start, out)]
        rows.append(cd + [dt])
        print(f"{seed:9d} {s.family:16} {len(truth):4d} {len(out):5d} {cd[0]:7.4f} {cd[1]:7.4f} {cd[2]:7.4f} {dt:6.2f}")
    r = np.array(rows)
    gap = (r[:, 2] - r[:, 0]).mean() / max((r[:, 1] - r[:, 0]).mean(), 1e-12)
    print(f"mean: truth {r[:, 0].mean():.4f}, start {r[:, 1].mean():.4f}, refined {r[:, 2].mean():.4f} "
          f"({100 * (1 - gap):.0f}% of the excess over the truth removed); worse than start: "
          f"{int((r[:, 2] > r[:, 1] + 1e-3).sum())} of {len(r)}; mean time {r[:, 3].mean():.2f} s")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cases", type=int, default=16, help="corpus objects (0: timing only)")
    ap.add_argument("--augmented", action="store_true", help="refine against the corpus' augmented points")
    args = ap.parse_args(argv)
    time_fifty(args.repeat)
    if args.cases:
        corpus_cases(args.cases, args.augmented)


if __name__ == "__main__":
    main()
