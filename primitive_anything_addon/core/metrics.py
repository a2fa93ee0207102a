"""Scores of a primitive abstraction against a reference shape.

Conventions (DESIGN_NOTES section 2, the release's point-cloud-utils semantics), all in the
model frame (bounding box centred at 0, longest side 1.6):

    chamfer    mean_a min_b |a - b| + mean_b min_a |a - b|   unsquared L2, both directions summed
    hausdorff  max(max_a min_b |a - b|, max_b min_a |a - b|)
    emd        1,000 random points per cloud, optimal one-to-one matching, mean matched distance
    voxel_iou  IoU of the occupied surface voxels of a 32^3 grid over [-0.8, 0.8]^3
    rand_index, variation_of_information (bits), segmentation_covering: two labelings of the
               same points, the reference's primitives against the nearest predicted primitive

The reference is ``visible_surface_points`` of the input mesh; the prediction is sampled on
the outer surface of its union (``sampling.sample_union_surface``).  With 10,000 points the
chamfer distance of a perfect answer is about 0.02 (the sampling floor), not 0.

SciPy (k-d tree, assignment) and trimesh (ray casts) are imported inside the functions that
use them, so this module imports in a stock Blender; nearest neighbours fall back to NumPy.

Example (two clouds 0.1 apart along x):

    >>> import numpy as np
    >>> a = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    >>> round(chamfer(a, a + [0.1, 0, 0]), 6), round(hausdorff(a, a + [0.1, 0, 0]), 6)
    (0.2, 0.1)
"""
from __future__ import annotations

import numpy as np

from .fit import nearest as brute_force_nearest
from .primitives import Assembly
from .sampling import primitive_areas, rng_of, sample_mesh_surface, sample_primitives, sample_union_surface

N_SAMPLES = 10_000  # points per cloud for chamfer, hausdorff and voxel IoU
EMD_POINTS = 1_000  # points per cloud for the optimal matching (O(n^3))
VOXEL_RESOLUTION = 32
VOXEL_BOUNDS = (-0.8, 0.8)
VISIBILITY_DIRECTIONS = 64
SEGMENTATION_SAMPLES = 20_000  # surface samples standing in for each predicted primitive
SEGMENTATION_MIN_SAMPLES = 200  # per primitive, so that a small one can still win points
RAY_OFFSET = 1e-5  # ray origins leave the surface by this fraction of the mesh's size or offset


# ---- Nearest neighbours -----------------------------------------------------------------


def _as_points(points, name="points"):
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0:
        raise ValueError(f"{name} must be a non-empty (n, 3) array, got shape {p.shape}")
    return p


def nearest(a, b):
    """Distance from each point of ``a`` to its nearest point of ``b``, and that point's index.

    a : (m, 3) float;  b : (k, 3) float
    returns dist (m,) float, index (m,) int
    """
    a, b = _as_points(a, "a"), _as_points(b, "b")
    try:
        from scipy.spatial import cKDTree
    except ImportError:  # inside Blender: no SciPy
        index, dist = brute_force_nearest(a, b)
        return dist, index
    dist, index = cKDTree(b).query(a)
    return dist, index.astype(np.int64)


# ---- Point-cloud distances --------------------------------------------------------------


def chamfer(a, b):
    """Unsquared, two-way chamfer distance: mean_a min_b |a-b| + mean_b min_a |a-b|.

    a : (m, 3) float;  b : (k, 3) float
    returns float
    """
    return float(nearest(a, b)[0].mean() + nearest(b, a)[0].mean())


def hausdorff(a, b):
    """Symmetric Hausdorff distance: the larger of the two one-way maxima.  (m, 3), (k, 3) -> float."""
    return float(max(nearest(a, b)[0].max(), nearest(b, a)[0].max()))


def emd(a, b, count=EMD_POINTS, seed=0):
    """Earth mover's distance between random subsets of ``count`` points of each cloud.

    The subsets have equal size (at most the smaller cloud) so the matching is one-to-one;
    the score is the mean distance of the optimal matching.  Needs SciPy.

    a : (m, 3) float;  b : (k, 3) float;  count : int;  seed : None, int or Generator
    returns float
    """
    from scipy.optimize import linear_sum_assignment

    a, b = _as_points(a, "a"), _as_points(b, "b")
    rng = rng_of(seed)
    k = min(count, len(a), len(b))
    pa = a[rng.choice(len(a), k, replace=False)]
    pb = b[rng.choice(len(b), k, replace=False)]
    cost = np.linalg.norm(pa[:, None, :] - pb[None, :, :], axis=-1)  # (k, k)
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].mean())


def occupied_voxels(points, resolution=VOXEL_RESOLUTION, bounds=VOXEL_BOUNDS):
    """Flat indices of the voxels holding at least one point, (v,) int, sorted and unique.

    Points outside the cube are dropped (a prediction spilling out of the frame gains
    nothing there); points on the upper faces belong to the last voxel layer.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    lo, hi = bounds
    p = p[np.all((p >= lo) & (p <= hi), axis=1)]
    ijk = np.clip(np.floor((p - lo) / (hi - lo) * resolution), 0, resolution - 1).astype(np.int64)
    return np.unique(ijk @ np.array([resolution * resolution, resolution, 1]))


def voxel_iou(a, b, resolution=VOXEL_RESOLUTION, bounds=VOXEL_BOUNDS):
    """IoU of the surface voxels occupied by two clouds; 0.0 when neither occupies any.

    a : (m, 3) float;  b : (k, 3) float
    returns float in [0, 1]
    """
    va, vb = occupied_voxels(a, resolution, bounds), occupied_voxels(b, resolution, bounds)
    union = len(np.union1d(va, vb))
    return float(len(np.intersect1d(va, vb, assume_unique=True)) / union) if union else 0.0


# ---- Segmentation -----------------------------------------------------------------------


def contingency(labels_a, labels_b):
    """Counts of points per (label in a, label in b), (ka, kb) int.  Labels: any integers."""
    a = np.asarray(labels_a).reshape(-1)
    b = np.asarray(labels_b).reshape(-1)
    if len(a) != len(b) or len(a) == 0:
        raise ValueError(f"labelings must be non-empty and of equal length, got {len(a)} and {len(b)}")
    _, ia = np.unique(a, return_inverse=True)
    _, ib = np.unique(b, return_inverse=True)
    table = np.zeros((ia.max() + 1, ib.max() + 1), dtype=np.int64)
    np.add.at(table, (ia, ib), 1)
    return table


def _pairs(n):
    return n * (n - 1) / 2.0


def rand_index(labels_a, labels_b):
    """Fraction of point pairs on which two labelings agree (same/same or different/different).

    labels_a, labels_b : (m,) int
    returns float in [0, 1]; 1 for identical partitions
    """
    table = contingency(labels_a, labels_b).astype(np.float64)
    total = _pairs(table.sum())
    if total == 0:
        return 1.0
    same_both = _pairs(table).sum()
    same_a, same_b = _pairs(table.sum(1)).sum(), _pairs(table.sum(0)).sum()
    return float((total - same_a - same_b + 2 * same_both) / total)


def _entropy(p):
    p = p[p > 0]
    return float(-(p * np.log2(p)).sum())


def variation_of_information(labels_a, labels_b):
    """VOI = H(A|B) + H(B|A) in bits (log base 2, as the BSDS benchmark code).

    labels_a, labels_b : (m,) int
    returns float >= 0; 0 for identical partitions
    """
    joint = contingency(labels_a, labels_b) / float(len(np.asarray(labels_a).reshape(-1)))
    h_joint = _entropy(joint.ravel())
    voi = 2 * h_joint - _entropy(joint.sum(1)) - _entropy(joint.sum(0))
    return max(0.0, float(voi))  # rounding can leave -1e-16


def segmentation_covering(true_labels, predicted_labels):
    """Covering of the true segmentation by the predicted one (Arbelaez et al. 2011).

    SC = sum over true regions R of |R| * max over predicted regions R' of IoU(R, R'), over N.
    Not symmetric: the true labeling comes first.

    true_labels, predicted_labels : (m,) int
    returns float in [0, 1]; 1 for identical partitions
    """
    table = contingency(true_labels, predicted_labels).astype(np.float64)
    size_true, size_pred = table.sum(1), table.sum(0)
    iou = table / (size_true[:, None] + size_pred[None, :] - table)
    return float((size_true * iou.max(1)).sum() / table.sum())


def nearest_primitive(points, assembly: Assembly, seed=0, samples=SEGMENTATION_SAMPLES):
    """Index of the primitive whose surface is nearest to each point, (m,) int.

    The distance to a surface is approximated by the distance to dense samples on it
    (the whole surface of each primitive, buried parts included), at least
    SEGMENTATION_MIN_SAMPLES per primitive so that small parts are represented.
    """
    p = _as_points(points)
    if len(assembly) == 0:
        raise ValueError("the predicted assembly is empty")
    rng = rng_of(seed)
    area = primitive_areas(assembly)
    counts = np.maximum(SEGMENTATION_MIN_SAMPLES, np.round(samples * area / area.sum())).astype(int)
    clouds = [sample_primitives(assembly.subset([i]), int(c), rng)[0] for i, c in enumerate(counts)]
    owner = np.repeat(np.arange(len(assembly)), counts)
    return owner[nearest(p, np.concatenate(clouds))[1]]


def segmentation_scores(true_points, true_labels, predicted_assembly: Assembly, seed=0):
    """RI, VOI and SC of the predicted primitives against a known part labeling.

    true_points : (m, 3) float, on the reference surface
    true_labels : (m,) int, the true primitive (part) of each point
    predicted_assembly : Assembly, in the same frame
    returns dict with float values: rand_index, variation_of_information, segmentation_covering
    """
    predicted = nearest_primitive(true_points, predicted_assembly, seed)
    return {
        "rand_index": rand_index(true_labels, predicted),
        "variation_of_information": variation_of_information(true_labels, predicted),
        "segmentation_covering": segmentation_covering(true_labels, predicted),
    }


# ---- Reference points and the score of an abstraction ---------------------------------


def random_directions(count, seed=None):
    """(count, 3) unit vectors, uniform on the sphere."""
    d = rng_of(seed).normal(size=(count, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def visible_from_outside(mesh, points, normals, directions):
    """True where a point is seen from infinitely far along at least one direction.

    A ray leaves each point toward the viewer; the point is visible if it escapes the mesh.
    The origin steps off the surface along the normal, on the viewer's side, so the ray
    cannot hit its own triangle (Embree works in float32).

    mesh : trimesh.Trimesh;  points, normals : (m, 3) float;  directions : (d, 3) unit
    returns (m,) bool
    """
    # Embree rounds to float32, whose error grows with the coordinates' size, not the mesh's.
    offset = RAY_OFFSET * max(float(np.linalg.norm(mesh.extents)), float(np.abs(mesh.vertices).max()))
    seen = np.zeros(len(points), dtype=bool)
    for d in directions:
        todo = np.flatnonzero(~seen)
        if len(todo) == 0:
            break
        side = np.sign(normals[todo] @ d)[:, None]  # leave on the side facing the viewer
        origins = points[todo] + offset * side * normals[todo]
        hit = mesh.ray.intersects_any(origins, np.tile(d, (len(todo), 1)))
        seen[todo[~np.asarray(hit, dtype=bool)]] = True
    return seen


def visible_surface_points(mesh_vertices, faces, count, seed=None, directions=VISIBILITY_DIRECTIONS):
    """Area-weighted samples of a mesh's visible outer surface: the evaluation reference.

    Samples the whole surface, then keeps the points seen from outside along at least one
    of ``directions`` random directions, so faces buried inside overlapping parts drop out.
    Uses trimesh's ray casts (Embree through ``embreex`` when installed).

    mesh_vertices : (v, 3) float;  faces : (f, 3) int;  count : int
    seed : None, int or np.random.Generator;  directions : int
    returns points (count, 3) float, normals (count, 3) float (unit face normals)
    Raises ValueError when the mesh has no area or no visible point.
    """
    import trimesh

    rng = rng_of(seed)
    mesh = trimesh.Trimesh(np.asarray(mesh_vertices, dtype=np.float64), np.asarray(faces), process=False)
    views = random_directions(directions, rng)
    kept_p, kept_n, total, batch = [], [], 0, int(count * 1.2) + 16
    for _ in range(8):
        p, n = sample_mesh_surface(mesh.vertices, mesh.faces, batch, rng)
        seen = visible_from_outside(mesh, p, n, views)
        kept_p.append(p[seen]), kept_n.append(n[seen])
        total += int(seen.sum())
        if total >= count:
            break
        fraction = max(total / (batch * len(kept_p)), 0.05)
        batch = int((count - total) / fraction * 1.2) + 16
    p, n = np.concatenate(kept_p), np.concatenate(kept_n)
    if len(p) == 0:
        raise ValueError("no point of the mesh is visible from outside")
    pick = rng.permutation(len(p))[:count] if len(p) >= count else rng.choice(len(p), count)
    return p[pick], n[pick]


def score(reference_points, predicted_assembly: Assembly, seed=0, count=N_SAMPLES):
    """Chamfer, Hausdorff, EMD and voxel IoU of an assembly against reference points.

    The prediction is sampled (``count`` points) on the outer surface of its union, so
    buried faces and coplanar contact do not count.  Both must be in the model frame.

    reference_points : (m, 3) float, e.g. visible_surface_points of the input mesh
    predicted_assembly : Assembly, non-empty
    returns dict with float values: chamfer, hausdorff, emd, voxel_iou
    """
    ref = _as_points(reference_points, "reference_points")
    if len(predicted_assembly) == 0:
        raise ValueError("the predicted assembly is empty")
    rng = rng_of(seed)
    pred = sample_union_surface(predicted_assembly, count, rng)[0]
    return {
        "chamfer": chamfer(ref, pred),
        "hausdorff": hausdorff(ref, pred),
        "emd": emd(ref, pred, seed=rng),
        "voxel_iou": voxel_iou(ref, pred),
    }
