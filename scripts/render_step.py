"""The pictures of README's splitting, solidifying and rows paragraphs: inputs where one post-processing
step changes the answer, without the step and with it.

    .venv/bin/python scripts/render_step.py split        # -> docs/images/split.png
    .venv/bin/python scripts/render_step.py solidify     # -> docs/images/solidify.png
    .venv/bin/python scripts/render_step.py rows         # -> docs/images/rows.png
    .venv/bin/python scripts/render_step.py volume       # -> docs/images/volume.png

Synthetic objects (tuning or test seeds, never trained on) come with their truth; real meshes (evaluation only,
from ../shared/meshes) without.
"""
from __future__ import annotations

import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from bench.bench_pipeline import mesh_inputs, synthetic_inputs  # noqa: E402
from primitive_anything_addon.core import metrics, normalize, pipeline  # noqa: E402
from primitive_anything_addon.core import postprocess as pp  # noqa: E402
from primitive_anything_addon.core.engine import load_model  # noqa: E402
from primitive_anything_addon.preview import render_assembly, render_points, side_by_side, write_png  # noqa: E402

MESHES = os.path.join(os.path.dirname(ROOT), "shared", "meshes")
# step -> (postprocess flag, inputs: tuning seeds or real mesh names)
STEPS = {
    "split": ("SPLIT", (10_700_076, 10_700_122, 10_700_027)),  # a chair, an aeroplane, a cabinet
    "solidify": ("SOLIDIFY", ("chair_blockmesh_modern", 10_700_034, 10_700_030)),  # an armchair, a robot, a drum kit
    "rows": ("ROWS", (10_500_161, 10_500_175)),  # open stairs, a train (test objects)
    "volume": ("VOLUME", ("table_blockmesh_square", "chair_lowpoly_01")),  # real meshes: a table, a chair
}
SIZE = 220


def load(item):
    """-> (name, vertices, faces, truth Assembly or None)"""
    if isinstance(item, str):
        return next(x for x in mesh_inputs(MESHES) if x[0] == item)
    return next(synthetic_inputs(1, item))


def main(argv=None):
    step = (argv or sys.argv[1:] or ["split"])[0]
    flag, items = STEPS[step]
    model, rows = load_model(), []
    for item in items:
        name, v, f, truth = load(item)
        v, f, M = pipeline.prepare_mesh(v, f)
        ref, rn = metrics.visible_surface_points(normalize.apply(M, v), f, 4096, seed=0)
        panels = [render_points(ref, rn, size=SIZE)]
        if truth is not None:
            panels.append(render_assembly(truth.transformed(M), size=SIZE))
        for on in (False, True):
            setattr(pp, flag, on)
            a = pipeline.abstract_mesh(v, f, pipeline.Settings(), model).normalized
            panels.append(render_assembly(a, size=SIZE))
            print(name, "with" if on else "without", f"{step}: {len(a)} primitives",
                  "" if truth is None else f"({len(truth)} true)")
        if truth is None:  # the truth's column left blank, so the rows line up
            panels.insert(1, np.ones_like(panels[0]))
        rows.append(side_by_side(panels))
    setattr(pp, flag, True)
    out = os.path.join(ROOT, "docs", "images", f"{step}.png")
    write_png(out, np.concatenate(rows, axis=0))
    print(out)


if __name__ == "__main__":
    main()
