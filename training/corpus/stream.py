"""Sample seeds and on-the-fly streams: the same samples the shard writer stores.

Sample ``i`` of a corpus with seed ``S`` is ``make_sample(sample_seed(S, i))``, whether it
was written to a shard or generated during training, so a run can switch between the two
without changing its data.  A torch ``IterableDataset`` wraps ``stream`` directly:

    class Corpus(torch.utils.data.IterableDataset):
        def __iter__(self):
            info = torch.utils.data.get_worker_info()
            worker, workers = (info.id, info.num_workers) if info else (0, 1)
            return stream(seed=0, start=worker, step=workers)
"""
from __future__ import annotations

import itertools

import numpy as np

from .complexity import MAX_PRIMITIVES
from .sample import Sample, make_sample


def sample_seed(seed: int, index: int) -> int:
    """Seed of sample ``index`` in corpus ``seed``: independent streams via SeedSequence."""
    state = np.random.SeedSequence([int(seed), int(index)]).generate_state(1, np.uint64)[0]
    return int(state >> np.uint64(1))  # fits a signed int64 (shard storage)


def stream(seed=0, start=0, stop=None, step=1, n_points=1024, max_primitives=MAX_PRIMITIVES):
    """Yield samples ``start, start + step, ...`` (below ``stop``, or forever) of corpus ``seed``."""
    indices = itertools.count(start, step) if stop is None else range(start, stop, step)
    for i in indices:
        yield make_sample(sample_seed(seed, i), n_points, max_primitives)


def batches(samples, size):
    """Group an iterable of samples into lists of ``size`` (the last one may be shorter)."""
    it = iter(samples)
    while True:
        chunk = list(itertools.islice(it, size))
        if not chunk:
            return
        yield chunk


__all__ = ["Sample", "sample_seed", "stream", "batches"]
