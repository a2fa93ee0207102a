"""Where the time of one abstraction goes, stage by stage (core/progress.py's stages).

    .venv/bin/python bench/bench_stages.py --meshes ../shared/meshes
    .venv/bin/python bench/bench_stages.py --count 24            # held-out corpus objects
    .venv/bin/python bench/bench_stages.py --meshes ../shared/meshes --count 24 --write

For each input the default pipeline runs once (after one untimed warm-up run) with a
progress listener that notes when each stage starts.  The table gives, per stage, the
median share of a run's time spent before it starts, and the median seconds spent in it:
the first column is what core/progress.py's STAGES holds for the progress bar.  --write
prints the STAGES dict to paste there.  It also gives how often the listener is called
(every score evaluation) and the longest time between two calls: how long Esc can take.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from bench_pipeline import TEST_SEED, mesh_inputs, synthetic_inputs  # noqa: E402

from primitive_anything_addon.core import engine, pipeline, progress  # noqa: E402


def timed_run(v, f, settings, model):
    """-> ({stage: start time from 0}, total seconds, listener calls, longest time between calls)."""
    starts, calls, last, gap = {}, [0], [0.0], [0.0]
    t0 = time.perf_counter()

    def listen(stage):
        now = time.perf_counter() - t0
        calls[0] += 1
        gap[0], last[0] = max(gap[0], now - last[0]), now
        if stage is not None and stage not in starts:
            starts[stage] = now

    with progress.reporting(listen):
        pipeline.abstract_mesh(v, f, settings, model)
    total = time.perf_counter() - t0
    return starts, total, calls[0], max(gap[0], total - last[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshes", help="folder of meshes")
    ap.add_argument("--count", type=int, default=0, help="held-out corpus objects too (seeds from --first-seed)")
    ap.add_argument("--first-seed", type=int, default=TEST_SEED)
    ap.add_argument("--weights", help="model folder (default: the bundled weights)")
    ap.add_argument("--write", action="store_true", help="print the STAGES dict for core/progress.py")
    args = ap.parse_args(argv)
    inputs = list(mesh_inputs(args.meshes)) if args.meshes else []
    inputs += list(synthetic_inputs(args.count, args.first_seed)) if args.count else []
    if not inputs:
        ap.error("give --meshes and/or --count")
    model = engine.load_model(args.weights)
    settings = pipeline.Settings()
    pipeline.abstract_mesh(inputs[0][1], inputs[0][2], settings, model)
    names = list(progress.STAGES)
    share = {s: [] for s in names}
    spent = {s: [] for s in names}
    totals, rates, gaps = [], [], []
    for name, v, f, _ in inputs:
        starts, total, calls, gap = timed_run(v, f, settings, model)
        totals.append(total)
        rates.append(calls / total)
        gaps.append(gap)
        order = sorted(starts, key=starts.get)
        for i, s in enumerate(order):
            end = starts[order[i + 1]] if i + 1 < len(order) else total
            share[s].append(starts[s] / total)
            spent[s].append(end - starts[s])
        print(f"{name:32s} {total:6.2f} s  " + "  ".join(f"{s} {starts[s]:.2f}" for s in order), flush=True)
    print(f"\n{len(inputs)} inputs, median {np.median(totals):.2f} s; the listener is called {np.median(rates):.0f} "
          f"times/s (median), at most {max(gaps):.3f} s apart (how long a cancel can wait)")
    print("| stage | runs entering it | median share of the run before it starts | median seconds in it |")
    print("|---|---|---|---|")
    for s in names:
        if share[s]:
            print(f"| {s} | {len(share[s])} | {np.median(share[s]):.3f} | {np.median(spent[s]):.2f} |")
    if args.write:
        body = ",\n".join(f'    "{s}": {round(float(np.median(share[s])), 3) if share[s] else 0.0}' for s in names)
        print("STAGES = {\n" + body + ",\n}")


if __name__ == "__main__":
    main()
