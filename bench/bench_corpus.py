"""Corpus throughput on one core: samples per second including surface sampling.

    .venv/bin/python bench/bench_corpus.py --count 1000 --n-points 1024

Runs single-process with BLAS/OpenMP threads pinned to one, so the number is per core.
Prints wall-clock and CPU-time rates (they differ when other work shares the machine)
and the split between building an object and sampling/augmenting its points.
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from anywhere

from training.corpus import make_object, make_sample  # noqa: E402
from training.corpus.stream import sample_seed  # noqa: E402


def timed(fn, seeds):
    wall, cpu = time.perf_counter(), time.process_time()
    per = []
    for s in seeds:
        t = time.perf_counter()
        fn(s)
        per.append(time.perf_counter() - t)
    return time.perf_counter() - wall, time.process_time() - cpu, np.array(per)


def main():
    ap = argparse.ArgumentParser(description="corpus samples/s on one core")
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--n-points", type=int, default=1024)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    seeds = [sample_seed(a.seed, i) for i in range(a.count)]
    make_sample(seeds[0], a.n_points)  # warm imports and caches
    obj_rngs = lambda s: make_object(np.random.default_rng(s).spawn(2)[0])  # noqa: E731
    ow, oc, _ = timed(obj_rngs, seeds)
    sw, sc, per = timed(lambda s: make_sample(s, a.n_points), seeds)
    print(f"make_sample x{a.count} (n_points={a.n_points}, one core)")
    print(f"  wall: {a.count / sw:7.1f} samples/s   ({sw / a.count * 1e3:.2f} ms/sample)")
    print(f"  cpu:  {a.count / sc:7.1f} samples/s   ({sc / a.count * 1e3:.2f} ms/sample)")
    print(f"  object (build, pose, clean, tokens): {oc / a.count * 1e3:.2f} ms;"
          f" points (union sampling, augmentation): {(sc - oc) / a.count * 1e3:.2f} ms")
    q = np.percentile(per * 1e3, [50, 90, 99, 100])
    print(f"  per-sample wall ms: p50 {q[0]:.2f}  p90 {q[1]:.2f}  p99 {q[2]:.2f}  max {q[3]:.2f}")
    print(f"samples/s: {a.count / sc:.1f}")


if __name__ == "__main__":
    main()
