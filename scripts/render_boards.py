"""The picture of README's boards paragraph: a hollow bookshelf decoded as one box, completed
without the board answer and with it (NumPy renderer; no model, no Blender).

    .venv/bin/python scripts/render_boards.py            # -> docs/images/boards_bookshelf.png
"""
from __future__ import annotations

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests"))

from primitive_anything_addon.core import postprocess as pp  # noqa: E402
from primitive_anything_addon.core.primitives import Assembly  # noqa: E402
from primitive_anything_addon.core.sampling import sample_union_surface  # noqa: E402
from primitive_anything_addon.preview import render_assembly, render_points, side_by_side, write_png  # noqa: E402
from test_boards import bookshelf  # noqa: E402

SIZE = 260


def main():
    points, normals, _ = sample_union_surface(bookshelf(), 4096, 3)
    one_box = Assembly([0], [[0, 0, 0]], [[0, 0, 0]], [[0.5, 0.3, 0.7]])
    pp.BOARDS = False
    without, _ = pp.postprocess(one_box, points, normals)
    pp.BOARDS = True
    with_boards, info = pp.postprocess(one_box, points, normals)
    panels = [render_points(points, normals, size=SIZE), render_assembly(one_box, size=SIZE),
              render_assembly(without, size=SIZE), render_assembly(with_boards, size=SIZE)]
    out = os.path.join(ROOT, "docs", "images", "boards_bookshelf.png")
    write_png(out, side_by_side(panels))
    print(out, f"without boards: {len(without)} primitives, with: {len(with_boards)} ({info['source']})")


if __name__ == "__main__":
    main()
