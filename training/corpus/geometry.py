"""Exact primitive bounds and a broad-phase version of the core's union-surface sampler.

``sample_union_fast`` gives the same samples as
``primitive_anything_addon.core.sampling.sample_union_surface`` for the same seed (it
draws the same random numbers and applies the same nudge-and-contain rule); it only
skips the (point, primitive) pairs whose bounding boxes cannot meet.  The core tests
every sample against every primitive, which is quadratic: ~100 ms for 144 primitives,
against a corpus budget of a few milliseconds per sample.
"""
from __future__ import annotations

import numpy as np

from primitive_anything_addon.core.primitives import CUBOID, CYLINDER, MIN_SCALE, Assembly, inside_canonical
from primitive_anything_addon.core.sampling import CONTACT_EPS, rng_of, sample_primitives
from primitive_anything_addon.core.sampling import _canonical_samples  # per-primitive surface samples

BOUNDS_PAD = 1e-9  # widen the broad phase a hair so round-off never loses a true pair


def exact_bounds(assembly: Assembly, rotations=None):
    """Tight world-space axis-aligned bounds of each primitive.

    returns lo, hi : (n, 3) float
    A box reaches sum_j |R_ij| s_j along world axis i, an ellipsoid |R_i. * s|, and an
    elliptical cylinder its cap ellipse |(R_i0 s_0, R_i1 s_1)| plus its half-height |R_i2| s_2.
    """
    R = assembly.rotations() if rotations is None else rotations
    A = R * assembly.scale[:, None, :]  # (n, 3, 3) columns = scaled local axes
    box = np.abs(A).sum(-1)
    ell = np.sqrt((A * A).sum(-1))
    cyl = np.sqrt((A[..., :2] ** 2).sum(-1)) + np.abs(A[..., 2])
    k = assembly.kinds[:, None]
    half = np.where(k == CUBOID, box, np.where(k == CYLINDER, cyl, ell))
    return assembly.translation - half, assembly.translation + half


def covered_fast(assembly: Assembly, points, normals, owner, eps=CONTACT_EPS, cache=None):
    """Same answer as core ``covered``: is a sample buried or in coplanar contact?

    cache : optional dict holding 'R', 'lo', 'hi' for the assembly, filled on first use and
    reused across calls on the same assembly.
    """
    if cache is None:
        cache = {}
    if "lo" not in cache:
        if "R" not in cache:
            cache["R"] = assembly.rotations()
        cache["lo"], cache["hi"] = exact_bounds(assembly, cache["R"])
        cache["lo"] -= BOUNDS_PAD
        cache["hi"] += BOUNDS_PAD
    R, lo, hi = cache["R"], cache["lo"], cache["hi"]
    nudged = np.asarray(points) + eps * np.asarray(normals)  # (m, 3)
    # Broad phase, axis by axis so the (m, n) masks stay boolean and small.
    cand = (nudged[:, None, 0] >= lo[None, :, 0]) & (nudged[:, None, 0] <= hi[None, :, 0])
    for a in (1, 2):
        cand &= (nudged[:, None, a] >= lo[None, :, a]) & (nudged[:, None, a] <= hi[None, :, a])
    cand[np.arange(len(nudged)), owner] = False  # a sample never hides itself
    i, j = np.nonzero(cand)
    out = np.zeros(len(nudged), dtype=bool)
    if len(i) == 0:
        return out
    # Narrow phase on the surviving pairs only, the same arithmetic as Assembly.to_local.
    d = nudged[i] - assembly.translation[j]
    q = np.einsum("kji,kj->ki", R[j], d) / np.maximum(assembly.scale[j], MIN_SCALE)
    inside = inside_canonical(q, assembly.kinds[j])
    out[i[inside]] = True
    return out


def sample_union_fast(assembly: Assembly, count, seed=None, eps=CONTACT_EPS):
    """Drop-in for core ``sample_union_surface``: points, normals, owner on the union's outside.

    returns points (count, 3), normals (count, 3), owner (count,) int
    Raises ValueError when nothing of the surface is outside (cannot happen for a
    non-empty assembly, but keeps the core's contract).
    """
    rng = rng_of(seed)
    cache: dict = {}
    kept_p, kept_n, kept_o, total = [], [], [], 0
    batch = int(count * 1.5) + 16
    for _ in range(8):  # the core's loop, round for round, so the random stream matches
        p, n, o = sample_primitives(assembly, batch, rng)
        keep = ~covered_fast(assembly, p, n, o, eps, cache)
        kept_p.append(p[keep]), kept_n.append(n[keep]), kept_o.append(o[keep])
        total += int(keep.sum())
        if total >= count:
            break
        frac = max(total / (batch * len(kept_p)), 0.05)
        batch = int((count - total) / frac * 1.2) + 16
    p, n, o = np.concatenate(kept_p), np.concatenate(kept_n), np.concatenate(kept_o)
    if len(p) == 0:
        raise ValueError("the assembly has no outer surface")
    pick = rng.permutation(len(p))[:count] if len(p) >= count else rng.choice(len(p), count)
    return p[pick], n[pick], o[pick]


def _surface_samples(assembly: Assembly, owner, rng, R):
    """Uniform samples with outward normals on the primitives listed in ``owner`` (m,)."""
    s = np.maximum(assembly.scale[owner], 1e-6)
    q, nc = _canonical_samples(assembly.kinds[owner], s, rng)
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
        cov = covered_fast(assembly, pts, nrm, owner, eps, cache)
        suspects = suspects[cov.reshape(len(suspects), count).all(1)]
        if len(suspects) == 0:
            break
    hidden = np.zeros(len(assembly), dtype=bool)
    hidden[suspects] = True
    return hidden
