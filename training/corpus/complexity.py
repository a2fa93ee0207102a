"""How many primitives a sample has, and which family builds it.

The paper's data: 62% of assemblies have fewer than 24 primitives, 18.5% have 24-48 and
the rest up to 144.  A sample first draws a target count from that distribution, then a
family whose range holds it, and builds with the target as ``budget``.  A template lands
near its budget but not on it; when the finished object (after dropping hidden and
duplicate parts) leaves the target's bucket or exceeds ``max_primitives``, the sampler
draws again, and after a few misses it asks a free composition, which hits the count
exactly.  So objects are resampled, never truncated.
"""
from __future__ import annotations

import numpy as np

from . import catalog  # noqa: F401  (registers every family)
from .builders import FAMILIES, Family

# (lowest, highest, probability) per bucket; the paper's split.
COUNT_BUCKETS = ((1, 23, 0.62), (24, 48, 0.185), (49, 144, 0.195))
MAX_PRIMITIVES = COUNT_BUCKETS[-1][1]
TEMPLATE_TRIES = 4  # template draws before falling back on a free composition
FALLBACKS = ("random_attached", "random_stack", "random_scatter")
UNDERSHOOT = 0.6
RANDOM_SHARE = 0.2  # free compositions among first draws


def _count_weights(lo, hi):
    """Within-bucket shape: flat, but 1 and 2 primitives rarer, and long tails thinning as 1/sqrt(n)."""
    n = np.arange(lo, hi + 1, dtype=np.float64)
    w = np.where(n <= 2, 0.5, 1.0) if lo == 1 else 1.0 / np.sqrt(n)
    return n.astype(np.int64), w / w.sum()


_SHAPES = [_count_weights(lo, hi) for lo, hi, _ in COUNT_BUCKETS]


def bucket_of(count):
    """Index into COUNT_BUCKETS of a primitive count."""
    for i, (lo, hi, _) in enumerate(COUNT_BUCKETS):
        if lo <= count <= hi:
            return i
    raise ValueError(f"{count} primitives is outside 1..{MAX_PRIMITIVES}")


def check_shares(shares):
    """``shares`` as a list of one weight >= 0 per COUNT_BUCKETS entry, not all 0, or ValueError."""
    weights = list(shares)
    if len(weights) != len(COUNT_BUCKETS) or min(weights) < 0 or sum(weights) <= 0:
        raise ValueError(f"shares must be {len(COUNT_BUCKETS)} weights >= 0, not all 0; got {shares!r}")
    return weights


def draw_target(rng, max_primitives=MAX_PRIMITIVES, shares=None):
    """A primitive count from the paper's distribution, restricted to <= max_primitives.

    shares : optional weight of each of COUNT_BUCKETS instead of the paper's (a run that
        dwells on objects of many parts); the shape within a bucket stays the same
    """
    weights = [p for _, _, p in COUNT_BUCKETS] if shares is None else check_shares(shares)
    probs = np.array([w if lo <= max_primitives else 0.0 for (lo, _, _), w in zip(COUNT_BUCKETS, weights)])
    b = int(rng.choice(len(COUNT_BUCKETS), p=probs / probs.sum()))
    counts, w = _SHAPES[b]
    keep = counts <= max_primitives
    w = w * keep
    return int(rng.choice(counts, p=w / w.sum()))


def count_probability():
    """P(target = n) for n = 0..MAX_PRIMITIVES under the paper's distribution, (145,)."""
    p = np.zeros(MAX_PRIMITIVES + 1)
    for (lo, hi, share), (counts, w) in zip(COUNT_BUCKETS, _SHAPES):
        p[counts] += share * w
    return p


def coverage(fam: Family, p=None):
    """Probability that a drawn target falls in the family's range."""
    p = count_probability() if p is None else p
    return float(p[fam.sizes[0] : fam.sizes[1] + 1].sum())


def _pick_weights():
    """Per-family pick weight: its own weight over its coverage.

    A family that only makes 2-5 primitives (a mug) is eligible for few targets; dividing
    by coverage keeps it from being crowded out by families that reach every count.
    """
    p = count_probability()
    return {name: f.weight / max(coverage(f, p), 1e-3) for name, f in FAMILIES.items()}


PICK_WEIGHTS = _pick_weights()


def eligible(count, group=None):
    """Families whose declared range holds ``count`` (templates, or only ``group``) and pick weights."""
    fams = [
        f for f in FAMILIES.values()
        if f.sizes[0] <= count <= f.sizes[1] and ((f.group != "random") if group is None else (f.group == group))
    ]
    return fams, np.array([PICK_WEIGHTS[f.name] for f in fams])


def pick_family(rng, count, random_share=RANDOM_SHARE):
    """A family for a target count: free compositions ``random_share`` of the time, else a template."""
    fams, w = eligible(count)
    if rng.random() < random_share or not fams:
        fams, w = eligible(count, group="random")
    return fams[int(rng.choice(len(fams), p=w / w.sum()))]


def propose(rng, target, family: str | None = None, attempt=0):
    """Build an object for a target primitive count: (family name, Parts).

    Attempts below TEMPLATE_TRIES ask a family whose range holds the target; later ones
    a free composition, which hits the target exactly.  family : force one family (tests,
    reports); later attempts halve its budget.
    """
    if family is not None:
        fam: Family = FAMILIES[family]
        return fam.name, fam.build(rng, max(fam.sizes[0], target >> min(attempt, 8)))
    if attempt < TEMPLATE_TRIES:
        fam = pick_family(rng, target)
    else:
        fam = FAMILIES[FALLBACKS[int(rng.integers(len(FALLBACKS)))]]
    return fam.name, fam.build(rng, target)


def accept(count, target, max_primitives=MAX_PRIMITIVES, forced=False):
    """Whether a finished object with ``count`` primitives serves a draw of ``target``.

    Same bucket, and in the wide top bucket at least UNDERSHOOT of the target: templates
    tend to fall short of large budgets, which would starve the 100-144 range.
    """
    if not 1 <= count <= max_primitives:
        return False
    if forced:
        return True
    return bucket_of(count) == bucket_of(target) and (target <= COUNT_BUCKETS[1][1] or count >= UNDERSHOOT * target)
