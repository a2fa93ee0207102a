"""How much of the input's volume an assembly fills: the term that tells a blockout from a shell.

The fit score (fit.py) compares surfaces only, and a tight shell of thin plates over a
rounded shape matches a surface better than a few solid blocks do: a subdivided Suzanne
got 53 plates (volume IoU 0.11) where the answer built from the points alone had 18 solid
parts (0.84).  A person blocks out volume, so the choice between answers (postprocess.py)
also pays for the volume an answer misses or adds.

The input is only surface samples with outward normals, so "inside" is read from them:
a point is inside when it lies behind the nearest sample's normal.  That needs no closed
mesh and no voxels, and thin parts, which the score already handles, weigh little in it.
"""
from __future__ import annotations

import numpy as np

from .fit import nearest

PROBES = 4096  # uniform points in the padded bounding box (IoU std ~0.01)
PAD = 0.05  # of the box's size on each side: parts that reach past the input count as excess


class Solid:
    """The input's inside at ``PROBES`` random points.

    points, normals : (m, 3) outer-surface samples and their outward unit normals
    """

    def __init__(self, points, normals, seed=0, probes=PROBES):
        p = np.asarray(points, dtype=np.float64)
        n = np.asarray(normals, dtype=np.float64)
        lo, hi = p.min(0), p.max(0)
        pad = PAD * float((hi - lo).max())
        rng = np.random.default_rng([seed, 0x501D])
        self.probes = rng.uniform(lo - pad, hi + pad, size=(probes, 3))
        # Normals that point inward everywhere (a mesh wound the other way) would make the
        # outside the solid; the divergence theorem says which way they point on the whole.
        if float(((p - p.mean(0)) * n).sum()) < 0:
            n = -n
        j, _ = nearest(self.probes, p, exact=False)
        self.inside = ((self.probes - p[j]) * n[j]).sum(1) < 0

    def iou(self, assembly) -> float:
        """Volume IoU of the assembly's union with the input, 0..1 (1 for no volume at all)."""
        if len(assembly) == 0:
            return 0.0 if self.inside.any() else 1.0
        filled = assembly.contains(self.probes).any(1)
        union = np.count_nonzero(filled | self.inside)
        return np.count_nonzero(filled & self.inside) / union if union else 1.0
