"""The pictures of README's splitting, solidifying and rows paragraphs: inputs where one post-processing
step changes the answer, without the step and with it.

    .venv/bin/python scripts/render_step.py split        # -> docs/images/split.png
    .venv/bin/python scripts/render_step.py solidify     # -> docs/images/solidify.png
    .venv/bin/python scripts/render_step.py rows         # -> docs/images/rows.png
    .venv/bin/python scripts/render_step.py volume       # -> docs/images/volume.png
    .venv/bin/python scripts/render_step.py shell        # -> docs/images/shell.png
    .venv/bin/python scripts/render_step.py square       # -> docs/images/square.png
    .venv/bin/python scripts/render_step.py sheets       # -> docs/images/sheets.png
    .venv/bin/python scripts/render_step.py rings        # -> docs/images/rings.png

Synthetic objects (tuning or test seeds, never trained on) come with their truth; real meshes (evaluation only,
from ../shared/meshes, as they are or turned about the vertical) and the shapes made here (a cone, a pyramid, an L, rings) without.
"""
from __future__ import annotations

import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from bench.bench_pipeline import mesh_inputs, synthetic_inputs, turned  # noqa: E402
from primitive_anything_addon.core import complete, metrics, normalize, pipeline  # noqa: E402
from primitive_anything_addon.core import postprocess as pp  # noqa: E402
from primitive_anything_addon.core.engine import load_model  # noqa: E402
from primitive_anything_addon.preview import render_assembly, render_points, side_by_side, write_png  # noqa: E402

MESHES = os.path.join(os.path.dirname(ROOT), "shared", "meshes")
# step -> (postprocess flag or Settings field, inputs: tuning seeds, real mesh names, (name, degrees turned about z))
STEPS = {
    "split": ("SPLIT", (10_700_076, 10_700_122, 10_700_027)),  # a chair, an aeroplane, a cabinet
    "solidify": ("SOLIDIFY", ("chair_blockmesh_modern", 10_700_034, 10_700_030)),  # an armchair, a robot, a drum kit
    "rows": ("ROWS", (10_500_161, 10_500_175)),  # open stairs, a train (test objects)
    "volume": ("VOLUME", ("table_blockmesh_square", "chair_lowpoly_01")),  # real meshes: a table, a chair
    "shell": ("SHELL", ("cone", "pyramid")),  # sloped faces, made here
    "square": ("square", (("bookshelf_blockmesh", 30.0), ("bin_drake", 30.0), ("stool_polyhaven", 30.0))),  # real meshes, turned
    "sheets": ("SHEETS", ("ell", "bottle_fuze", "chair_shapenet_high")),  # an L made here, two real meshes
    "rings": ("RINGS", ("torus", "tyre", "mug")),  # made here
}
SETTINGS = {"square"}  # steps that are a pipeline.Settings field, on or off; the others are postprocess flags
OFF = {"SHELL": None}  # a flag's value with its step off (the others are booleans)
MODULE = {"RINGS": complete}  # flags of another module than postprocess
ON = {flag: getattr(MODULE.get(flag, pp), flag) for flag, _ in STEPS.values() if flag not in SETTINGS}


MADE_HERE = {  # shapes none of the inputs has, Z-up: name -> trimesh mesh
    "cone": lambda trimesh: trimesh.creation.cone(0.5, 1.0, sections=48),
    "pyramid": lambda trimesh: trimesh.convex.convex_hull([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0], [0, 0, 1.4]]),
    "torus": lambda trimesh: trimesh.creation.torus(1.0, 0.25),
    "tyre": lambda trimesh: trimesh.creation.torus(1.0, 0.2).apply_transform(
        trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0))),  # standing
    "mug": lambda trimesh: trimesh.util.concatenate([  # an open cup, its floor and a ring for a handle
        trimesh.creation.annulus(0.4, 0.5, 1.0, sections=48),
        trimesh.creation.cylinder(0.5, 0.05, sections=48).apply_translation((0, 0, -0.475)),
        trimesh.creation.torus(0.3, 0.06).apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))
        .apply_translation((0.75, 0, 0))]),
    "ell": lambda trimesh: trimesh.util.concatenate([trimesh.creation.box((1.0, 0.2, 0.2)),  # two bars, one standing
                                                     trimesh.creation.box((0.2, 0.2, 1.0), trimesh.transformations.translation_matrix((0.4, 0, 0.6)))]),
}


def made_here(name):
    import trimesh

    mesh = MADE_HERE[name](trimesh)
    return name, np.asarray(mesh.vertices), np.asarray(mesh.faces), None
SIZE = 220


def load(item):
    """-> (name, vertices, faces, truth Assembly or None)"""
    if item in MADE_HERE:
        return made_here(item)
    if isinstance(item, str):
        return next(x for x in mesh_inputs(MESHES) if x[0] == item)
    if isinstance(item, tuple):  # a real mesh turned about the vertical, as it might stand in a scene
        name, v, f, truth = load(item[0])
        v, truth = turned(v, truth, item[1])
        return f"{name} turned {item[1]:g} degrees", v, f, truth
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
            if flag in SETTINGS:
                settings = pipeline.Settings(**{flag: on})
            else:
                settings = pipeline.Settings()
                setattr(MODULE.get(flag, pp), flag, ON[flag] if on else OFF.get(flag, False))
            a = pipeline.abstract_mesh(v, f, settings, model).assembly.transformed(M)
            panels.append(render_assembly(a, size=SIZE))
            print(name, "with" if on else "without", f"{step}: {len(a)} primitives",
                  "" if truth is None else f"({len(truth)} true)")
        if truth is None:  # the truth's column left blank, so the rows line up
            panels.insert(1, np.ones_like(panels[0]))
        rows.append(side_by_side(panels))
    if flag not in SETTINGS:
        setattr(MODULE.get(flag, pp), flag, ON[flag])
    out = os.path.join(ROOT, "docs", "images", f"{step}.png")
    write_png(out, np.concatenate(rows, axis=0))
    print(out)


if __name__ == "__main__":
    main()
