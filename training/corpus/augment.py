"""Point-cloud augmentations: what real meshes do to the surface samples the model sees.

Clean union samples are the best case.  Real inputs have noise (scans, decimation),
missing regions (holes, occluded parts), one-sided coverage (a scan from a few
viewpoints), uneven density (remeshing, sampling per vertex), zero-thickness sheets
(thin parts modelled as single planes) and flipped normals (inconsistent winding).  Each
sample draws a random subset of these; probabilities live in ``AugmentConfig``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from primitive_anything_addon.core.primitives import Assembly
from primitive_anything_addon.core.sampling import sample_union_surface


@dataclass(frozen=True)
class AugmentConfig:
    jitter_p: float = 0.5  # Gaussian position noise
    jitter_sigma: tuple = (0.0005, 0.006)  # in the 1.6-wide frame
    normal_noise_p: float = 0.3
    normal_sigma: tuple = (0.02, 0.15)
    missing_p: float = 0.15  # up to three ball-shaped holes
    missing_radius: tuple = (0.1, 0.35)
    scan_p: float = 0.1  # keep only what one to three viewpoints see
    scan_grid: int = 48  # depth-buffer resolution for the visibility test
    scan_tolerance: float = 0.03
    uneven_p: float = 0.3  # density varying smoothly across the object
    uneven_strength: tuple = (0.5, 3.0)
    thin_p: float = 0.15  # thin parts collapse to one-sided sheets
    thin_threshold: float = 0.015  # half-thickness in the frame
    flip_p: float = 0.08  # some parts with inward normals
    min_keep: float = 0.25  # a removal that keeps fewer points than this share is skipped


DEFAULT = AugmentConfig()


def plan(rng, config: AugmentConfig = DEFAULT):
    """Which augmentations a sample gets (drawn first, so the point count is known)."""
    c = config
    names = ("jitter", "normal_noise", "missing", "scan", "uneven", "thin", "flip")
    probs = (c.jitter_p, c.normal_noise_p, c.missing_p, c.scan_p, c.uneven_p, c.thin_p, c.flip_p)
    draws = rng.random(len(names))
    return {n: bool(d < p) for n, d, p in zip(names, draws, probs)}


def oversampling(steps):
    """How many clean samples per output point a plan needs (removals and reweighting eat points)."""
    return 1.0 + 1.0 * (steps["missing"] or steps["scan"]) + 0.5 * steps["uneven"]


def thin_sheets(points, normals, owner, assembly: Assembly, rng, threshold):
    """Project samples of thin parts onto their mid-plane with one normal side per part."""
    s = assembly.scale[owner]
    axis = s.argmin(1)
    thin = s[np.arange(len(s)), axis] < threshold
    if not thin.any():
        return points, normals
    R = assembly.rotations()
    idx = np.flatnonzero(thin)
    Ro, ax = R[owner[idx]], axis[idx]
    plane_n = Ro[np.arange(len(idx)), :, ax]  # (k, 3) world axis of least extent
    d = points[idx] - assembly.translation[owner[idx]]
    points = points.copy()
    points[idx] = points[idx] - (d * plane_n).sum(1, keepdims=True) * plane_n
    side = np.where(rng.random(len(assembly)) < 0.5, 1.0, -1.0)[owner[idx]]
    normals = normals.copy()
    normals[idx] = plane_n * side[:, None]
    return points, normals


def missing_regions(points, rng, config):
    """Keep-test for one to three random ball-shaped holes centred on the surface."""
    centres = points[rng.integers(len(points), size=int(rng.integers(1, 4)))]
    radii = rng.uniform(*config.missing_radius, size=len(centres))

    def keep(p, n):
        d2 = ((p[:, None, :] - centres[None]) ** 2).sum(-1)
        return (d2 > radii**2).all(1)

    return keep


def scan_visible(points, normals, rng, config):
    """Keep-test for points seen from one to three random viewpoints.

    A point is seen when it faces the viewer and lies within ``scan_tolerance`` of the
    nearest surface in its cell of a coarse depth buffer, built once from ``points`` and
    reused for any further samples of the same surface.
    """
    g = config.scan_grid
    views = []
    for _ in range(int(rng.integers(1, 4))):
        v = rng.normal(size=3)
        v[2] = abs(v[2]) * 0.7  # scanners mostly look from above the horizon
        v /= np.linalg.norm(v)
        a = np.cross(v, [0.0, 0.0, 1.0] if abs(v[2]) < 0.9 else [1.0, 0.0, 0.0])
        a /= np.linalg.norm(a)
        plane = np.stack([a, np.cross(v, a)])
        front = np.full(g * g, -np.inf)
        np.maximum.at(front, _cells(points, plane, g), points @ v)  # larger = nearer the viewer
        views.append((v, plane, front))

    def keep(p, n):
        seen = np.zeros(len(p), dtype=bool)
        for v, plane, front in views:
            depth = p @ v
            seen |= (depth >= front[_cells(p, plane, g)] - config.scan_tolerance) & (n @ v > -0.1)
        return seen

    return keep


def _cells(points, plane, g):
    ij = np.clip(((points @ plane.T + 1.2) / 2.4 * g).astype(np.int64), 0, g - 1)
    return ij[:, 0] * g + ij[:, 1]


def uneven_pick(points, count, rng, config):
    """``count`` indices drawn with a density that varies smoothly along a random direction."""
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    w = np.exp(rng.uniform(*config.uneven_strength) * (points @ d))
    w /= w.sum()
    replace = count > len(points)
    return rng.choice(len(points), size=count, replace=replace, p=w)


def augmented_points(assembly: Assembly, n_points, rng, config: AugmentConfig = DEFAULT):
    """Exactly ``n_points`` augmented surface samples of an assembly in the model frame.

    returns points (n_points, 3) float32, unit normals (n_points, 3) float32 and owner
    (n_points,) int64, the primitive of ``assembly`` each point was sampled on.
    Removals (holes, one-sided scans) are fitted on a first batch of union samples and
    applied to further batches until enough points survive, so a heavily cut sample
    still has distinct points rather than repeats.
    """
    steps = plan(rng, config)
    count = int(np.ceil(n_points * oversampling(steps)))
    need = int(np.ceil(n_points * (1.5 if steps["uneven"] else 1.0)))

    def draw():
        p, n, o = sample_union_surface(assembly, count, rng)
        if steps["thin"]:
            p, n = thin_sheets(p, n, o, assembly, rng, config.thin_threshold)
        return p, n, o

    p, n, o = draw()
    tests = []
    if steps["missing"]:
        tests.append(missing_regions(p, rng, config))
    if steps["scan"]:
        tests.append(scan_visible(p, n, rng, config))

    def kept(p, n):
        m = np.ones(len(p), dtype=bool)
        for t in tests:
            m &= t(p, n)
        return m

    if tests:
        m = kept(p, n)
        if m.mean() >= config.min_keep:  # else the cut would leave too little object to learn from
            batches = [(p[m], n[m], o[m])]
            total = int(m.sum())
            for _ in range(3):
                if total >= need:
                    break
                q, k, w = draw()
                m = kept(q, k)
                batches.append((q[m], k[m], w[m]))
                total += int(m.sum())
            p, n, o = (np.concatenate(x) for x in zip(*batches))
    return finish(p, n, o, assembly, steps, n_points, rng, config)


def finish(points, normals, owner, assembly: Assembly, steps, n_points, rng, config: AugmentConfig = DEFAULT):
    """Pick ``n_points`` (uniformly or unevenly), then add noise and flip normals as planned."""
    if steps["uneven"]:
        pick = uneven_pick(points, n_points, rng, config)
    elif len(points) >= n_points:
        pick = np.arange(n_points)  # already in random order
    else:
        pick = rng.choice(len(points), n_points)
    points, normals, owner = points[pick], normals[pick], owner[pick]
    if steps["jitter"]:
        points = points + rng.normal(scale=rng.uniform(*config.jitter_sigma), size=points.shape)
    if steps["normal_noise"]:
        normals = normals + rng.normal(scale=rng.uniform(*config.normal_sigma), size=normals.shape)
    if steps["flip"]:
        flip = rng.random(len(assembly)) < 0.3
        normals = np.where(flip[owner][:, None], -normals, normals)
    normals = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    return points.astype(np.float32), normals.astype(np.float32), owner
