"""Everything after decoding, in the order that works: refine, symmetrize, snap.

    from primitive_anything_addon.core.postprocess import postprocess
    assembly, info = postprocess(decoded, points, normals)      # model frame

1. ``detect_mirror`` on the input points (before anything moves);
2. ``refine`` (with pruning and merging) fits the decoded primitives to the points;
3. with a plane: ``symmetrize`` pairs the primitives, then ``refine(mirror=plane)`` polishes
   while keeping the pairs exact.  The symmetric answer is kept unless it fits clearly
   worse than the free one (then the plane was wrong for this abstraction);
4. ``snap_contacts`` closes the small gaps quantization leaves, mirror pairs kept exact.
"""
from __future__ import annotations

import numpy as np

from .canonical import canonicalize
from .fit import score
from .primitives import Assembly
from .refine import refine as refine_assembly
from .snapping import TOLERANCE as SNAP_TOLERANCE
from .snapping import snap_contacts
from .symmetry import detect_mirror, symmetrize

SYMMETRY_SLACK = (1.05, 1e-3)  # keep the symmetric fit if score <= free * a + b


def postprocess(assembly: Assembly, points, normals=None, *, refine=True, symmetry=True, snap=True,
                strength=1.0, snap_tolerance=SNAP_TOLERANCE, prune=True, merge=True, seed=0):
    """Refine, symmetrize and snap a decoded assembly (model frame).

    points, normals : (m, 3) the input's outer-surface samples (normals may be None)
    returns (Assembly, info) with info = {"mirror": plane dict or None, "score": (before,
    after), "primitives": (before, after)}
    """
    points = np.asarray(points, dtype=np.float64)
    before = score(assembly, points, seed) if len(assembly) and len(points) else float("nan")
    a = canonicalize(assembly)
    plane = detect_mirror(points, normals, seed=seed) if symmetry and len(points) else None
    if refine and len(points):
        a = refine_assembly(a, points, normals, strength, seed, prune, merge)
    if plane is not None and len(a):
        sym = symmetrize(a, plane)
        if refine and len(points):
            sym = refine_assembly(sym, points, normals, strength, seed, mirror=plane)
        free, tied = score(a, points, seed), score(sym, points, seed)
        if tied <= free * SYMMETRY_SLACK[0] + SYMMETRY_SLACK[1]:
            a = sym
        else:
            plane = None
    if snap and len(a):
        a = snap_contacts(a, snap_tolerance, mirror=plane)
    after = score(a, points, seed) if len(a) and len(points) else float("nan")
    info = {"mirror": None if plane is None else plane.to_dict(), "score": (before, after),
            "primitives": (len(assembly), len(a))}
    return a, info
