"""Buried-part detection for the corpus: which primitives have no outer surface.

Built on the core's union sampler pieces (``core.sampling.covered`` with its broad phase,
``canonical_samples``), so the corpus and the add-on agree on what "outside" means.
"""
from __future__ import annotations

import numpy as np

from primitive_anything_addon.core.primitives import Assembly
from primitive_anything_addon.core.sampling import CONTACT_EPS, canonical_samples, covered, rng_of


def _surface_samples(assembly: Assembly, owner, rng, R):
    """Uniform samples with outward normals on the primitives listed in ``owner`` (m,)."""
    s = np.maximum(assembly.scale[owner], 1e-6)
    q, nc = canonical_samples(assembly.kinds[owner], s, rng)
    pts = np.einsum("mij,mj->mi", R[owner], q * s) + assembly.translation[owner]
    nrm = np.einsum("mij,mj->mi", R[owner], nc / s)
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
    return pts, nrm


def hidden_primitives(assembly: Assembly, seed=None, probe=8, per=32, eps=CONTACT_EPS):
    """Mask of primitives with no outer surface: all of ``per`` samples on each covered.

    A part buried in others carries a token the point cloud cannot show, so the corpus
    drops it.  With 32 samples a part is kept whenever more than a few percent of its
    surface is outside; smaller visible slivers may be dropped, which changes the union
    by less than that sliver.  A first round of ``probe`` samples clears most parts
    cheaply: one uncovered sample proves a part visible.
    """
    rng = rng_of(seed)
    cache: dict = {}
    cache["R"] = R = assembly.rotations()
    suspects = np.arange(len(assembly))
    for count in (probe, per):
        owner = np.repeat(suspects, count)
        pts, nrm = _surface_samples(assembly, owner, rng, R)
        cov = covered(assembly, pts, nrm, owner, eps, cache)
        suspects = suspects[cov.reshape(len(suspects), count).all(1)]
        if len(suspects) == 0:
            break
    hidden = np.zeros(len(assembly), dtype=bool)
    hidden[suspects] = True
    return hidden
