"""Batches for training, generated on the fly from the procedural corpus.

Sample i of a run is ``make_sample(train_seed(data_seed, i))``: a pure function of its
index, so a resumed run continues with exactly the samples it had not seen, and the
validation/test seeds (below TRAIN_SEED_BASE) never overlap with training.
"""
from __future__ import annotations

import numpy as np
import torch

from primitive_anything_addon.core import tokenizer as tok
from primitive_anything_addon.core.sampling import farthest_point_order

TRAIN_SEED_BASE = 1_000_000_000  # training seeds: data_seed * BASE + index (data_seed >= 1)
VALIDATION_SEED = 10_000_000  # held-out objects: VALIDATION_SEED + k; bench/ tests on 10_500_000 + k
JITTER_BINS = 1.5  # std of a jittered history attribute, in bins (jitter_history)


def train_seed(data_seed, index):
    return int(data_seed) * TRAIN_SEED_BASE + int(index)


def model_input(points, normals, n_latents, seed=0):
    """Order points so that the first n_latents are farthest-point samples (the queries)."""
    order = farthest_point_order(points, n_latents, seed)
    return points[order].astype(np.float32), normals[order].astype(np.float32)


def collate(samples, n_latents):
    """List of corpus samples -> padded tensors (points, normals, rows, lengths)."""
    n = max(1, max(len(s.tokens) for s in samples))
    B = len(samples)
    rows = np.zeros((B, n, 10), dtype=np.int64)
    lengths = np.zeros(B, dtype=np.int64)
    pts, nrm = [], []
    for b, s in enumerate(samples):
        rows[b, : len(s.tokens)] = s.tokens
        lengths[b] = len(s.tokens)
        p, q = model_input(s.points, s.normals, n_latents, seed=b)
        pts.append(p), nrm.append(q)
    return (torch.from_numpy(np.stack(pts)), torch.from_numpy(np.stack(nrm)), torch.from_numpy(rows), torch.from_numpy(lengths))


class CorpusBatches(torch.utils.data.IterableDataset):
    """Endless batches; samples are grouped by length (a pool at a time) to cut padding.

    start, stride: this stream reads sample indices start, start + stride, ... so that
    several ranks / loader workers split one sequence without overlap.
    """

    def __init__(self, data_seed, batch_size, n_points, n_latents, max_primitives, start=0, stride=1, pool=8,
                 shares=None, square=False):
        super().__init__()
        self.data_seed, self.batch_size, self.shares, self.square = data_seed, batch_size, shares, square
        self.n_points, self.n_latents, self.max_primitives = n_points, n_latents, max_primitives
        self.start, self.stride, self.pool = start, stride, pool

    def __iter__(self):
        from training.corpus import make_sample

        info = torch.utils.data.get_worker_info()
        w, nw = (info.id, info.num_workers) if info else (0, 1)
        index = self.start + w * self.stride
        step = self.stride * nw
        pool_rng = np.random.default_rng(self.start + w)
        while True:
            samples = []
            for _ in range(self.batch_size * self.pool):
                seed = train_seed(self.data_seed, index)
                samples.append(make_sample(seed, n_points=self.n_points, max_primitives=self.max_primitives,
                                           shares=self.shares, square=self.square))
                index += step
            samples.sort(key=lambda s: len(s.tokens))
            batches = [samples[i : i + self.batch_size] for i in range(0, len(samples), self.batch_size)]
            for k in pool_rng.permutation(len(batches)):
                yield collate(batches[k], self.n_latents)


def jitter_history(rows, p, generator=None):
    """The primitives so far as a decoder would have emitted them: each, with probability p,
    moved by a bin or two in translation, rotation and scale.

    Teacher forcing shows the trunk only exact histories; at inference its own slightly-off
    primitives come back as input, and a trunk that never saw one may repeat or lose a part.
    The targets stay exact.  rows (B, n, 10) long -> the same, jittered.
    """
    if p <= 0:
        return rows
    B, n = rows.shape[:2]
    hit = torch.rand((B, n, 1), generator=generator, device=rows.device) < p
    step = torch.randn((B, n, 9), generator=generator, device=rows.device) * JITTER_BINS
    moved = rows[..., 1:] + torch.where(hit, step.round().long(), torch.zeros_like(rows[..., 1:]))
    t = moved[..., 0:3].clamp(0, tok.N_TRANSLATION - 1)
    r = moved[..., 3:6] % tok.N_ROTATION  # angles wrap
    s = moved[..., 6:9].clamp(0, tok.N_SCALE - 1)
    return torch.cat([rows[..., :1], t, r, s], dim=-1)


@torch.no_grad()
def own_history(model, points, normals, rows, p, generator=None):
    """The primitives so far with a share p of them replaced by the model's own predictions.

    Scheduled sampling in two passes (one teacher-forced pass without gradients, then the
    trained pass reading the mixture): at inference the trunk reads what it emitted itself,
    and bench/bench_history.py shows that a right history mostly fixes when to stop.  Each
    prediction is the argmax of the cascaded heads at that step, each attribute given the
    true ones before it (a greedy decoder's answer, short of decoding).  The targets stay
    exact.  rows (B, n, 10) long -> the same, mixed.
    """
    if p <= 0:
        return rows
    out = model(points, normals, rows)
    guess = torch.cat([out["class"].argmax(-1, keepdim=True), out["t"].argmax(-1), out["r"].argmax(-1),
                       out["s"].argmax(-1)], dim=-1)
    hit = torch.rand(rows.shape[:2] + (1,), generator=generator, device=rows.device) < p
    return torch.where(hit, guess, rows)


def validation_samples(count, n_points, max_primitives, offset=0, square=False):
    from training.corpus import make_sample

    return [make_sample(VALIDATION_SEED + offset + k, n_points=n_points, max_primitives=max_primitives, square=square)
            for k in range(count)]
