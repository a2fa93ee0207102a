"""The picture of README's change-of-kind paragraph: real meshes (made by others, evaluation
only: ../shared/meshes) with the bundled model, refined without the change of kind and with it.

    .venv/bin/python scripts/render_kinds.py            # -> docs/images/kinds_real.png
"""
from __future__ import annotations

import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from bench.bench_pipeline import mesh_inputs  # noqa: E402
from primitive_anything_addon.core import metrics, normalize, pipeline  # noqa: E402
from primitive_anything_addon.core import postprocess as pp  # noqa: E402
from primitive_anything_addon.core.engine import load_model  # noqa: E402
from primitive_anything_addon.preview import render_assembly, render_points, side_by_side, write_png  # noqa: E402

MESHES = os.path.join(ROOT, "..", "shared", "meshes")
NAMES = ("table_blockmesh_square", "bottle_fuze")
SIZE = 220


def main():
    model, rows = load_model(), []
    for name, v, f, _ in mesh_inputs(MESHES):
        if name not in NAMES:
            continue
        v, f, M = pipeline.prepare_mesh(v, f)
        ref, rn = metrics.visible_surface_points(normalize.apply(M, v), f, 4096, seed=0)
        panels = [render_points(ref, rn, size=SIZE)]
        for switch in (False, True):
            pp.SWITCH = switch
            # Detail 0.5: the default when the README's caption was written
            a = pipeline.abstract_mesh(v, f, pipeline.Settings(detail=0.5), model).assembly.transformed(M)
            panels.append(render_assembly(a, size=SIZE))
            print(name, "with" if switch else "without", f"{len(a)} primitives, kinds {list(a.kinds)}")
        rows.append(side_by_side(panels))
    out = os.path.join(ROOT, "docs", "images", "kinds_real.png")
    write_png(out, np.concatenate(rows, axis=0))
    print(out)


if __name__ == "__main__":
    main()
