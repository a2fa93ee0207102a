"""Time NumPy inference alone: point sampling plus the decoding attempts, one object at a time.

    .venv/bin/python bench/bench_inference.py                      # the first 40 test objects
    .venv/bin/python bench/bench_inference.py --count 200 --tokens /tmp/tokens.npz
    .venv/bin/python bench/bench_inference.py --compare /tmp/tokens.npz   # same answers as before?

This is the model issue's speed target (median <= 0.5 s per object, sampling included): the
pipeline with refinement, symmetry and snapping off, on held-out corpus objects (seeds 10,500,000..,
as bench_pipeline.py) or on a folder of meshes.  Each object is run once untimed first: the
first call loads the weights, and every later object would find them loaded.

--tokens saves every object's kept tokens; --compare checks a later run against such a file,
so an engine change can show that it decodes the very same answers.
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

from primitive_anything_addon.core import engine, pipeline  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshes", help="folder of meshes (default: synthetic held-out corpus objects)")
    ap.add_argument("--count", type=int, default=40, help="synthetic objects")
    ap.add_argument("--first-seed", type=int, default=TEST_SEED)
    ap.add_argument("--weights", help="model folder (default: the bundled weights)")
    ap.add_argument("--attempts", type=int, default=pipeline.Settings.attempts, help="whole answers decoded, the best-fitting kept")
    ap.add_argument("--repeat", type=int, default=1, help="timed runs per object (the fastest is kept)")
    ap.add_argument("--tokens", help="save each object's kept tokens here (.npz)")
    ap.add_argument("--compare", help="check the kept tokens against a file saved with --tokens")
    args = ap.parse_args(argv)

    model = engine.load_model(args.weights)
    settings = pipeline.Settings(refine=False, symmetry=False, snap=False, attempts=args.attempts)
    inputs = list(mesh_inputs(args.meshes) if args.meshes else synthetic_inputs(args.count, args.first_seed))
    pipeline.abstract_mesh(inputs[0][1], inputs[0][2], settings, model)  # warm: weights loaded, BLAS started
    totals, parts, tokens = [], {"sampling": [], "model": []}, {}
    for name, v, f, _ in inputs:
        best = None
        for _ in range(max(1, args.repeat)):
            t = time.perf_counter()
            res = pipeline.abstract_mesh(v, f, settings, model)
            dt = time.perf_counter() - t
            if best is None or dt < best[0]:
                best = (dt, res)
        totals.append(best[0])
        for key in parts:
            parts[key].append(best[1].timings[key])
        tokens[name] = best[1].tokens
    t = np.array(totals)
    print(f"{len(t)} objects, {settings.attempts} attempts each, {os.cpu_count()} CPU cores, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}")
    print(f"per object: median {np.median(t):.3f} s, mean {t.mean():.3f} s, max {t.max():.3f} s")
    for key, vals in parts.items():
        print(f"  {key}: median {np.median(vals):.3f} s, mean {np.mean(vals):.3f} s")
    if args.tokens:
        np.savez_compressed(args.tokens, **tokens)
    if args.compare:
        with np.load(args.compare) as old:
            same = [name for name in tokens if name in old.files and np.array_equal(old[name], tokens[name])]
            missing = [name for name in tokens if name not in old.files]
        print(f"same tokens as {args.compare}: {len(same)} of {len(tokens) - len(missing)}"
              + (f" ({len(missing)} not in the file)" if missing else ""))
        return 0 if len(same) == len(tokens) - len(missing) else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
