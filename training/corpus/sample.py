"""One training sample from one seed: build, pose, tokenize, sample the surface, augment.

    >>> s = make_sample(7)
    >>> s.tokens.shape, s.points.shape, s.family       # doctest: +SKIP
    ((24, 10), (1024, 3), 'bus')

``make_sample`` is a pure function of its arguments: the seed's generator is split into
an object stream and a point stream, so the same seed gives the same object whatever
``n_points`` is.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from primitive_anything_addon.core.canonical import canonicalize
from primitive_anything_addon.core.normalize import upright_turn
from primitive_anything_addon.core.primitives import Assembly
from primitive_anything_addon.core.tokenizer import N_ROTATION, decode, encode_with_order

from .augment import augmented_points
from .builders import FAMILIES
from .complexity import MAX_PRIMITIVES, accept, draw_target, propose
from .geometry import hidden_primitives
from .pose import SCALE_LIMIT, normalized, normalizing, pose, rotated, rotation_z

BUILD_TRIES = 12  # draws per sample; the last one accepts any count <= max_primitives


@dataclass(frozen=True)
class Sample:
    """A corpus sample in the tokenizer's frame.

    tokens : (n, 10) int64   tokenizer.encode rows, canonical and ordered
    points : (n_points, 3) float32   surface samples after augmentation
    normals : (n_points, 3) float32  unit normals
    owner : (n_points,) int64        token row each point lies on
    family : str
    """

    tokens: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    owner: np.ndarray
    family: str


def fixed_point(tokens, tol=1e-6):
    """Whether every row decodes to primitives that canonicalize() leaves unchanged.

    Quantization can move a primitive whose symmetric equivalents nearly tie in Euler
    norm onto the wrong side of the tie; such a row decodes to a non-canonical primitive.
    Only tilted rows (rx or ry off zero) can do that: a pure turn about z stays within
    [-45, 45] degrees after rounding.
    """
    tilted = (tokens[:, 4] != N_ROTATION // 2) | (tokens[:, 5] != N_ROTATION // 2)
    if not tilted.any():
        return True
    d = decode(tokens[tilted])
    c = canonicalize(d)
    turn = np.abs((c.rotation - d.rotation + np.pi) % (2 * np.pi) - np.pi)
    return bool(turn.max() < tol and np.abs(c.scale - d.scale).max() < tol)


def clean(assembly: Assembly, rng):
    """Drop parts that tokens or points could not show: duplicate rows and buried parts.

    returns (assembly, tokens, rank).  A dropped duplicate may have reached a little
    further than its twin, so a changed assembly is normalized again before encoding.
    """
    tokens, rank = encode_with_order(assembly)
    _, first = np.unique(tokens, axis=0, return_index=True)
    keep = np.isin(rank, first)  # one primitive per distinct token row
    keep[keep] = ~hidden_primitives(assembly.subset(np.flatnonzero(keep)), rng)
    if keep.all():
        return assembly, tokens, rank
    kept = normalized(assembly.subset(np.flatnonzero(keep)))
    return (kept, *encode_with_order(kept))


def make_object(seed_or_rng, max_primitives=MAX_PRIMITIVES, family=None, shares=None):
    """(family name, Assembly, tokens, rank): the posed, normalized, cleaned object and its tokens.

    Redraws until the object is encodable (every half-extent inside the scale range, every
    row a canonical fixed point) and its primitive count serves the drawn target.
    """
    rng = np.random.default_rng(seed_or_rng)
    cap = max_primitives if family is None else min(max_primitives, FAMILIES[family].sizes[1])
    target = draw_target(rng, cap, shares)  # fixed across redraws, so hard buckets keep their share
    for attempt in range(BUILD_TRIES):
        last = attempt == BUILD_TRIES - 1
        name, parts = propose(rng, target, family, attempt)
        posed = pose(parts.assembly(), rng)
        if posed is None:
            continue
        posed, tokens, rank = clean(posed, rng)
        if not accept(len(posed), target, max_primitives, forced=family is not None or last):
            continue
        if posed.scale.max() <= SCALE_LIMIT and fixed_point(tokens):
            return name, posed, tokens, rank
    raise RuntimeError(f"no valid object after {BUILD_TRIES} draws (family={family!r})")


def squared(assembly: Assembly, tokens, rank, points, normals):
    """The sample turned square as the pipeline reads it (pipeline.input_samples).

    The add-on turns every input about z until its upright faces meet the x and y axes
    (normalize.upright_turn, read from the samples' normals) before the decoder sees it, so
    a decoder trained on squared samples learns the headings it is shown.  The turn comes
    from the augmented normals, as it would from a scan's.  Unchanged where no turn is found
    or the turned object would not encode (a scale past the last bin, a non-canonical row,
    two parts on one row).  returns (assembly, tokens, rank, points, normals).
    """
    turn = upright_turn(normals)
    if turn == 0.0:
        return assembly, tokens, rank, points, normals
    R = rotation_z(turn)
    turned = rotated(assembly, R)
    N = normalizing(turned)
    turned = normalized(turned, N)
    k, shift = N[0, 0], N[:3, 3]  # the points follow the same similarity
    if turned.scale.max() > SCALE_LIMIT:
        return assembly, tokens, rank, points, normals
    new_tokens, new_rank = encode_with_order(turned)
    if len(np.unique(new_tokens, axis=0)) < len(new_tokens) or not fixed_point(new_tokens):
        return assembly, tokens, rank, points, normals
    p = (points.astype(np.float64) @ R.T * k + shift).astype(np.float32)
    n = (normals.astype(np.float64) @ R.T).astype(np.float32)
    return turned, new_tokens, new_rank, p, n


def make_sample(seed: int, n_points: int = 1024, max_primitives: int = MAX_PRIMITIVES, family: str | None = None,
                shares=None, square: bool = False) -> Sample:
    """The training sample for ``seed``.

    seed : int;  n_points : points per sample;  max_primitives : longest token sequence
    (objects are resampled, never truncated, to fit);  family : force one family;
    shares : the count buckets' weights (complexity.draw_target), the paper's by default;
    square : turned square to its upright faces, as the add-on reads it (``squared``).
    """
    object_rng, point_rng = np.random.default_rng(seed).spawn(2)
    name, assembly, tokens, rank = make_object(object_rng, max_primitives, family, shares)
    points, normals, owner = augmented_points(assembly, n_points, point_rng)
    if square:
        assembly, tokens, rank, points, normals = squared(assembly, tokens, rank, points, normals)
    return Sample(tokens, points, normals, rank[owner], name)
