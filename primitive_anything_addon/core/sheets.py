"""Sheets: primitives flattened to no thickness, dropped unless the input needs them.

    from primitive_anything_addon.core.sheets import drop_sheets
    a, dropped = drop_sheets(a, points, normals, mirror=plane, cost=cost)     # model frame

The fit scores surfaces, not volumes, so Levenberg-Marquardt may flatten a primitive to the
scale floor (refine.SCALE_RANGE): a film over a neighbour's face that makes up for a
millimetre of misfit, a disc on a bottle's shoulder.  No true part of the corpus is that thin
(its thinnest half-extent is 0.0039 in the model frame), and in Blender such a film
flickers on the face it lies on.  Pruning would drop one that is worth less than its price,
but the steps after it polish without pruning (symmetry, a change of kind, fusion), and
the decoded parts kept whole are never pruned.  So every answer's sheets pay ``PRICE``
primitives' price once more before the choice, and the kept answer's after its last steps;
the rest takes a few steps to close up.  A sheet that carries
a thin part of the input alone (a glass pane, a sign) is worth far more than that.
"""
from __future__ import annotations

import numpy as np

from .complete import mirror_groups, prune_groups
from .refine import GAP_GUARD, POLISH_ITERATIONS, optimize
from .symmetry import mirror_partners

THIN = 0.0025  # model frame: a half-extent below this is a sheet (the scale floor is 0.001)
PRICE = 1.0  # what a sheet must be worth to stay, in primitives (10 lost RI on the tuning objects)


def sheets(a):
    """(n,) bool: which primitives are sheets."""
    return a.scale.min(1) < THIN if len(a) else np.zeros(0, dtype=bool)


def drop_sheets(a, points, normals=None, *, mirror=None, cost=0.0, seed=0):
    """``a`` without the sheets not worth ``PRICE`` times ``cost`` each.  -> (assembly, dropped)

    points : (m, 3) the input's outer-surface samples (callers pass at most refine.MAX_POINTS)
    mirror : symmetry.Mirror or None; ``a`` is then exactly symmetric and stays so
    cost : what one primitive is worth in score (a float: dropping never adds parts)
    """
    thin = np.flatnonzero(sheets(a))
    if len(thin) == 0 or len(a) < 2 or len(points) == 0:
        return a, 0
    partner = np.full(len(a), -1) if mirror is None else mirror_partners(a, mirror)
    groups = mirror_groups(partner, thin)
    kept = prune_groups(a, points, groups, -np.inf, seed, PRICE * cost, guard=GAP_GUARD)
    dropped = len(a) - len(kept)
    if dropped:
        keep = None if mirror is None else (mirror, mirror_partners(kept, mirror))
        kept, _ = optimize(kept, points, normals, POLISH_ITERATIONS, seed, keep)
    return kept, dropped
