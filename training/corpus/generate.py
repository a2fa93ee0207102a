"""Write N corpus samples as .npz shards with a JSON manifest.

    python -m training.corpus.generate --count 100000 --seed 0 --out data/corpus
    python -m training.corpus.generate --count 2000 --seed 1 --out /tmp/c --workers 2

Shard ``shard-00000.npz`` holds ``shard_size`` consecutive samples (index order):

    seeds     (k,) int64          make_sample seed of each sample (stream.sample_seed)
    family    (k,) int16          index into manifest["families"]
    n_tokens  (k,) int16          rows per sample; sample j's rows start at cumsum
    tokens    (sum n_tokens, 10) uint8   tokenizer rows (every bin < 256)
    points    (k, n_points, 3) float32
    normals   (k, n_points, 3) float32
    owner     (k, n_points) uint8 (int16 when max_primitives > 255)

Sharding is by index, so ``--workers`` changes only the speed, never the bytes.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import time
from collections import Counter
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from .builders import FAMILIES
from .complexity import MAX_PRIMITIVES, bucket_of, COUNT_BUCKETS
from .sample import Sample, make_sample
from .stream import sample_seed

FORMAT = "primitive_anything.corpus"
FORMAT_VERSION = 1


def write_shard(path, samples, seeds, max_primitives):
    """Store ``samples`` (list of Sample) with their seeds in one .npz file."""
    names = list(FAMILIES)
    owner_dtype = np.uint8 if max_primitives <= 255 else np.int16
    np.savez(
        path,
        seeds=np.asarray(seeds, dtype=np.int64),
        family=np.array([names.index(s.family) for s in samples], dtype=np.int16),
        n_tokens=np.array([len(s.tokens) for s in samples], dtype=np.int16),
        tokens=np.concatenate([s.tokens for s in samples]).astype(np.uint8),
        points=np.stack([s.points for s in samples]),
        normals=np.stack([s.normals for s in samples]),
        owner=np.stack([s.owner for s in samples]).astype(owner_dtype),
    )


def read_shard(path, families=None):
    """The samples of one shard, as a list of Sample (tokens back to int64)."""
    names = list(FAMILIES) if families is None else families
    with np.load(path) as z:
        ends = np.cumsum(z["n_tokens"])
        tokens = np.split(z["tokens"].astype(np.int64), ends[:-1])
        return [
            Sample(t, z["points"][j], z["normals"][j], z["owner"][j].astype(np.int64), names[int(z["family"][j])])
            for j, t in enumerate(tokens)
        ]


def _make_shard(job):
    """Worker: generate and write one shard; returns its manifest entry and statistics."""
    out, shard, first, count, seed, n_points, max_primitives = job
    seeds = [sample_seed(seed, i) for i in range(first, first + count)]
    samples = [make_sample(s, n_points, max_primitives) for s in seeds]
    name = f"shard-{shard:05d}.npz"
    write_shard(os.path.join(out, name), samples, seeds, max_primitives)
    digest = hashlib.sha256(Path(out, name).read_bytes()).hexdigest()
    stats = {
        "families": Counter(s.family for s in samples),
        "buckets": Counter(bucket_of(len(s.tokens)) for s in samples),
        "kinds": np.bincount(np.concatenate([s.tokens[:, 0] for s in samples]), minlength=3),
    }
    return {"file": name, "first_index": first, "count": count, "sha256": digest}, stats


def generate(out, count, seed=0, shard_size=1000, n_points=1024, max_primitives=MAX_PRIMITIVES, workers=1, log=print):
    """Write ``count`` samples into ``out``; returns the manifest dict (also saved as manifest.json)."""
    os.makedirs(out, exist_ok=True)
    jobs = [
        (out, k, first, min(shard_size, count - first), seed, n_points, max_primitives)
        for k, first in enumerate(range(0, count, shard_size))
    ]
    t0 = time.perf_counter()
    entries, families, buckets, kinds = [], Counter(), Counter(), np.zeros(3, dtype=np.int64)
    with Pool(workers) if workers > 1 else _Serial() as pool:
        for entry, stats in pool.imap(_make_shard, jobs):
            entries.append(entry)
            families.update(stats["families"])
            buckets.update(stats["buckets"])
            kinds += stats["kinds"]
            log(f"{entry['file']}: {entry['first_index'] + entry['count']}/{count} samples, {time.perf_counter() - t0:.1f} s")
    seconds = time.perf_counter() - t0
    manifest = {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "command": f"python -m training.corpus.generate --count {count} --seed {seed} --out {out} "
        f"--shard-size {shard_size} --n-points {n_points} --max-primitives {max_primitives}",
        "seed": seed,
        "count": count,
        "n_points": n_points,
        "max_primitives": max_primitives,
        "families": list(FAMILIES),
        "shards": entries,
        "family_counts": dict(sorted(families.items())),
        "bucket_counts": {f"{lo}-{hi}": buckets.get(i, 0) for i, (lo, hi, _) in enumerate(COUNT_BUCKETS)},
        "kind_counts": {"cuboid": int(kinds[0]), "cylinder": int(kinds[1]), "ellipsoid": int(kinds[2])},
        "seconds": round(seconds, 2),
        "samples_per_second": round(count / max(seconds, 1e-9), 1),
    }
    with open(os.path.join(out, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
    return manifest


class _Serial:
    """Pool stand-in for one worker: no processes, same interface."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    @staticmethod
    def imap(fn, jobs):
        return map(fn, jobs)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, required=True, help="number of samples")
    ap.add_argument("--seed", type=int, default=0, help="corpus seed")
    ap.add_argument("--out", required=True, help="output folder (created)")
    ap.add_argument("--shard-size", type=int, default=1000)
    ap.add_argument("--n-points", type=int, default=1024)
    ap.add_argument("--max-primitives", type=int, default=MAX_PRIMITIVES)
    ap.add_argument("--workers", type=int, default=1, help="processes; the output does not depend on it")
    a = ap.parse_args(argv)
    m = generate(a.out, a.count, a.seed, a.shard_size, a.n_points, a.max_primitives, a.workers)
    print(f"wrote {m['count']} samples in {len(m['shards'])} shards to {a.out} ({m['samples_per_second']} samples/s)")


if __name__ == "__main__":
    main()
