"""How long Blender's main thread waits for Python while a click's work runs in its thread.

    .venv/bin/python bench/bench_responsive.py                        # the cow of ../shared/meshes
    .venv/bin/python bench/bench_responsive.py --meshes DIR --names a b

The add-on's worker (core/job.py) holds Python's lock while it computes, and Blender needs
that lock for every Python call of its interface (panel and header draws, the operator's
timer).  This stands in for Blender's main thread: it sleeps 2 ms (Blender's loop, in C, not
holding the lock) and then runs a little Python (a draw), over and over while a job runs,
and prints how much longer than 2 ms each wake-up took: the delay the job adds to each Python
call of the interface.  It also times the job alone, for what the waiting main thread costs it.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from bench_pipeline import mesh_inputs  # noqa: E402

from primitive_anything_addon.core.engine import load_model  # noqa: E402
from primitive_anything_addon.core.job import Job  # noqa: E402
from primitive_anything_addon.core.pipeline import Settings  # noqa: E402

NAP = 0.002


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshes", default=os.path.join(ROOT, "..", "shared", "meshes"))
    ap.add_argument("--names", nargs="+", default=["spot_cow"], help="mesh file stems")
    ap.add_argument("--weights", help="model folder (default: the bundled weights)")
    args = ap.parse_args(argv)
    model = load_model(args.weights)
    inputs = [i for i in mesh_inputs(args.meshes) if i[0] in args.names]
    if not inputs:
        ap.error(f"none of {args.names} in {args.meshes}")
    print("| mesh | job alone | job beside the main thread | main-thread wake-ups | extra wait: median | 99% | max |")
    print("|---|---|---|---|---|---|---|")
    for name, v, f, _ in inputs:
        t = time.perf_counter()
        Job([(name, v, f)], Settings(), model).start().wait()
        alone = time.perf_counter() - t
        t = time.perf_counter()
        job = Job([(name, v, f)], Settings(), model).start()
        waits = []
        while not job.done:
            a = time.perf_counter()
            time.sleep(NAP)
            waits.append(time.perf_counter() - a - NAP)
            sum(range(200))  # a draw's Python work
        beside = time.perf_counter() - t
        w = 1000 * np.array(waits)
        print(f"| {name} | {alone:.2f} s | {beside:.2f} s | {len(w)} | {np.median(w):.2f} ms | "
              f"{np.percentile(w, 99):.2f} ms | {w.max():.1f} ms |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
