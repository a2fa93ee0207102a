"""How much of the input's volume an assembly fills: the term that tells a blockout from a shell.

The fit score (fit.py) compares surfaces only, and a tight shell of thin plates over a
rounded shape matches a surface better than a few solid blocks do: a subdivided Suzanne
got 53 plates (volume IoU 0.11) where the answer built from the points alone had 18 solid
parts (0.84).  A person blocks out volume, so the choice between answers (postprocess.py)
also pays for the volume an answer misses or adds.

The input is only surface samples with outward normals, so "inside" is read from them as
the winding number of oriented samples (Barill et al. 2018, "Fast winding numbers for soups
and clouds"): each sample is a patch of area a whose solid angle seen from q is
a (p - q) . n / (4 pi |p - q|^3); the sum is 1 inside a closed surface and 0 outside.  No
closed mesh and no voxels are needed.  Two choices make it hold on 4,096 samples:
- the kernel is softened by ``SOFTEN`` sample spacings (a probe next to one sample would
  otherwise be decided by it alone);
- the area per sample is not estimated: the sum is scaled so that its median at the
  samples themselves is 1/2, the value on the surface.  That also turns round normals wound
  inward (-1/2 there).

The simpler rule it replaced (behind the nearest sample's normal) reads the wedges beyond
every edge as inside (the nearest sample is on the side face while the probe lies past the
end): on the first 60 tuning objects its volume IoU with the true primitives was 0.654 on
average, 17 below 0.6; the winding number's is 0.883, 7 below 0.6 (parts thinner than the
sample spacing, a fence's pickets, remain hard for any reading of 4,096 samples).
"""
from __future__ import annotations

import numpy as np

from .fit import nearest

PROBES = 4096  # uniform points in the padded bounding box (IoU std ~0.01)
PAD = 0.05  # of the box's size on each side: parts that reach past the input count as excess
SOFTEN = 0.5  # the kernel's softening length, in mean sample spacings
CHECKS = 1024  # samples at which the sum is read to scale it (1/2 on the surface)
INWARD_SHARE = 0.75  # of the checked samples: above it, orient_outward turns the normals round
BLOCK = 1024  # queries per block: BLOCK x samples float32 temporaries (16 MB at 4,096)


class Solid:
    """The input's inside at ``PROBES`` random points.

    points, normals : (m, 3) outer-surface samples and their unit normals (outward, or all
        inward: the scaling turns them round)
    """

    def __init__(self, points, normals, seed=0, probes=PROBES):
        p = np.asarray(points, dtype=np.float64)
        n = np.asarray(normals, dtype=np.float64)
        lo, hi = p.min(0), p.max(0)
        pad = PAD * float((hi - lo).max())
        rng = np.random.default_rng([seed, 0x501D])
        self.probes = rng.uniform(lo - pad, hi + pad, size=(probes, 3))
        self.inside = np.zeros(probes, dtype=bool)
        self._read = None  # (points, normals, soften, scale) once the orientation can be read
        if len(p) < 2:
            return
        at_samples, soften = surface_winding(p, n, rng)
        on_surface = float(np.median(at_samples))
        if abs(on_surface) < 1e-9:  # no orientation to read (normals that cancel out)
            return
        self._read = (p, n, soften, 0.5 / on_surface)
        self.inside = self.contains(self.probes)

    def contains(self, queries):
        """(k, 3) -> (k,) bool: which queries are inside the input (none when its normals say nothing)."""
        q = np.asarray(queries, dtype=np.float64).reshape(-1, 3)
        if self._read is None:
            return np.zeros(len(q), dtype=bool)
        p, n, soften, scale = self._read
        return winding(q, p, n, soften) * scale > 0.5

    def iou(self, assembly) -> float:
        """Volume IoU of the assembly's union with the input, 0..1 (1 for no volume at all)."""
        if len(assembly) == 0:
            return 0.0 if self.inside.any() else 1.0
        return mask_iou(assembly.contains(self.probes).any(1), self.inside)


def surface_winding(points, normals, rng):
    """The winding sum at up to CHECKS of the samples themselves, and the softening used.

    Its sign there is the normals' orientation: positive for outward normals, negative for
    inward ones, either for a soup whose faces are wound both ways.  -> (k,), soften
    """
    p = np.asarray(points, dtype=np.float64)
    checks = rng.choice(len(p), min(CHECKS, len(p) - 1), replace=False)
    rest = np.setdiff1d(np.arange(len(p)), checks)
    spacing = float(nearest(p[checks], p[rest], exact=False)[1].mean())
    soften = SOFTEN * max(spacing, 1e-9)
    return winding(p[checks], p, normals, soften), soften


def orient_outward(points, normals, seed=0):
    """The normals, all turned round when they clearly point inward.

    The model was trained on outward normals, and a mesh seen through a mirroring transform
    (an object scaled by -1, which Blender does not rewind) or exported inside out has them
    all inward: the spotted cow gave CD 0.055 and IoU 0.44 that way against 0.048 and 0.53.
    Clearly: the winding sum is negative at more than INWARD_SHARE of the checked samples.
    On the 160 tuning and the 200 test objects that share is at most 0.12, on the 14 real
    meshes at most 0.07 as they are and at least 0.93 inside out; the two ShapeNet soups,
    each face there twice with opposite windings, sit near 0.5 and are left as they are.
    """
    n = np.asarray(normals, dtype=np.float64)
    if len(n) < 2:
        return n
    at_samples, _ = surface_winding(points, n, np.random.default_rng([seed, 0x0E1E]))
    return -n if np.mean(at_samples < 0) > INWARD_SHARE else n


def mask_iou(a, b) -> float:
    """IoU of two boolean masks over the same probes (1 when both are empty)."""
    union = np.count_nonzero(a | b)
    return np.count_nonzero(a & b) / union if union else 1.0


def winding(queries, points, normals, soften):
    """Sum over the samples of (p - q) . n / |p - q|^3 at each query, the kernel softened by
    ``soften`` (|p - q|^2 + soften^2): the winding number times 4 pi / (area per sample).

    (k, 3), (m, 3), (m, 3) -> (k,).  Expanded into products (|p|^2 + |q|^2 - 2 q.p and
    p.n - q.n) so that BLAS does the pairs, in float32 (the sum is thresholded at 1/2).
    """
    c = np.asarray(points, dtype=np.float64).mean(0)  # centred: the expansion cancels less
    p = (np.asarray(points, dtype=np.float64) - c).astype(np.float32)
    n = np.asarray(normals, dtype=np.float32)
    q_all = (np.asarray(queries, dtype=np.float64) - c).astype(np.float32)
    pn, pp = (p * n).sum(1), (p * p).sum(1)
    out = np.empty(len(q_all))
    for i in range(0, len(q_all), BLOCK):
        q = q_all[i : i + BLOCK]
        r2 = pp[None] + (q * q).sum(1)[:, None] - 2.0 * (q @ p.T)
        np.maximum(r2, 0.0, out=r2)
        r2 += np.float32(soften * soften)
        out[i : i + BLOCK] = ((pn[None] - q @ n.T) / (r2 * np.sqrt(r2))).sum(1, dtype=np.float64)
    return out
