"""Post-processing keeps small-but-distinct parts: the gap guard, far clusters, overhangs."""
from __future__ import annotations

import numpy as np

from primitive_anything_addon.core import complete as completion
from primitive_anything_addon.core.fit import Layout, evaluate, farthest
from primitive_anything_addon.core.primitives import Assembly
from primitive_anything_addon.core.refine import GAP_GUARD, prune_primitives
from primitive_anything_addon.core.sampling import sample_union_surface

from shapes import cloud  # tests/shapes.py


def thin_legged_table(leg=0.012):
    """A big top and four thin legs: each leg holds few of the surface points."""
    legs = [[x, y, -0.35] for x in (0.5, -0.5) for y in (0.5, -0.5)]
    return Assembly([0] * 5, [[0, 0, 0.05]] + legs, np.zeros((5, 3)),
                    [[0.6, 0.6, 0.05]] + [[leg, leg, 0.35]] * 4)


def _gap(a, points):
    return farthest(evaluate(a, Layout.of(a.kinds, 0), points))


def test_a_thin_leg_survives_pruning():
    table = thin_legged_table()
    pts, _ = cloud(table)
    ev = evaluate(table, Layout.of(table.kinds, 0), pts)
    cost = 0.02  # worth more than a leg's share of the mean: unguarded, the legs go
    unguarded, removed = prune_primitives(table, pts, ev.score, cost=cost, guard=np.inf)
    assert removed >= 1
    kept, removed = prune_primitives(table, pts, ev.score, cost=cost)
    assert removed == 0 and len(kept) == 5
    assert _gap(kept, pts) < GAP_GUARD < _gap(unguarded, pts)


def test_a_small_far_cluster_is_completed():
    table = thin_legged_table(leg=0.004)
    pts, nrm = cloud(table, 4096)
    start = table.subset([0, 1, 2, 3])  # the leg at (-0.5, -0.5) missing
    bare = completion.uncovered(start, pts)
    assert bare.sum() < completion.MIN_CLUSTER * len(pts)  # too few for an ordinary cluster
    new = completion.propose(start, pts, nrm)
    assert len(new) >= 1
    assert np.linalg.norm(new.translation[:, :2] - [-0.5, -0.5], axis=1).min() < 0.05


def test_a_box_over_two_legs_and_the_air_between_is_replaced():
    legs = Assembly([0, 0], [[-0.5, 0, 0], [0.5, 0, 0]], np.zeros((2, 3)), [[0.05, 0.05, 0.5]] * 2)
    pts, nrm = cloud(legs)
    slab = Assembly([0], [[0, 0, 0]], [[0, 0, 0]], [[0.55, 0.05, 0.5]])  # both legs in one box
    out, info = completion.complete(slab, pts, nrm, replace=0, rounds=0)
    assert info["rounds"] >= 1
    assert _gap(out, pts) < completion.OVERHANG < _gap(slab, pts)
    assert not np.any(np.all(np.abs(out.translation[:, :1]) < 0.2, axis=1) & (out.scale[:, 0] > 0.2))


def test_mirrored_legs_survive_group_pruning():
    table = thin_legged_table()
    pts, _ = cloud(table)
    score = evaluate(table, Layout.of(table.kinds, 0), pts).score
    groups = [(0,), (1, 3), (2, 4)]  # the top alone, the legs in mirror pairs about x = 0
    unguarded = completion.prune_groups(table, pts, groups, score, cost=0.02)
    assert len(unguarded) < 5
    kept = completion.prune_groups(table, pts, groups, score, cost=0.02, guard=GAP_GUARD)
    assert len(kept) == 5
    assert _gap(kept, pts) < GAP_GUARD < _gap(unguarded, pts)


def test_pruning_groups_that_share_a_member():
    """A mirror match that is not mutual gives groups sharing a primitive: dropping one group
    must leave the rest of the other (it raised ValueError once)."""
    from primitive_anything_addon.core import complete as completion

    a = Assembly([0] * 5, [[0, 0, 0], [0.02, 0, 0], [0.04, 0, 0], [0, 0.6, 0], [0, -0.6, 0]], np.zeros((5, 3)),
                 [[0.2, 0.2, 0.2]] * 3 + [[0.1, 0.1, 0.1]] * 2)
    pts, _, _ = sample_union_surface(a.subset([0, 3, 4]), 1500, 0)
    out = completion.prune_groups(a, pts, [(0, 1), (1, 2), (3,), (4,)], budget=0.0, cost=0.01)
    assert len(out) == 3  # the duplicates go, the two small boxes stay
