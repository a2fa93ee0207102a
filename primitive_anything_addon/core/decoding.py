"""Sampling filters over logits: small pure functions, independent of the network."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class DecodeOptions:
    """How the engine turns logits into primitives.

    temperature : 0 means greedy (argmax); otherwise softmax(logits / temperature)
    top_k : keep the k most likely bins (0 = all)
    top_p : keep the smallest set of bins with this much probability (1 = all)
    seed : random seed for sampling
    max_primitives : hard stop (also capped by the model's trained length)
    min_primitives : EOS is ignored before this many primitives (an empty answer helps no one)
    candidates : "best of several" mode: when a new primitive does not bring the
        primitives closer to the input points, draw up to this many candidates at
        temperature 1 and keep the best (1 = off)
    """

    temperature: float = 0.0
    top_k: int = 0
    top_p: float = 1.0
    seed: int = 0
    max_primitives: int = 96
    min_primitives: int = 1
    candidates: int = 1


def softmax(x, axis=-1):
    z = x - x.max(axis=axis, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=axis, keepdims=True)


def filter_top_k(logits, k):
    """Logits with all but the k largest (per row) set to -inf."""
    if k <= 0 or k >= logits.shape[-1]:
        return logits
    kth = np.partition(logits, -k, axis=-1)[..., -k, None]
    return np.where(logits < kth, -np.inf, logits)


def filter_top_p(logits, p):
    """Nucleus filter: keep the most likely bins until their probability reaches p."""
    if p >= 1.0:
        return logits
    order = np.argsort(-logits, axis=-1)
    probs = np.take_along_axis(softmax(logits), order, axis=-1)
    before = np.cumsum(probs, axis=-1) - probs  # mass strictly before each bin
    drop_sorted = before >= p
    drop = np.zeros_like(drop_sorted)
    np.put_along_axis(drop, order, drop_sorted, axis=-1)
    return np.where(drop, -np.inf, logits)


def choose(logits, temperature, top_k, top_p, rng):
    """Pick one bin per row of ``logits`` (…, n_bins) -> (…,) int."""
    return choose_each(logits[None], temperature, top_k, top_p, [rng])[0]


def choose_each(logits, temperature, top_k, top_p, rngs):
    """``choose`` for several sequences at once, each drawing from its own random stream.

    logits (m, …, n_bins), rngs m generators -> (m, …) int.  Sequence i gets exactly what
    choose(logits[i], …, rngs[i]) gives: the filters work row by row, and each stream draws
    the same numbers in the same shape.
    """
    if temperature <= 0:
        return np.argmax(logits, axis=-1)
    z = filter_top_p(filter_top_k(logits / temperature, top_k), top_p)
    probs = softmax(z)
    u = np.stack([rng.random(probs.shape[1:-1] + (1,)) for rng in rngs])
    idx = (np.cumsum(probs, axis=-1) < u).sum(-1)
    return np.minimum(idx, logits.shape[-1] - 1)
