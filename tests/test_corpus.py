"""Training corpus: determinism, valid canonical tokens, union sampling, coverage, statistics.

    .venv/bin/python -m pytest tests/test_corpus.py -q
"""
from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from primitive_anything_addon.core.canonical import canonicalize
from primitive_anything_addon.core.normalize import upright_turn
from primitive_anything_addon.core.primitives import CUBOID, CYLINDER, Assembly, exact_bounds, inside_canonical
from primitive_anything_addon.core.sampling import sample_union_surface
from primitive_anything_addon.core.tokenizer import encode, decode, encode_with_order
from primitive_anything_addon.preview import render_assembly, write_png
from training.corpus import FAMILIES, make_object, make_sample
from training.corpus import augment as aug
from training.corpus.complexity import COUNT_BUCKETS
from training.corpus.generate import generate, read_shard
from training.corpus.geometry import hidden_primitives
from training.corpus.pose import SCALE_LIMIT
from training.corpus.sample import clean
from training.corpus.stream import sample_seed, stream

SEEDS = range(120)
CLEAN = aug.AugmentConfig(jitter_p=0, normal_noise_p=0, missing_p=0, scan_p=0, uneven_p=0, thin_p=0, flip_p=0)


def object_of(seed, **kw):
    """The object half of make_sample(seed): same generator split."""
    return make_object(np.random.default_rng(seed).spawn(2)[0], **kw)


def wrapped(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def assert_valid(s, n_points=1024, max_primitives=144):
    t = s.tokens
    assert t.dtype == np.int64 and t.ndim == 2 and t.shape[1] == 10
    assert 1 <= len(t) <= max_primitives
    d = decode(t)
    c = canonicalize(d)
    assert np.abs(wrapped(c.rotation - d.rotation)).max() < 1e-6, "decoded rotation not canonical"
    assert np.abs(c.scale - d.scale).max() < 1e-9, "decoded scale not canonical"
    assert (d.scale > 0).all() and (np.abs(d.translation) <= 1).all()
    assert np.array_equal(encode(d), t), "tokens are not ordered/canonical rows"
    assert s.points.shape == (n_points, 3) and s.normals.shape == (n_points, 3) and s.owner.shape == (n_points,)
    assert s.points.dtype == np.float32 and s.normals.dtype == np.float32
    assert np.isfinite(s.points).all() and np.isfinite(s.normals).all()
    assert np.allclose(np.linalg.norm(s.normals, axis=1), 1, atol=1e-5)
    assert s.owner.min() >= 0 and s.owner.max() < len(t)
    assert s.family in FAMILIES


# -- determinism ----------------------------------------------------------------------------
def test_same_seed_same_sample():
    for seed in (0, 1, 12345, 2**40 + 7):
        a, b = make_sample(seed), make_sample(seed)
        assert a.family == b.family
        for x, y in ((a.tokens, b.tokens), (a.points, b.points), (a.normals, b.normals), (a.owner, b.owner)):
            assert np.array_equal(x, y)


def test_object_does_not_depend_on_point_count():
    for seed in (3, 4):
        assert np.array_equal(make_sample(seed, n_points=256).tokens, make_sample(seed, n_points=2048).tokens)


def test_different_seeds_differ():
    assert len({make_sample(s).tokens.tobytes() for s in range(20)}) == 20


# -- validity -------------------------------------------------------------------------------
def test_samples_are_valid():
    for seed in SEEDS:
        assert_valid(make_sample(seed))


def test_tokens_equal_tokenizer_encode_and_rank_maps_rows():
    for seed in range(40):
        _, a, tokens, rank = object_of(seed)
        assert np.array_equal(tokens, encode(a))
        again, rank2 = encode_with_order(a)
        assert np.array_equal(again, tokens) and np.array_equal(rank, rank2)
        for i in range(0, len(a), max(1, len(a) // 5)):  # row rank[i] is primitive i's row
            assert np.array_equal(tokens[rank[i]], encode(a.subset([i]))[0])


def test_scales_stay_inside_the_scale_range():
    for seed in SEEDS:
        _, a, _, _ = object_of(seed)
        assert a.scale.max() <= SCALE_LIMIT
        lo, hi = exact_bounds(a)
        extent = hi.max(0) - lo.min(0)
        assert abs(extent.max() - 1.6) < 1e-9 and np.allclose((hi.max(0) + lo.min(0)) / 2, 0, atol=1e-9)


def test_owner_points_lie_on_their_token_primitive():
    """Clean points sit on the surface of the token row they name (to within quantization)."""
    for seed in range(30):
        _, a, tokens, rank = object_of(seed)
        p, n, o = aug.augmented_points(a, 512, np.random.default_rng(seed), CLEAN)
        q = a.to_local(p.astype(np.float64))[np.arange(len(p)), o]  # canonical coords on the owner
        tol = 1e-6 / a.scale[o].min(1)  # float32 points, divided by thin half-extents
        assert (np.abs(q).max(1) <= 1 + tol).all()
        box = a.kinds[o] == CUBOID
        assert (np.abs(np.abs(q[box]).max(1) - 1) <= tol[box]).all()
        # The decoded (quantized) row, grown by the worst rounding of translation, scale and a
        # 1-degree turn, still holds the points: owner names the right row.
        d = decode(tokens)
        d.scale += 0.0078 * 2 + 0.03 * d.scale.max(1, keepdims=True)
        inside = inside_canonical(d.to_local(p)[np.arange(len(p)), rank[o]], d.kinds[rank[o]])
        assert inside.all()


def test_squared_samples_are_the_object_turned_as_the_pipeline_reads_it():
    """square=True: the sample turned about z until its upright faces meet the axes, the
    same object in a frame of its own, with the tokens and owners following."""
    turned = 0
    for seed in range(40):
        plain, sq = make_sample(seed), make_sample(seed, square=True)
        assert_valid(sq)
        assert sq.family == plain.family and len(sq.tokens) == len(plain.tokens)
        assert upright_turn(sq.normals) == 0.0  # read square: nothing left to turn
        if np.array_equal(sq.tokens, plain.tokens):
            assert np.array_equal(sq.points, plain.points)  # round, already square, or not encodable turned
            continue
        turned += 1
        # one similarity about z maps the plain points onto the squared ones
        a, b = plain.points.astype(np.float64), sq.points.astype(np.float64)
        a0, b0 = a - a.mean(0), b - b.mean(0)
        k = np.linalg.norm(b0) / np.linalg.norm(a0)
        u, _, vt = np.linalg.svd(a0[:, :2].T @ b0[:, :2])
        R = (u @ vt).T
        assert abs(np.linalg.det(R) - 1) < 1e-6
        assert np.abs(k * a0[:, :2] @ R.T - b0[:, :2]).max() < 1e-4
        assert np.abs(k * a0[:, 2] - b0[:, 2]).max() < 1e-4
        assert np.allclose(sq.normals[:, 2], plain.normals[:, 2], atol=1e-5)
        # owners follow the re-sorted rows: a point lies on the decoded row it names
        d = decode(sq.tokens)
        d.scale += 0.0078 * 2 + 0.03 * d.scale.max(1, keepdims=True)
        own = inside_canonical(d.to_local(b)[np.arange(len(b)), sq.owner], d.kinds[sq.owner])
        assert own.mean() > 0.99  # jitter may move a point off its part; a wrong owner, most of them
    assert turned >= 25


def test_max_primitives_resamples_instead_of_truncating():
    for seed in range(40):
        s = make_sample(seed, n_points=128, max_primitives=24)
        assert_valid(s, 128, 24)


# -- union sampling ---------------------------------------------------------------------------
def chair_like():
    """A seat resting on four legs and a back standing on the seat: coplanar contacts only."""
    k = [CUBOID] * 5 + [CYLINDER]
    t = [[0, 0, 0.45], [0.2, 0.2, 0.2], [-0.2, 0.2, 0.2], [0.2, -0.2, 0.2], [-0.2, -0.2, 0.2], [0, 0.2, 0.75]]
    s = [[0.25, 0.25, 0.05], [0.03, 0.03, 0.2], [0.03, 0.03, 0.2], [0.03, 0.03, 0.2], [0.03, 0.03, 0.2], [0.05, 0.05, 0.25]]
    return Assembly(k, t, np.zeros((6, 3)), s)


def test_union_drops_coplanar_contact():
    a = chair_like()
    p, n, o = sample_union_surface(a, 4000, 0)
    # No sample on the seat's underside above a leg top, none on a leg's top face, none on the
    # seat top under the back's foot, none on the back's bottom cap.
    leg_tops = (np.abs(p[:, 2] - 0.4) < 1e-9) & (np.abs(np.abs(p[:, 0]) - 0.2) < 0.03) & (np.abs(np.abs(p[:, 1]) - 0.2) < 0.03)
    assert not leg_tops.any()
    seat_top = (np.abs(p[:, 2] - 0.5) < 1e-9) & ((p[:, 0] ** 2 + (p[:, 1] - 0.2) ** 2) < 0.05**2 * 0.98)
    assert not seat_top.any()
    assert ((o == 0) & (np.abs(p[:, 2] - 0.5) < 1e-9)).any()  # the rest of the seat top is kept
    assert (o >= 1).sum() > 0 and set(np.unique(o)) == set(range(6))


def test_hidden_and_duplicate_parts_are_dropped():
    big, inner, twin = [0, 0, 0], [0.1, 0, 0], [0.0, 0.6, 0]
    a = Assembly([CUBOID] * 4, [big, inner, twin, twin], np.zeros((4, 3)), [[0.5] * 3, [0.1] * 3, [0.1] * 3, [0.1] * 3])
    assert hidden_primitives(a, 0).tolist() == [False, True, False, False]
    kept, tokens, rank = clean(a, np.random.default_rng(0))
    assert len(kept) == 2 and len(tokens) == 2


# -- augmentation ---------------------------------------------------------------------------------
@pytest.mark.parametrize("step", ["jitter", "normal_noise", "missing", "scan", "uneven", "thin", "flip"])
def test_each_augmentation_keeps_contract(step):
    _, a, _, _ = object_of(5, family="bookshelf")
    cfg = replace(CLEAN, **{f"{step}_p": 1.0})
    p, n, o = aug.augmented_points(a, 600, np.random.default_rng(1), cfg)
    assert p.shape == (600, 3) and n.shape == (600, 3) and o.shape == (600,)
    assert np.isfinite(p).all() and np.allclose(np.linalg.norm(n, axis=1), 1, atol=1e-5)
    assert o.min() >= 0 and o.max() < len(a)
    if step in ("missing", "scan"):
        assert len(np.unique(p, axis=0)) > 590  # topped up from fresh samples, not repeats


def test_thin_parts_become_sheets():
    a = Assembly([CUBOID], [[0, 0, 0]], [[0, 0, 0]], [[0.5, 0.5, 0.005]])
    p, n, o = aug.augmented_points(a, 300, np.random.default_rng(0), replace(CLEAN, thin_p=1.0))
    assert np.allclose(p[:, 2], 0, atol=1e-9)
    assert np.allclose(np.abs(n[:, 2]), 1) and len(np.unique(np.sign(n[:, 2]))) == 1  # one side


# -- coverage and statistics -------------------------------------------------------------------
def test_family_coverage():
    assert len(FAMILIES) >= 30
    groups = {f.group for f in FAMILIES.values()}
    assert {"furniture", "household", "vehicle", "structure", "character", "tool", "weapon", "instrument", "plant", "random"} <= groups
    for k, name in enumerate(FAMILIES):
        s = make_sample(1000 + k, n_points=128, family=name)
        assert s.family == name
        assert_valid(s, 128)


def test_statistics_match_the_paper():
    counts, kinds = [], np.zeros(3)
    for seed in range(2000):
        _, a, tokens, _ = object_of(seed)
        counts.append(len(tokens))
        kinds += np.bincount(tokens[:, 0], minlength=3)
    counts = np.array(counts)
    for lo, hi, p in COUNT_BUCKETS:
        share = np.mean((counts >= lo) & (counts <= hi))
        assert abs(share - p) < 0.03, (lo, hi, share)
    mix = kinds / kinds.sum()
    assert abs(mix[0] - 0.85) < 0.03 and abs(mix[1] - 0.12) < 0.03 and abs(mix[2] - 0.03) < 0.015, mix
    assert counts.max() <= 144 and counts.min() >= 1


# -- shards, streams, pictures -------------------------------------------------------------------
def test_shards_round_trip(tmp_path):
    m = generate(str(tmp_path), count=5, seed=9, shard_size=3, n_points=64, log=lambda *_: None)
    assert [s["count"] for s in m["shards"]] == [3, 2]
    assert json.loads((tmp_path / "manifest.json").read_text())["count"] == 5
    back = read_shard(tmp_path / "shard-00000.npz") + read_shard(tmp_path / "shard-00001.npz")
    for i, s in enumerate(back):
        ref = make_sample(sample_seed(9, i), n_points=64)
        assert s.family == ref.family
        for x, y in ((s.tokens, ref.tokens), (s.points, ref.points), (s.normals, ref.normals), (s.owner, ref.owner)):
            assert np.array_equal(x, y)


def test_stream_matches_indexed_samples():
    got = [s.tokens for s in stream(seed=4, start=1, stop=6, step=2, n_points=32)]
    want = [make_sample(sample_seed(4, i), n_points=32).tokens for i in (1, 3, 5)]
    assert all(np.array_equal(a, b) for a, b in zip(got, want)) and len(got) == 3


def test_render_writes_png(tmp_path):
    img = render_assembly(chair_like(), size=48)
    assert img.shape == (48, 48, 3) and (img < 1).any()
    write_png(tmp_path / "x.png", img)
    assert (tmp_path / "x.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
