"""Mirror symmetry: find a mirror plane of the input, make an assembly respect it exactly.

The paper lists "asymmetric results for symmetric objects" among its limitations.  Here:

    plane = detect_mirror(points, normals)        # Mirror or None
    if plane is not None:
        assembly = symmetrize(assembly, plane)    # pairs are exact mirror images

A reflection of a primitive is again a primitive of the same kind: the canonical shapes
are symmetric under flipping any local axis, so F R diag(s) (F the reflection, det -1)
equals (F R D) diag(s) on the shape for a sign flip D, and F R D is a proper rotation.
``Assembly.transformed`` folds the flip in this way.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from . import progress
from .canonical import SYMMETRY_GROUPS, _permuted_scale, canonicalize
from .distance import support
from .fit import nearest
from .primitives import CYLINDER, Assembly, matrix_to_euler

MIRROR_RATIO = 1.25  # accept when the mirrored cloud is this close to the original, in
#                      units of the cloud's own mean nearest-neighbour spacing (exact: ~1.0)
OUTLIER_SPACING = 3.0  # ... and at most OUTLIER_FRACTION of the mirrored points are farther
OUTLIER_FRACTION = 0.01  # than this many spacings (exact: ~0.001; a moved part: > 0.02)
ICP_STEPS = 6  # plane refinement steps per candidate
ICP_GAIN = 0.01  # a refinement step must lower the error by this fraction
PAIR_COST = 0.6  # mirror partners differ by less than this, relative to their size
SELF_TURN = np.radians(20.0)  # a lone primitive on the plane is turned at most this much
MAX_POINTS = 2048  # larger clouds are subsampled: detection needs shape, not density


@dataclass(frozen=True)
class Mirror:
    """The plane normal . x = offset (unit normal) and the reflection through it."""

    normal: np.ndarray
    offset: float

    def matrix(self):
        """4x4 reflection: x -> x - 2 (n . x - d) n."""
        n = np.asarray(self.normal, dtype=np.float64)
        M = np.eye(4)
        M[:3, :3] -= 2.0 * np.outer(n, n)
        M[:3, 3] = 2.0 * self.offset * n
        return M

    def reflect(self, points):
        p = np.asarray(points, dtype=np.float64)
        return p - 2.0 * (p @ self.normal - self.offset)[:, None] * self.normal

    def to_dict(self):
        return {"normal": [float(v) for v in self.normal], "offset": float(self.offset)}


# ----------------------------------------------------------------------------- detection
def mirror_error(points, plane: Mirror):
    """Mean distance from each mirrored point to the cloud (equal to the reverse direction)."""
    progress.check()
    _, d = nearest(plane.reflect(points), points)
    return float(d.mean())


def spacing(points):
    """Mean distance from each point to its nearest other point: the cloud's noise scale."""
    p = np.asarray(points, dtype=np.float64)
    pp = (p * p).sum(1)
    d2min = np.empty(len(p))
    for i in range(0, len(p), 1024):
        d2 = pp[i : i + 1024, None] + pp[None] - 2.0 * p[i : i + 1024] @ p.T  # (b, m)
        d2[np.arange(len(d2)), np.arange(i, i + len(d2))] = np.inf
        d2min[i : i + 1024] = d2.min(1)
    return float(np.sqrt(np.maximum(d2min, 0.0)).mean())


def _improve(points, plane: Mirror, steps=ICP_STEPS):
    """Mirror-ICP: partners p, q = nearest(reflect(p)) give midpoints on the plane and
    differences along its normal; refit both while that clearly lowers the error."""
    best, err = plane, mirror_error(points, plane)
    for _ in range(steps):
        progress.check()
        idx, _ = nearest(best.reflect(points), points)
        diff = points - points[idx]
        keep = np.linalg.norm(diff, axis=1) > 1e-9
        if keep.sum() < 3:
            break
        # Partners differ along the normal: the dominant direction of the differences.
        _, vecs = np.linalg.eigh(diff[keep].T @ diff[keep])
        n = vecs[:, -1] * (1.0 if vecs[:, -1] @ best.normal >= 0 else -1.0)
        mid = 0.5 * (points + points[idx])
        cand = Mirror(n, float(np.median(mid @ n)))
        e = mirror_error(points, cand)
        if e >= (1.0 - ICP_GAIN) * err:  # noise-level gains would tilt exact planes
            break
        best, err = cand, e
    return best, err


def candidate_planes(points):
    """x = c, y = c, z = c and the principal planes, through the centroid and the box centre."""
    p = np.asarray(points, dtype=np.float64)
    centroid, centre = p.mean(0), (p.min(0) + p.max(0)) / 2
    _, vecs = np.linalg.eigh(np.cov((p - centroid).T))
    normals = [np.eye(3)[0], np.eye(3)[1], np.eye(3)[2]]
    for v in vecs.T:
        if max(abs(v @ n) for n in normals) < np.cos(np.radians(5.0)):
            normals.append(v)
    return [Mirror(n, float(n @ c)) for n in normals for c in (centroid, centre)]


def detect_mirror(points, normals=None, ratio=MIRROR_RATIO, seed=0):
    """The best mirror plane of a point cloud, or None when none is convincing.

    points : (m, 3) float;  normals : accepted for API symmetry, not needed
    Candidates (``candidate_planes``) are scored by ``mirror_error``, the best few refined
    by mirror-ICP.  A plane is accepted when the mirrored cloud's mean distance to the
    original is at most ``ratio`` times the cloud's own nearest-neighbour spacing (an
    exactly symmetric surface, sampled independently, gives about 1.0) and almost no
    mirrored point is far off (a small part out of place shows up there first).
    returns Mirror or None
    """
    del normals
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(p) < 16:
        return None
    if len(p) > MAX_POINTS:
        p = p[np.random.default_rng(seed).choice(len(p), MAX_POINTS, replace=False)]
    noise = spacing(p)
    scored = sorted(((mirror_error(p, c), i, c) for i, c in enumerate(candidate_planes(p))), key=lambda x: x[:2])
    best = None
    for _, _, cand in scored[:4]:  # refine the most promising few
        plane, err = _improve(p, cand)
        if best is None or err < best[0]:
            best = (err, plane)
    err, plane = best
    _, d = nearest(plane.reflect(p), p)
    if err <= ratio * noise and np.mean(d > OUTLIER_SPACING * noise) <= OUTLIER_FRACTION:
        return plane
    return None


# ----------------------------------------------------------------------------- symmetrize
def reflect(assembly: Assembly, plane: Mirror) -> Assembly:
    """Every primitive's mirror image, each a proper primitive of the same kind."""
    return assembly.transformed(plane.matrix())


def _full_group(kind):
    """Signed permutations mapping the canonical shape onto itself (reflections included)."""
    out = []
    for perm in itertools.permutations(range(3)):
        if kind == CYLINDER and perm[2] != 2:
            continue
        for signs in itertools.product((1.0, -1.0), repeat=3):
            G = np.zeros((3, 3))
            G[perm, range(3)] = signs
            out.append(G)
    return np.array(out)


FULL_GROUPS = {k: _full_group(k) for k in SYMMETRY_GROUPS}


def _linear(a: Assembly):
    return a.rotations() * a.scale[:, None, :]  # (n, 3, 3) R diag(s)


def pair_costs(a: Assembly, b: Assembly):
    """Dissimilarity of every primitive of a with every primitive of b, up to symmetry.

    (|t_a - t_b| + min_G |L_a - L_b G|_F) / size, size = mean of |s_a| and |s_b|;
    inf across kinds.  -> (n_a, n_b)
    """
    La, Lb = _linear(a), _linear(b)
    cost = np.full((len(a), len(b)), np.inf)
    size = 0.5 * (np.linalg.norm(a.scale, axis=1)[:, None] + np.linalg.norm(b.scale, axis=1)[None])
    for kind, G in FULL_GROUPS.items():
        ia, ib = np.flatnonzero(a.kinds == kind), np.flatnonzero(b.kinds == kind)
        if len(ia) == 0 or len(ib) == 0:
            continue
        LbG = np.einsum("nij,gjk->ngik", Lb[ib], G)  # (nb, g, 3, 3)
        diff = La[ia][:, None, None] - LbG[None]  # (na, nb, g, 3, 3)
        shape = np.sqrt((diff ** 2).sum((-1, -2))).min(-1)
        shift = np.linalg.norm(a.translation[ia][:, None] - b.translation[ib][None], axis=-1)
        cost[np.ix_(ia, ib)] = (shape + shift) / size[np.ix_(ia, ib)]
    return cost


def asymmetry(assembly: Assembly, plane: Mirror):
    """Largest distance (4x4 matrix entries) from a primitive's mirror image to the nearest
    primitive of its kind, over its shape's symmetries.  0 for an exactly symmetric assembly."""
    if len(assembly) == 0:
        return 0.0
    F = plane.matrix()
    M = assembly.matrices()
    worst = 0.0
    for i in range(len(assembly)):
        target = F @ M[i]
        same = np.flatnonzero(assembly.kinds == assembly.kinds[i])
        G4 = np.zeros((len(FULL_GROUPS[int(assembly.kinds[i])]), 4, 4))
        G4[:, :3, :3] = FULL_GROUPS[int(assembly.kinds[i])]
        G4[:, 3, 3] = 1.0
        cand = np.einsum("nij,gjk->ngik", M[same], G4)
        worst = max(worst, float(np.abs(cand - target).max((-1, -2)).min()))
    return worst


def _match(cost, limit):
    """Greedy minimum-cost matching on a symmetric cost matrix; i == j means self-paired.

    -> partner (n,) int, -1 where unmatched
    """
    n = len(cost)
    iu, ju = np.triu_indices(n)
    c = cost[iu, ju]
    partner = np.full(n, -1)
    for k in np.argsort(c, kind="stable"):
        i, j = iu[k], ju[k]
        if c[k] > limit:
            break
        if partner[i] < 0 and partner[j] < 0:
            partner[i], partner[j] = j, i
    return partner


def _aligned(ref: Assembly, other: Assembly):
    """``other`` re-expressed (same solids) with rotations closest to ``ref``'s, one to one."""
    out = other.copy()
    Rr, Ro = ref.rotations(), other.rotations()
    for kind, G in SYMMETRY_GROUPS.items():
        idx = np.flatnonzero(ref.kinds == kind)
        if len(idx) == 0:
            continue
        RG = np.einsum("nab,gbc->ngac", Ro[idx], G)
        best = np.einsum("nac,ngac->ng", Rr[idx], RG).argmax(1)  # largest trace(R_ref^T R G)
        rows = np.arange(len(idx))
        out.rotation[idx] = matrix_to_euler(RG[rows, best])
        out.scale[idx] = _permuted_scale(other.scale[idx], G)[rows, best]
    return out


def _mean_rotation(Ra, Rb):
    """Chordal mean of two rotations (n, 3, 3): the rotation nearest to (Ra + Rb) / 2."""
    U, _, Vt = np.linalg.svd(Ra + Rb)
    D = np.ones((len(Ra), 3))
    D[:, 2] = np.sign(np.linalg.det(U @ Vt))
    return (U * D[:, None, :]) @ Vt


def _pair_average(mine: Assembly, image: Assembly) -> Assembly:
    """The average of a primitive and the mirror image of its partner (both single)."""
    theirs = _aligned(mine, image)
    R = _mean_rotation(mine.rotations(), theirs.rotations())
    return Assembly(mine.kinds, 0.5 * (mine.translation + theirs.translation), matrix_to_euler(R),
                    0.5 * (mine.scale + theirs.scale))


def onto_plane(a: Assembly, plane: Mirror):
    """Centre each primitive on the plane and turn its most aligned axis onto the normal,
    so that its reflection is itself.  -> (assembly, turn angle per primitive)"""
    n = plane.normal
    R = a.rotations()
    t = a.translation - (a.translation @ n - plane.offset)[:, None] * n
    cos = np.einsum("nik,i->nk", R, n)  # axis k of primitive . normal
    k = np.abs(cos).argmax(1)
    rows = np.arange(len(a))
    axis = R[rows, :, k] * np.sign(cos[rows, k])[:, None]  # unit, on n's side
    turn = np.arccos(np.clip(np.abs(cos[rows, k]), -1.0, 1.0))
    # The smallest turn taking ``axis`` to n: I + [v]x + [v]x^2 / (1 + c), v = axis x n, c >= 0.
    v = np.cross(axis, n)
    c = axis @ n
    V = np.zeros((len(a), 3, 3))
    V[:, 0, 1], V[:, 0, 2], V[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    V -= np.transpose(V, (0, 2, 1))
    R = (np.eye(3)[None] + V + (V @ V) / (1.0 + c)[:, None, None]) @ R
    # Make the turned axis exactly +-n and the frame exactly orthonormal around it:
    # columns (k, k+1, k+2) cyclic, so e_{k+2} = e_k x e_{k+1} keeps det +1.
    k1, k2 = (k + 1) % 3, (k + 2) % 3
    ek = n[None] * np.sign(np.einsum("ni,i->n", R[rows, :, k], n))[:, None]
    e1 = R[rows, :, k1] - (R[rows, :, k1] @ n)[:, None] * n
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    R[rows, :, k], R[rows, :, k1], R[rows, :, k2] = ek, e1, np.cross(ek, e1)
    out = Assembly(a.kinds.copy(), t, matrix_to_euler(R), a.scale.copy())
    return out, turn


def symmetrize(assembly: Assembly, plane: Mirror, max_cost=PAIR_COST) -> Assembly:
    """An assembly that is exactly mirror-symmetric about ``plane``.

    Primitives are matched with the mirror images of others (or of themselves) by a
    greedy minimum-cost matching; each pair is replaced by its average and that average's
    exact mirror image; self-matched primitives are centred on the plane and turned to be
    their own mirror image.  A primitive with no partner gets one (its mirror image),
    unless it straddles the plane and needs only a small turn to be its own image.
    The result is canonical; ``asymmetry(result, plane)`` is at rounding level.
    """
    if len(assembly) == 0:
        return assembly.copy()
    a = canonicalize(assembly)
    mirrored = reflect(a, plane)
    partner = _match(pair_costs(a, mirrored), max_cost)
    parts = []
    done = np.zeros(len(a), dtype=bool)
    for i in range(len(a)):
        if done[i]:
            continue
        j = partner[i]
        if j < 0:
            centred, turn = onto_plane(a.subset([i]), plane)
            dist = abs(float(a.translation[i] @ plane.normal - plane.offset))
            straddles = dist < 0.5 * float(support(a.subset([i]), plane.normal)[0])
            if straddles and turn[0] <= SELF_TURN:
                parts.append(centred)
            else:
                parts.append(a.subset([i]))
                parts.append(reflect(a.subset([i]), plane))
            done[i] = True
            continue
        if j == i:
            parts.append(onto_plane(a.subset([i]), plane)[0])
            done[i] = True
            continue
        avg = _pair_average(a.subset([i]), mirrored.subset([j]))
        parts.append(avg)
        parts.append(reflect(avg, plane))
        done[i] = done[j] = True
    return canonicalize(Assembly.concatenate(parts))


def mirror_partners(assembly: Assembly, plane: Mirror, atol=1e-6):
    """For each primitive, the one equal to its mirror image (itself if self-symmetric), or -1.

    atol is on 4x4 matrix entries up to the shape's symmetries (see ``asymmetry``).
    """
    n = len(assembly)
    partner = np.full(n, -1)
    if n == 0:
        return partner
    F, M = plane.matrix(), assembly.matrices()
    images = {}  # kind -> (its primitives, each one's matrix times each symmetry of its shape)
    for i in range(n):
        kind = int(assembly.kinds[i])
        if kind not in images:  # the same for every i of the kind: one product, not one per i
            G = FULL_GROUPS[kind]
            G4 = np.zeros((len(G), 4, 4))
            G4[:, :3, :3], G4[:, 3, 3] = G, 1.0
            same = np.flatnonzero(assembly.kinds == kind)
            images[kind] = same, np.einsum("nij,gjk->ngik", M[same], G4)
        same, MG = images[kind]
        err = np.abs(MG - F @ M[i]).max((-1, -2)).min(1)
        if err.min() <= atol:
            partner[i] = same[int(err.argmin())]
    return partner


def enforce(assembly: Assembly, plane: Mirror, partner) -> Assembly:
    """Restore exact symmetry for a known pairing (after each primitive moved on its own).

    Pairs (i, partner[i]) become their average and its mirror image; self-partnered
    primitives are put back on the plane; primitives with partner -1 are kept as they are.
    """
    a = assembly.copy()
    mirrored = reflect(a, plane)
    for i, j in enumerate(partner):
        if j < 0 or j < i:
            continue
        if j == i:
            one = onto_plane(a.subset([i]), plane)[0]
            a.translation[i], a.rotation[i], a.scale[i] = one.translation[0], one.rotation[0], one.scale[0]
            continue
        avg = _pair_average(a.subset([i]), mirrored.subset([j]))
        image = reflect(avg, plane)
        for k, src in ((i, avg), (j, image)):
            a.translation[k], a.rotation[k], a.scale[k] = src.translation[0], src.rotation[0], src.scale[0]
    return a
