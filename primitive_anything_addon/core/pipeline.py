"""Mesh in, primitives out: validation, sampling, model, refinement, back to user space.

The one entry point shared by the Blender operator, the batch script, the CLI and the
benchmarks, so that all of them give the same answer for the same input and seed.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from . import normalize, progress
from .decoding import DecodeOptions
from .price import Price
from .primitives import Assembly
from .sampling import farthest_point_order, rng_of, sample_mesh_surface
from .tokenizer import decode
from .visibility import DENSE_SAMPLES, outer_surface_mask
from .volume import orient_outward

MAX_COORDINATE = 1e18  # beyond this, float64 areas lose all precision
FLAT_RATIO = 1e-6  # thickness / size below which a mesh counts as flat
QUALITY_MODES = ("fast", "best")
MAX_ATTEMPTS = 16
# The sampled attempts when the user decodes greedily: varied enough to escape the greedy
# answer's mistakes (a part missed, one box over several parts), not so hot that they fall apart.
ATTEMPT_TEMPERATURE, ATTEMPT_TOP_P = 0.7, 0.9
SELECTION_POINTS = 2048  # input points the attempts are compared on (i.i.d., so the first ones)
# Detail 0..1 sets the price of a primitive in refinement: 0.5 is refine.PRIMITIVE_COST, each
# end is DETAIL_SPAN times cheaper (1: more, smaller parts) or dearer (0: a few big blocks).
DETAIL_SPAN = 10.0
# The decoder's part count says how detailed the shape is (log-correlation with the truth's 0.70
# on the tuning objects, refinement's own count 0.47): beyond COUNT_PRICE[0] decoded parts the
# price per part falls as (n0 / n) ** COUNT_PRICE[1].  None: one price for every object.
COUNT_PRICE = (8, 0.5)
# ... and only up to that count: parts beyond it pay the full price again (price.py: without
# the cap, completion covered a subdivided Suzanne, decoded as 21 parts, with 31 plates).
COUNT_CAP = True


def count_price_factor(n_decoded, rule=None):
    """Multiplier on the price per part for an answer the decoder gave ``n_decoded`` parts."""
    rule = COUNT_PRICE if rule is None else rule
    if not rule or n_decoded <= rule[0]:
        return 1.0
    return (rule[0] / n_decoded) ** rule[1]


class InputError(ValueError):
    """Geometry the abstraction cannot work on; the message is meant for the user."""


@dataclass
class Settings:
    """Everything a user can choose; the panel, the CLI and the batch script expose these.

    n_points : surface samples drawn from the mesh (the model reads its own trained
        count of them; refinement uses all)
    seed : one seed for sampling and decoding
    temperature, top_k, top_p : decoding (temperature 0 = greedy)
    max_primitives : upper bound on the result's size
    quality : "fast" (one pass) or "best" (best of several candidates per step)
    attempts : whole answers decoded (the first as the decoding settings say, the others
        sampled); the one that fits the input points best is kept
    refine, refine_strength : geometric refinement after decoding
    detail : 0..1, how many parts refinement keeps and adds (``primitive_cost``)
    symmetry : detect a mirror plane and make the result exactly symmetric
    snap : close small gaps between parts that nearly touch
    complete : add primitives for parts of the input left uncovered, split one that spans
        several parts and make one solid of plates that outline a part (with refine only)
    outer_only : drop samples on faces buried inside the shape (see visibility.py)
    square : read an object turned about the vertical square to the axes
        (normalize.upright_turn); results come back in its own coordinates all the same
    """

    n_points: int = 4096
    seed: int = 0
    temperature: float = 0.0
    top_k: int = 0
    top_p: float = 1.0
    max_primitives: int = 64
    quality: str = "fast"
    candidates: int = 5
    attempts: int = 4
    refine: bool = True
    refine_strength: float = 1.0
    detail: float = 0.75
    symmetry: bool = True
    snap: bool = True
    complete: bool = True
    outer_only: bool = True
    square: bool = True

    def check(self):
        if not 0 <= self.refine_strength <= 1:
            raise InputError("refine_strength must be between 0 and 1")
        if not 0 <= self.detail <= 1:
            raise InputError(f"detail must be between 0 and 1, not {self.detail!r}")
        if self.quality not in QUALITY_MODES:
            raise InputError(f"quality must be one of {', '.join(QUALITY_MODES)}, not {self.quality!r}")
        if not 256 <= self.n_points <= 200_000:
            raise InputError("n_points must be between 256 and 200000")
        if isinstance(self.attempts, bool) or int(self.attempts) != self.attempts or not 1 <= self.attempts <= MAX_ATTEMPTS:
            raise InputError(f"attempts must be a whole number from 1 to {MAX_ATTEMPTS}, not {self.attempts!r}")
        if not 1 <= self.max_primitives <= 144:
            raise InputError("max_primitives must be between 1 and 144")
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or self.seed < 0:
            raise InputError(f"seed must be a whole number >= 0, not {self.seed!r}")
        if self.temperature < 0 or not 0 < self.top_p <= 1 or self.top_k < 0:
            raise InputError("temperature >= 0, top_k >= 0 and 0 < top_p <= 1 are required")

    def primitive_cost(self):
        """What one primitive must be worth in fit score for refinement to keep or add it."""
        from .refine import PRIMITIVE_COST

        return PRIMITIVE_COST * DETAIL_SPAN ** (1 - 2 * self.detail)

    def whole_cost(self):
        """The same for the decoder's own parts kept whole (postprocess step 8): 10^detail times
        cheaper, so that at Detail 0 they pay the full price (a few big blocks still win) and at
        1 a tenth of it; the structure a right decoder finds then survives refinement.  Parts in a
        row of equal ones (rows.py) pay it too, in every answer the choice weighs."""
        return self.primitive_cost() * DETAIL_SPAN ** (-self.detail)

    def decode_options(self, attempt=0):
        """Options for one attempt: the first as set; later ones sampled, each with its own seed."""
        greedy = self.temperature <= 0
        return DecodeOptions(
            temperature=ATTEMPT_TEMPERATURE if attempt and greedy else self.temperature,
            top_k=self.top_k,
            top_p=ATTEMPT_TOP_P if attempt and greedy else self.top_p,
            seed=self.seed + attempt,
            max_primitives=self.max_primitives,
            candidates=self.candidates if self.quality == "best" else 1,
        )


@dataclass
class Result:
    """assembly: in the input's own coordinates; normalized: the same in the model frame."""

    assembly: Assembly
    normalized: Assembly
    matrix: np.ndarray  # 4x4, input coordinates -> model frame
    points: np.ndarray  # (n, 3) model-frame samples of the input
    normals: np.ndarray
    tokens: np.ndarray  # (k, 10) what the model decoded, before refinement
    timings: dict = field(default_factory=dict)

    @property
    def seconds(self):
        return sum(self.timings.values())


def check_mesh(vertices, faces):
    """Validated float64 vertices and int64 triangles, or InputError with a one-line reason."""
    v, f, _ = prepare_mesh(vertices, faces)
    return v, f


def prepare_mesh(vertices, faces):
    """check_mesh plus the model frame: (vertices, faces, 4x4 input -> model frame).

    The frame comes from the vertices the faces use, found once for both jobs.
    """
    try:
        v = np.asarray(vertices, dtype=np.float64)
        f = np.asarray(faces, dtype=np.int64)
    except (TypeError, ValueError):
        raise InputError("vertices and faces must be numeric arrays") from None
    if v.ndim != 2 or v.shape[1] != 3 or len(v) == 0:
        raise InputError("the mesh has no vertices")
    if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0:
        raise InputError("the mesh has no faces")
    if f.min() < 0 or f.max() >= len(v):
        raise InputError("faces refer to vertices that do not exist")
    used = v[np.unique(f)]
    if not np.all(np.isfinite(used)):
        raise InputError("the mesh has NaN or infinite coordinates")
    if np.abs(used).max() > MAX_COORDINATE:
        raise InputError(f"coordinates are too large (beyond {MAX_COORDINATE:g})")
    extent = used.max(0) - used.min(0)
    if extent.max() <= 0:
        raise InputError("the mesh has zero size")
    # Flatness: the smallest principal spread against the largest (rotation invariant).
    centred = (used - used.mean(0)) / extent.max()
    sv = np.linalg.svd(centred[:: max(1, len(centred) // 20000)], compute_uv=False)
    if len(sv) < 3 or sv[2] <= FLAT_RATIO * sv[0]:
        raise InputError("the mesh is flat (a single triangle or a plane); primitives need a 3D shape")
    try:
        M = normalize.normalization_matrix(used)
    except ValueError as exc:  # tiny for its distance from the origin: float64 cannot resolve it
        raise InputError(f"{exc} at this distance from the origin; move it nearer or scale it up") from None
    return v, f, M


def abstract_mesh(vertices, faces, settings: Settings | None = None, model=None) -> Result:
    """Abstract a triangle mesh (any coordinates) into primitives.

    vertices : (v, 3) float;  faces : (f, 3) int
    Raises InputError for unusable geometry and engine.WeightsError for a broken model.
    """
    settings = settings or Settings()
    settings.check()
    t0 = time.perf_counter()
    progress.stage("sampling")
    points, normals, M = input_samples(vertices, faces, settings)
    sampling = time.perf_counter() - t0
    result = abstract_points(points, normals, settings, model)
    result.timings["sampling"] = sampling
    result.matrix = M
    result.assembly = result.normalized.transformed(np.linalg.inv(M))
    return result


def input_samples(vertices, faces, settings: Settings):
    """The mesh's surface samples in the model frame, as abstract_mesh reads them: on the
    outer surface (Settings.outer_only), with normals that point out (volume.orient_outward),
    in a frame turned square to the object's upright faces (Settings.square).

    -> points (n, 3), normals (n, 3), M (4x4, input coordinates -> model frame)
    """
    v, f, M = prepare_mesh(vertices, faces)
    count = max(settings.n_points, DENSE_SAMPLES) if settings.outer_only else settings.n_points
    try:
        points, normals = sample_mesh_surface(normalize.apply(M, v), f, count, seed=settings.seed)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    if settings.outer_only:  # samples are i.i.d., so the first kept ones are a fair subset
        keep = outer_surface_mask(points)
        points, normals = points[keep][: settings.n_points], normals[keep][: settings.n_points]
    turn = normalize.upright_turn(normals) if settings.square else 0.0
    if turn:  # the samples of the turned mesh are these samples, turned: no second draw
        used = np.zeros(len(v), dtype=bool)
        used[f.ravel()] = True  # the frame is the used vertices' (prepare_mesh), without a second sort
        T = normalize.turned_frame(normalize.apply(M, v[used]), turn)
        points, normals, M = normalize.apply(T, points), normalize.apply_normals(T, normals), T @ M
    return points, orient_outward(points, normals, settings.seed), M


def abstract_points(points, normals, settings: Settings | None = None, model=None) -> Result:
    """Abstract surface samples already in the model frame (see normalize.py)."""
    from .engine import load_model

    settings = settings or Settings()
    model = model or load_model()
    timings = {}
    t = time.perf_counter()
    progress.stage("model")
    sub = decoder_samples(points, model, settings.seed)
    tokens, assembly = best_attempt(model, points, normals, sub, settings)
    timings["model"] = time.perf_counter() - t
    assembly = postprocess_stage(assembly, points, normals, settings, timings)
    return Result(assembly, assembly, np.eye(4), points, normals, tokens, timings)


def decoder_samples(points, model, seed=0):
    """Which of ``points`` the model reads: model.n_points of them at random, ordered so that
    the first model.n_latents are farthest-point samples (its prefix queries).  -> (k,) index"""
    rng = rng_of(seed)
    pick = rng.permutation(len(points))[: model.n_points]
    return pick[farthest_point_order(points[pick], model.n_latents, rng)]


def best_attempt(model, points, normals, sub, settings):
    """Decode settings.attempts answers from the samples ``sub`` (side by side, one batch);
    keep the best-fitting one.

    -> (tokens, assembly).  A weak model's greedy answer is often one sample away from a
    much better one; the fit score (fit.py) is cheap next to refinement and needs no truth.
    """
    from .fit import score

    answers = model.generate_many(points[sub], normals[sub], [settings.decode_options(k) for k in range(settings.attempts)])
    if settings.attempts == 1:
        return answers[0], decode(answers[0])
    best = None
    for tokens in answers:
        assembly = decode(tokens)
        s = score(assembly, points[:SELECTION_POINTS], settings.seed) if len(assembly) else np.inf
        if best is None or s < best[0]:
            best = (s, tokens, assembly)
    return best[1], best[2]


def postprocess_stage(assembly, points, normals, settings, timings, details=None):
    """Refinement, symmetry, completion and snapping as the settings say (timed under "refine").

    details : a dict to receive postprocess's info (the answers weighed and which was kept)
    """
    from .postprocess import postprocess

    t = time.perf_counter()
    factor = count_price_factor(len(assembly))
    cost = settings.primitive_cost() * factor
    if factor < 1 and COUNT_CAP:
        cost = Price(cost, len(assembly), settings.primitive_cost())
    if settings.refine or settings.symmetry or settings.snap:
        assembly, info = postprocess(assembly, points, normals, refine=settings.refine and settings.refine_strength > 0,
                                     symmetry=settings.symmetry, snap=settings.snap, complete=settings.complete,
                                     strength=settings.refine_strength, max_primitives=settings.max_primitives,
                                     seed=settings.seed, measure=False, cost=cost,
                                     whole_cost=settings.whole_cost() * factor)
        if details is not None:
            details.update(info)
    timings["refine"] = time.perf_counter() - t
    return assembly
