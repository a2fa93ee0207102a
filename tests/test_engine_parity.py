"""The NumPy engine reproduces the torch model: same logits, same greedy sequence, and
cached decoding equals uncached decoding."""
import numpy as np
import pytest

torch = pytest.importorskip("torch")

from primitive_anything_addon.core.decoding import DecodeOptions  # noqa: E402
from primitive_anything_addon.core.engine import Model, WeightsError, load_model  # noqa: E402
from training.export import export_model  # noqa: E402
from training.model import ModelConfig, PrimitiveTransformer  # noqa: E402

TINY = ModelConfig(n_points=64, n_latents=8, max_primitives=12, width=32, depth=2, heads=4, fourier=2)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    torch.manual_seed(0)
    model = PrimitiveTransformer(TINY).eval()
    with torch.no_grad():  # larger weights than the init so that logits differ a lot
        for p in model.parameters():
            p.add_(torch.randn_like(p) * 0.3)
        model.head_eos.proj.bias.fill_(-2.0)  # decode several primitives before stopping
    out = tmp_path_factory.mktemp("weights")
    export_model(model, str(out), dtype=np.float32)
    return model, load_model(str(out)), out


def cloud(seed=0, n=64):
    rng = np.random.default_rng(seed)
    p = rng.uniform(-0.8, 0.8, (n, 3)).astype(np.float32)
    q = rng.normal(size=(n, 3)).astype(np.float32)
    return p, q / np.linalg.norm(q, axis=1, keepdims=True)


def rows_example(rng, n):
    return np.stack([rng.integers(0, 3, n), *[rng.integers(0, 128, n) for _ in range(3)],
                     *[rng.integers(0, 180, n) for _ in range(3)], *[rng.integers(0, 128, n) for _ in range(3)]], 1)


def test_logits_match_torch(tiny):
    torch_model, np_model, _ = tiny
    p, q = cloud()
    rows = rows_example(np.random.default_rng(1), 5)
    with torch.no_grad():
        ref = torch_model(torch.tensor(p)[None], torch.tensor(q)[None], torch.tensor(rows)[None])
    got = np_model.logits(p, q, rows)
    for key in ("eos", "class", "t", "r", "s"):
        np.testing.assert_allclose(got[key], ref[key][0].numpy(), rtol=1e-3, atol=1e-4, err_msg=key)


def test_greedy_sequence_matches_torch(tiny):
    torch_model, np_model, _ = tiny
    for seed in range(3):
        p, q = cloud(seed)
        ref = torch_model.generate_greedy(torch.tensor(p), torch.tensor(q))
        got = np_model.generate(p, q, DecodeOptions())
        assert len(ref) > 0
        np.testing.assert_array_equal(got, ref)


def test_cached_equals_uncached(tiny):
    _, np_model, _ = tiny
    p, q = cloud(5)
    for opts in (DecodeOptions(), DecodeOptions(temperature=0.8, top_k=20, top_p=0.9, seed=3)):
        a = np_model.generate(p, q, opts, use_cache=True)
        b = np_model.generate(p, q, opts, use_cache=False)
        np.testing.assert_array_equal(a, b)


def test_answers_side_by_side_equal_answers_alone(tiny):
    """generate_many: each answer is the one its options give alone, and the uncached reference's,
    however the answers end (EOS, their own maximum, the candidates mode) and in any order."""
    _, np_model, _ = tiny
    p, q = cloud(8)
    options = [DecodeOptions(), DecodeOptions(temperature=1.2, top_p=0.95, seed=1),
               DecodeOptions(temperature=1.0, top_k=5, seed=2, max_primitives=3),
               DecodeOptions(temperature=0.9, seed=4, candidates=3, max_primitives=7),
               DecodeOptions(temperature=1.5, seed=5, min_primitives=4), DecodeOptions(max_primitives=0)]
    many = np_model.generate_many(p, q, options)
    assert len({len(a) for a in many}) >= 4  # they end at different steps, so the batch narrows
    for got, o in zip(many, options):
        np.testing.assert_array_equal(got, np_model.generate(p, q, o, use_cache=False))
    backwards = np_model.generate_many(p, q, options[::-1])[::-1]
    for a, b in zip(many, backwards):
        np.testing.assert_array_equal(a, b)


def test_sampling_is_seeded(tiny):
    _, np_model, _ = tiny
    p, q = cloud(6)
    opts = DecodeOptions(temperature=1.0, seed=11)
    np.testing.assert_array_equal(np_model.generate(p, q, opts), np_model.generate(p, q, opts))


def test_best_of_candidates_runs(tiny):
    _, np_model, _ = tiny
    p, q = cloud(7)
    rows = np_model.generate(p, q, DecodeOptions(candidates=5, max_primitives=6))
    assert rows.shape[1] == 10 and len(rows) <= 6


def test_missing_and_corrupt_weights(tmp_path, tiny):
    with pytest.raises(WeightsError, match="missing"):
        load_model(str(tmp_path / "nowhere"))
    _, _, good = tiny
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "model.json").write_text((good / "model.json").read_text())
    (bad / "model.npz").write_bytes(b"not a zip file")
    with pytest.raises(WeightsError, match="corrupt"):
        load_model(str(bad))


def test_model_from_arrays_alone(tiny):
    torch_model, _, _ = tiny
    flat = {k: v.numpy() for k, v in torch_model.state_dict().items() if k != "embed.axis"}
    m = Model(TINY.to_dict(), flat)
    p, q = cloud(2)
    assert np.array_equal(m.generate(p, q), torch_model.generate_greedy(torch.tensor(p), torch.tensor(q)))
