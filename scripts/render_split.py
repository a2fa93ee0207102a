"""The picture of README's splitting paragraph: tuning objects (synthetic, never trained on)
where the bundled model's answer has a primitive over several parts, without splitting and with it.

    .venv/bin/python scripts/render_split.py            # -> docs/images/split.png
"""
from __future__ import annotations

import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from bench.bench_pipeline import synthetic_inputs  # noqa: E402
from primitive_anything_addon.core import metrics, normalize, pipeline  # noqa: E402
from primitive_anything_addon.core import postprocess as pp  # noqa: E402
from primitive_anything_addon.core.engine import load_model  # noqa: E402
from primitive_anything_addon.preview import render_assembly, render_points, side_by_side, write_png  # noqa: E402

SEEDS = (10_700_076, 10_700_122, 10_700_027)  # a chair, an aeroplane, a cabinet (tuning objects)
SIZE = 220


def main():
    model, rows = load_model(), []
    for seed in SEEDS:
        name, v, f, truth = next(synthetic_inputs(1, seed))
        v, f, M = pipeline.prepare_mesh(v, f)
        ref, rn = metrics.visible_surface_points(normalize.apply(M, v), f, 4096, seed=0)
        panels = [render_points(ref, rn, size=SIZE), render_assembly(truth.transformed(M), size=SIZE)]
        for on in (False, True):
            pp.SPLIT = on
            a = pipeline.abstract_mesh(v, f, pipeline.Settings(), model).normalized
            panels.append(render_assembly(a, size=SIZE))
            print(name, "with" if on else "without", f"splitting: {len(a)} primitives ({len(truth)} true)")
        rows.append(side_by_side(panels))
    pp.SPLIT = True
    out = os.path.join(ROOT, "docs", "images", "split.png")
    write_png(out, np.concatenate(rows, axis=0))
    print(out)


if __name__ == "__main__":
    main()
