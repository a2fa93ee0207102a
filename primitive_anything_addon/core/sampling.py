"""Surface samples: of triangle meshes, of primitives, and of the outer surface of a union.

All samplers take an explicit ``seed`` (None, int or np.random.Generator) and return
float64 arrays: points (count, 3), unit normals (count, 3) and, for assemblies, the
index of the primitive each point lies on.
"""
from __future__ import annotations

import numpy as np

from .primitives import CUBOID, CYLINDER, ELLIPSOID, MIN_SCALE, Assembly, exact_bounds, inside_canonical

CONTACT_EPS = 2e-3  # nudge along the normal that turns coplanar contact into "inside"
_CHUNK = 2_000_000  # point x primitive pairs per containment batch (bounded memory)
BOUNDS_PAD = 1e-9  # widen the broad phase a hair so round-off never loses a true pair
_REJECTION_ROUNDS = 40  # redraws for curved surfaces; leftovers < 2**-40


def rng_of(seed):
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


def sample_mesh_surface(vertices, faces, count, seed=None):
    """Area-weighted points with face normals on a triangle mesh.

    vertices : (v, 3) float;  faces : (f, 3) int;  count : int
    returns points (count, 3), normals (count, 3)
    Raises ValueError when the mesh has no area.
    """
    rng = rng_of(seed)
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    if len(f) == 0 or len(v) == 0:
        raise ValueError("the mesh has no faces")
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cross = np.cross(b - a, c - a)
    area2 = np.linalg.norm(cross, axis=1)
    total = area2.sum()
    if not np.isfinite(total) or total <= 0:
        raise ValueError("the mesh has no surface area")
    face = rng.choice(len(f), size=count, p=area2 / total)
    r1, r2 = rng.random(count), rng.random(count)
    flip = r1 + r2 > 1
    r1[flip], r2[flip] = 1 - r1[flip], 1 - r2[flip]
    pts = a[face] + r1[:, None] * (b[face] - a[face]) + r2[:, None] * (c[face] - a[face])
    nrm = cross[face] / np.maximum(area2[face], 1e-300)[:, None]
    return pts, nrm


def primitive_areas(assembly: Assembly):
    """Approximate world surface area of each primitive, (n,)."""
    s = np.maximum(assembly.scale, 1e-6)
    sx, sy, sz = s[:, 0], s[:, 1], s[:, 2]
    box = 8 * (sx * sy + sy * sz + sx * sz)
    cyl = _ellipse_perimeter(sx, sy) * 2 * sz + 2 * np.pi * sx * sy
    p = 1.6075  # Knud Thomsen's approximation
    ell = 4 * np.pi * (((sx * sy) ** p + (sx * sz) ** p + (sy * sz) ** p) / 3) ** (1 / p)
    return np.where(assembly.kinds == CUBOID, box, np.where(assembly.kinds == CYLINDER, cyl, ell))


def _ellipse_perimeter(a, b):
    """Ellipse perimeter, Ramanujan's second approximation: relative error < 4e-4 even when flat."""
    h = ((a - b) / (a + b)) ** 2
    return np.pi * (a + b) * (1 + 3 * h / (10 + np.sqrt(4 - 3 * h)))


def _unit_vectors(rng, m):
    d = rng.normal(size=(m, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def _rejection_sample(m, propose, accept, rng, rounds=_REJECTION_ROUNDS):
    """One accepted candidate per row, redrawing only the rejected rows.

    propose(rows) -> (len(rows), ...) candidates;  accept(candidates, rows) -> (len(rows),)
    acceptance probabilities in [0, 1].  Both samplers here accept at least half of their
    candidates on average, so after ``rounds`` rounds the rows left (which keep their last,
    unweighted candidate) are a fraction below 2**-rounds.  A fixed small number of tries
    with a fallback was biased: flat discs and thin blades were off by up to 16% per region.
    """
    rows = np.arange(m)
    out = propose(rows)
    todo = rows[rng.random(m) > accept(out, rows)]
    for _ in range(rounds):
        if len(todo) == 0:
            break
        cand = propose(todo)
        out[todo] = cand
        todo = todo[rng.random(len(todo)) > accept(cand, todo)]
    return out


def canonical_samples(kinds, scale, rng):
    """Points and canonical normals on canonical shapes, area-weighted for the given scale.

    kinds (m,), scale (m, 3): the owner's kind and half-extents for each requested sample.
    """
    m = len(kinds)
    q = np.zeros((m, 3))
    n = np.zeros((m, 3))
    sx, sy, sz = scale[:, 0], scale[:, 1], scale[:, 2]

    box = np.flatnonzero(kinds == CUBOID)
    if len(box):
        w = np.stack([sy * sz, sx * sz, sx * sy], axis=1)[box]
        u = rng.random(len(box)) * w.sum(1)
        axis = (u[:, None] > np.cumsum(w, axis=1)).sum(1).clip(0, 2)
        side = rng.choice([-1.0, 1.0], size=len(box))
        pts = rng.uniform(-1, 1, size=(len(box), 3))
        pts[np.arange(len(box)), axis] = side
        q[box] = pts
        n[box, :] = 0
        n[box, axis] = side

    cyl = np.flatnonzero(kinds == CYLINDER)
    if len(cyl):
        # The split between side and caps must use the true perimeter: pi * (a + b) is 18%
        # short for a 20:1 ellipse, which starved thin blades' sides of samples.
        lat_w = _ellipse_perimeter(sx[cyl], sy[cyl]) * 2 * sz[cyl]
        cap_w = 2 * np.pi * (sx * sy)[cyl]
        lateral = rng.random(len(cyl)) * (lat_w + cap_w) < lat_w
        # Lateral: angle density follows the ellipse's arc length.
        a, b = sx[cyl], sy[cyl]
        th = _rejection_sample(
            len(cyl),
            lambda rows: rng.uniform(0, 2 * np.pi, size=len(rows)),
            lambda t, rows: np.hypot(a[rows] * np.sin(t), b[rows] * np.cos(t)) / np.maximum(a, b)[rows],
            rng,
        )
        radius = np.sqrt(rng.random(len(cyl)))
        phi = rng.uniform(0, 2 * np.pi, size=len(cyl))
        cap_side = rng.choice([-1.0, 1.0], size=len(cyl))
        q[cyl] = np.where(
            lateral[:, None],
            np.stack([np.cos(th), np.sin(th), rng.uniform(-1, 1, len(cyl))], 1),
            np.stack([radius * np.cos(phi), radius * np.sin(phi), cap_side], 1),
        )
        n[cyl] = np.where(
            lateral[:, None],
            np.stack([np.cos(th), np.sin(th), np.zeros(len(cyl))], 1),
            np.stack([np.zeros(len(cyl)), np.zeros(len(cyl)), cap_side], 1),
        )

    ell = np.flatnonzero(kinds == ELLIPSOID)
    if len(ell):
        # Area element of the ellipsoid relative to the sphere: prod(s) * |d / s|.
        s = scale[ell]
        dd = _rejection_sample(
            len(ell),
            lambda rows: _unit_vectors(rng, len(rows)),
            lambda d, rows: np.linalg.norm(d / s[rows], axis=-1) * s[rows].min(1),
            rng,
        )
        q[ell] = dd
        n[ell] = dd
    return q, n


def sample_primitives(assembly: Assembly, count, seed=None):
    """Area-weighted samples over all primitives (buried parts included).

    returns points (count, 3), normals (count, 3), owner (count,) int
    """
    rng = rng_of(seed)
    if len(assembly) == 0:
        raise ValueError("the assembly is empty")
    area = primitive_areas(assembly)
    owner = rng.choice(len(assembly), size=count, p=area / area.sum())
    s = np.maximum(assembly.scale[owner], 1e-6)
    q, nc = canonical_samples(assembly.kinds[owner], s, rng)
    R = assembly.rotations()[owner]
    pts = np.einsum("mij,mj->mi", R, q * s) + assembly.translation[owner]
    nrm = np.einsum("mij,mj->mi", R, nc / s)
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
    return pts, nrm, owner


def covered(assembly: Assembly, points, normals, owner, eps=CONTACT_EPS, cache=None):
    """True where a surface sample is buried in, or in coplanar contact with, another primitive.

    Each sample is nudged by ``eps`` along its outward normal; if the nudged point is inside
    (or on) any primitive, the sample is not on the outer surface of the union.
    points, normals : (m, 3) float;  owner : (m,) int, the primitive each sample lies on
    cache : optional dict holding 'R', 'lo', 'hi' for the assembly, filled on first use and
    reused across calls on the same assembly.
    returns (m,) bool

    A broad phase skips the (point, primitive) pairs whose bounding boxes cannot meet; the
    narrow phase is Assembly.contains' arithmetic on the pairs left, so the answer is the
    same as testing every pair, about ten times sooner at 144 primitives.
    """
    if cache is None:
        cache = {}
    if "lo" not in cache:
        if "R" not in cache:
            cache["R"] = assembly.rotations()
        lo, hi = exact_bounds(assembly, cache["R"])
        cache["lo"], cache["hi"] = lo - BOUNDS_PAD, hi + BOUNDS_PAD
    nudged = np.asarray(points, dtype=np.float64) + eps * np.asarray(normals)  # (m, 3)
    owner = np.asarray(owner)
    out = np.zeros(len(nudged), dtype=bool)
    step = max(1, _CHUNK // max(1, len(assembly)))
    for i in range(0, len(nudged), step):
        out[i : i + step] = _covered_chunk(assembly, nudged[i : i + step], owner[i : i + step], cache)
    return out


def _covered_chunk(assembly: Assembly, nudged, owner, cache):
    R, lo, hi = cache["R"], cache["lo"], cache["hi"]
    # Broad phase, axis by axis so the (m, n) masks stay boolean.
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
    out[i[inside_canonical(q, assembly.kinds[j])]] = True
    return out


def sample_union_surface(assembly: Assembly, count, seed=None, eps=CONTACT_EPS):
    """Samples on the outer surface of the union of an assembly.

    Faces buried inside other primitives and faces in coplanar contact are dropped.
    returns points (count, 3), normals (count, 3), owner (count,) int
    """
    rng = rng_of(seed)
    cache: dict = {}  # rotations and bounds, shared by the rounds
    kept_p, kept_n, kept_o, total = [], [], [], 0
    batch = int(count * 1.5) + 16
    for _ in range(8):
        p, n, o = sample_primitives(assembly, batch, rng)
        keep = ~covered(assembly, p, n, o, eps, cache)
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


def farthest_point_order(points, k, seed=None):
    """Indices putting ``k`` farthest-point samples first, then the remaining points.

    The model uses the first k points as its query tokens, so both the NumPy engine and
    training read them the same way from one ordered array.
    """
    p = np.asarray(points, dtype=np.float64)
    m = len(p)
    k = min(k, m)
    chosen = np.empty(k, dtype=np.int64)
    chosen[0] = rng_of(seed).integers(m)
    dist = np.full(m, np.inf)
    for i in range(1, k):
        dist = np.minimum(dist, ((p - p[chosen[i - 1]]) ** 2).sum(1))
        chosen[i] = int(dist.argmax())
    rest = np.setdiff1d(np.arange(m), chosen, assume_unique=False)
    return np.concatenate([chosen, rest])
