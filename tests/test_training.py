"""Training code on tiny models: the loss falls, a run resumes where it stopped, the
exported weights load in the NumPy engine, and DDP runs with two CPU processes."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from primitive_anything_addon.core.engine import load_model  # noqa: E402
from training.data import (TRAIN_SEED_BASE, VALIDATION_SEED, CorpusBatches, jitter_history, own_history,  # noqa: E402
                           train_seed)
from training.export import chain, main as export_main  # noqa: E402
from training.loss import PrimitiveLoss, euler_to_matrix  # noqa: E402
from training.model import ModelConfig, PrimitiveTransformer  # noqa: E402
from training.train import batch_loss, main as train_main  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TINY = ["--width", "32", "--depth", "2", "--heads", "4", "--n-points", "64", "--n-latents", "8",
        "--max-primitives", "24", "--batch", "4", "--workers", "0", "--val-count", "8", "--fourier", "2"]


def test_torch_euler_matches_core():
    from primitive_anything_addon.core.primitives import euler_to_matrix as np_euler

    e = np.random.default_rng(0).uniform(-3, 3, (50, 3))
    np.testing.assert_allclose(euler_to_matrix(torch.tensor(e)).numpy(), np_euler(e), atol=1e-12)


def test_seed_ranges_are_disjoint():
    assert train_seed(1, 0) == TRAIN_SEED_BASE > VALIDATION_SEED + 10**6


def test_batches_have_padding_and_lengths():
    pts, nrm, rows, lengths = next(iter(CorpusBatches(1, 4, 64, 8, 24, pool=2)))
    assert pts.shape == (4, 64, 3) and rows.shape[0] == 4 and rows.shape[2] == 10
    assert int(lengths.max()) == rows.shape[1] and int(lengths.min()) >= 1


def test_count_shares_steer_the_stream_to_objects_of_many_parts():
    from training.corpus.complexity import draw_target

    lengths = next(iter(CorpusBatches(1, 4, 64, 8, 96, pool=1, shares=(0, 0, 1))))[3]
    assert int(lengths.min()) >= 49  # one row per primitive
    rng = np.random.default_rng(0)
    assert max(draw_target(rng, 96, (1, 0, 0)) for _ in range(200)) <= 23
    with pytest.raises(ValueError, match="shares must be 3 weights"):
        draw_target(rng, 96, (1, 1))


def test_jittered_history_stays_in_range():
    from primitive_anything_addon.core import tokenizer as tok

    g = torch.Generator().manual_seed(0)
    rows = torch.stack([torch.randint(0, 3, (8, 40)), *[torch.randint(0, n, (8, 40)) for n in
                        [tok.N_TRANSLATION] * 3 + [tok.N_ROTATION] * 3 + [tok.N_SCALE] * 3]], dim=-1)
    rows[0, :, 1:] = 0  # edge bins: clamped (t, s) or wrapped (r), never out of range
    assert jitter_history(rows, 0.0) is rows
    out = jitter_history(rows, 0.5, g)
    assert out.shape == rows.shape and out.dtype == rows.dtype and torch.equal(out[..., 0], rows[..., 0])
    for lo, n in ((1, tok.N_TRANSLATION), (4, tok.N_ROTATION), (7, tok.N_SCALE)):
        assert int(out[..., lo:lo + 3].min()) >= 0 and int(out[..., lo:lo + 3].max()) < n
    moved = (out != rows)[..., 1:].any(-1).float().mean()
    assert 0.35 < float(moved) < 0.55  # about half the primitives, by a bin or two
    assert float((out - rows)[..., 1:4].abs().float().mean()) < 2.0


def test_own_history_mixes_the_models_predictions_into_the_history():
    torch.manual_seed(0)
    cfg = ModelConfig(n_points=64, n_latents=8, max_primitives=24, width=32, depth=2, heads=4, fourier=2)
    model = PrimitiveTransformer(cfg)
    pts, nrm, rows, _ = next(iter(CorpusBatches(1, 4, 64, 8, 24, pool=1)))
    assert own_history(model, pts, nrm, rows, 0.0) is rows
    out = model(pts, nrm, rows)
    guess = torch.cat([out["class"].argmax(-1, keepdim=True), out["t"].argmax(-1), out["r"].argmax(-1),
                       out["s"].argmax(-1)], dim=-1)
    assert torch.equal(own_history(model, pts, nrm, rows, 1.0), guess)  # every one the model's own
    half = own_history(model, pts, nrm, rows, 0.5, torch.Generator().manual_seed(0))
    assert half.shape == rows.shape and half.dtype == rows.dtype and not half.requires_grad
    from_guess = (half == guess).all(-1) & (guess != rows).any(-1)
    from_rows = (half == rows).all(-1) & (guess != rows).any(-1)
    assert bool((from_guess | from_rows | (guess == rows).all(-1)).all())  # each row whole from one or the other
    assert 0.3 < float(from_guess.sum()) / float((guess != rows).any(-1).sum()) < 0.7


def test_a_run_with_its_own_history_trains(tmp_path):
    out = str(tmp_path / "run")
    train_main(["--out", out, "--steps", "3", "--val-every", "3", "--own-history", "0.3"] + TINY)
    log = [json.loads(line) for line in open(os.path.join(out, "log.jsonl"))]
    assert log[-1]["step"] == 3 and np.isfinite(log[-1]["val_loss"])


def test_a_run_on_squared_samples_trains_and_says_so(tmp_path):
    out = str(tmp_path / "run")
    train_main(["--out", out, "--steps", "2", "--val-every", "2", "--square"] + TINY)
    log = [json.loads(line) for line in open(os.path.join(out, "log.jsonl"))]
    assert log[-1]["step"] == 2 and np.isfinite(log[-1]["val_loss"])
    assert json.load(open(os.path.join(out, "config.json")))["args"]["square"] is True


def test_bf16_autocast_gives_the_float32_loss_closely_and_the_run_says_so(tmp_path):
    torch.manual_seed(0)
    cfg = ModelConfig(n_points=64, n_latents=8, max_primitives=24, width=32, depth=2, heads=4, fourier=2)
    model, loss_fn = PrimitiveTransformer(cfg), PrimitiveLoss()
    batch = next(iter(CorpusBatches(1, 4, 64, 8, 24, pool=1)))
    losses = []
    for bf16 in (False, True):
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            assert (model(*batch[:3])["t"].dtype == torch.bfloat16) is bf16
        torch.manual_seed(1)  # the same Gumbel draw for both
        losses.append(float(batch_loss(model, loss_fn, *batch, bf16=bf16)[0]))
    assert losses[1] == pytest.approx(losses[0], rel=0.02) and losses[1] != losses[0]
    out = str(tmp_path / "run")
    train_main(["--out", out, "--steps", "2", "--val-every", "2", "--bf16"] + TINY)
    log = [json.loads(line) for line in open(os.path.join(out, "log.jsonl"))]
    assert log[-1]["step"] == 2 and np.isfinite(log[-1]["val_loss"])
    assert json.load(open(os.path.join(out, "config.json")))["args"]["bf16"] is True


def test_loss_decreases_on_a_fixed_batch():
    torch.manual_seed(0)
    cfg = ModelConfig(n_points=64, n_latents=8, max_primitives=24, width=32, depth=2, heads=4, fourier=2)
    model, loss_fn = PrimitiveTransformer(cfg), PrimitiveLoss()
    batch = next(iter(CorpusBatches(1, 4, 64, 8, 24, pool=1)))
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    losses = []
    for _ in range(30):
        loss, _ = loss_fn(model(*batch[:3]), batch[2], batch[3])
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert losses[-1] < 0.6 * losses[0]


def test_resume_and_export(tmp_path):
    out = str(tmp_path / "run")
    train_main(["--out", out, "--steps", "4", "--val-every", "2"] + TINY)
    first = torch.load(os.path.join(out, "ckpt.pt"), weights_only=False)
    assert first["step"] == 4
    train_main(["--out", out, "--steps", "6", "--val-every", "2"] + TINY)
    second = torch.load(os.path.join(out, "ckpt.pt"), weights_only=False)
    assert second["step"] == 6 and second["data_base"] > first["data_base"]
    log = [json.loads(line) for line in open(os.path.join(out, "log.jsonl"))]
    assert [r["step"] for r in log if "val_loss" in r] == [2, 4, 6]
    export_main([os.path.join(out, "ckpt.pt"), "--out", str(tmp_path / "w")])
    model = load_model(str(tmp_path / "w"))
    assert model.meta["training"]["steps"] == 6 and model.config["width"] == 32
    assert model.meta["training"]["validation_step"] == 6
    segments = model.meta["training"]["segments"]  # both command lines: the record covers the whole run
    assert [s["start_step"] for s in segments] == [0, 4] and "--steps 6" in segments[1]["command"]


def test_a_new_run_can_start_from_another_runs_weights(tmp_path):
    first, second = str(tmp_path / "a"), str(tmp_path / "b")
    train_main(["--out", first, "--steps", "3", "--val-every", "3"] + TINY)
    # the model size comes from the checkpoint, whatever the flags say
    train_main(["--out", second, "--steps", "2", "--val-every", "2", "--data-seed", "2",
                "--init-from", os.path.join(first, "ckpt.pt")] + TINY[:1] + ["64"] + TINY[2:])
    a = torch.load(os.path.join(first, "ckpt.pt"), weights_only=False)
    b = torch.load(os.path.join(second, "ckpt.pt"), weights_only=False)
    assert b["step"] == 2 and b["config"] == a["config"] and b["config"]["width"] == 32
    moved = [not torch.equal(a["model"][k], b["model"][k]) for k in a["model"]]
    assert any(moved)  # it trained from there ...
    fresh = PrimitiveTransformer(ModelConfig(**a["config"])).state_dict()
    near = sum(float((b["model"][k] - a["model"][k]).abs().sum()) for k in a["model"])
    far = sum(float((b["model"][k] - fresh[k]).abs().sum()) for k in a["model"])
    assert near < far  # ... not from a fresh initialization
    assert b["training_info"]["init_from"]["step"] == 3 and b["training_info"]["data_seed"] == 2
    train_main(["--out", second, "--steps", "3", "--val-every", "3", "--data-seed", "2"] + TINY)  # resumes
    c = torch.load(os.path.join(second, "ckpt.pt"), weights_only=False)
    assert c["step"] == 3 and c["training_info"]["init_from"]["step"] == 3


def test_exported_weights_count_every_run_they_started_from(tmp_path):
    """model.json's own steps and minutes are the last run's; its lineage sums the chain."""
    a, b, c = (str(tmp_path / n) for n in "abc")
    train_main(["--out", a, "--steps", "3", "--val-every", "3"] + TINY)
    export_main([os.path.join(a, "ckpt.pt"), "--out", str(tmp_path / "wa")])
    # one run starts from the exported folder, the next from that run's checkpoint
    train_main(["--out", b, "--steps", "2", "--val-every", "2", "--data-seed", "2", "--init-from", str(tmp_path / "wa")] + TINY)
    train_main(["--out", c, "--steps", "4", "--val-every", "2", "--data-seed", "3",
                "--init-from", os.path.join(b, "ckpt.pt")] + TINY)
    export_main([os.path.join(c, "ckpt.pt"), "--out", str(tmp_path / "wc")])
    training = load_model(str(tmp_path / "wc")).meta["training"]
    batch = training["batch"]
    assert training["steps"] == 4
    total = training["lineage"]
    assert (total["runs"], total["steps"], total["samples"]) == (3, 9, 9 * batch)
    minutes = [torch.load(os.path.join(d, "ckpt.pt"), weights_only=False)["elapsed_s"] / 60 for d in (a, b, c)]
    assert total["training_minutes"] == pytest.approx(sum(minutes), abs=0.3)


def test_a_new_run_can_start_from_exported_weights(tmp_path):
    """The checkpoint can be lost (it is not in git); the bundled fp16 weights are enough."""
    from training.export import import_weights

    first = str(tmp_path / "a")
    train_main(["--out", first, "--steps", "3", "--val-every", "3"] + TINY)
    export_main([os.path.join(first, "ckpt.pt"), "--out", str(tmp_path / "w")])
    a = torch.load(os.path.join(first, "ckpt.pt"), weights_only=False)
    start = import_weights(str(tmp_path / "w"))
    assert start["step"] == 3 and start["config"] == a["config"]
    for k, v in a["model"].items():  # fp16 rounding only; the recomputed buffer exactly
        torch.testing.assert_close(start["model"][k], v, atol=1e-3, rtol=1e-3)
    second = str(tmp_path / "b")
    train_main(["--out", second, "--steps", "2", "--val-every", "2", "--data-seed", "2", "--history-noise", "0.3",
                "--init-from", str(tmp_path / "w")] + TINY)
    b = torch.load(os.path.join(second, "ckpt.pt"), weights_only=False)
    assert b["step"] == 2 and b["training_info"]["init_from"]["step"] == 3
    config = tmp_path / "w" / "model.json"
    config.write_text(json.dumps({**json.loads(config.read_text()), "format_version": 99}))
    with pytest.raises(ValueError, match="format"):
        import_weights(str(tmp_path / "w"))


def test_ddp_two_cpu_processes(tmp_path):
    out = str(tmp_path / "ddp")
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node", "2", "--master_port", "29517",
           "-m", "training.train", "--out", out, "--steps", "3", "--val-every", "3", "--backend", "gloo"] + TINY
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr[-2000:]
    ckpt = torch.load(os.path.join(out, "ckpt.pt"), weights_only=False)
    assert ckpt["step"] == 3 and ckpt["training_info"]["batch"] == 8
    # A time budget stops both ranks at the same step (rank 0 alone stopping would hang the other)
    # and the last weights are scored.
    timed = cmd[:cmd.index("--out") + 1] + [str(tmp_path / "timed"), "--steps", "100000", "--minutes", "0.05",
                                             "--val-every", "100000", "--backend", "gloo"] + TINY
    proc = subprocess.run(timed, cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr[-2000:]
    ckpt = torch.load(str(tmp_path / "timed" / "ckpt.pt"), weights_only=False)
    assert ckpt["step"] >= 1 and ckpt["training_info"]["steps"] == ckpt["step"]


def test_a_new_run_can_read_more_points_through_more_queries(tmp_path):
    """No weight depends on the point or query count, so --reencode changes them on a trained model."""
    first, second = str(tmp_path / "a"), str(tmp_path / "b")
    train_main(["--out", first, "--steps", "2", "--val-every", "2"] + TINY)
    train_main(["--out", second, "--steps", "2", "--val-every", "2", "--data-seed", "2", "--reencode", "96", "12",
                "--init-from", os.path.join(first, "ckpt.pt")] + TINY)
    a = torch.load(os.path.join(first, "ckpt.pt"), weights_only=False)
    b = torch.load(os.path.join(second, "ckpt.pt"), weights_only=False)
    assert (b["config"]["n_points"], b["config"]["n_latents"]) == (96, 12)
    assert {k: v for k, v in b["config"].items() if k not in ("n_points", "n_latents")} == \
        {k: v for k, v in a["config"].items() if k not in ("n_points", "n_latents")}
    assert b["model"].keys() == a["model"].keys()
    assert all(b["model"][k].shape == a["model"][k].shape for k in a["model"])
    with pytest.raises(SystemExit):  # a new model has --n-points and --n-latents for that
        train_main(["--out", str(tmp_path / "c"), "--steps", "1", "--reencode", "96", "12"] + TINY)


def test_validation_is_the_same_draw_every_time_and_evaluate_pairs_models(tmp_path, capsys):
    """The Chamfer term's Gumbel noise is seeded in validation, so two checkpoints compare on the
    same draws, and training's own random stream is not moved by a validation."""
    from training.data import validation_samples
    from training.evaluate import main as evaluate_main
    from training.train import validate

    torch.manual_seed(0)
    cfg = ModelConfig(n_points=64, n_latents=8, max_primitives=24, width=32, depth=2, heads=4, fourier=2)
    model, loss_fn = PrimitiveTransformer(cfg), PrimitiveLoss(chamfer_weight=2.0)
    val = validation_samples(4, 64, 24)
    cpu = torch.device("cpu")
    state = torch.get_rng_state()
    a, b = validate(model, loss_fn, val, 8, cpu), validate(model, loss_fn, val, 8, cpu)
    assert torch.equal(torch.get_rng_state(), state)
    assert a == b
    assert validate(model, loss_fn, val, 8, cpu, seed=1)["cd"] != a["cd"]  # another draw, not a constant

    path = str(tmp_path / "tiny.pt")
    torch.save({"config": cfg.to_dict(), "model": model.state_dict()}, path)
    assert evaluate_main([path, path, "--seeds", "3", "--val-count", "4"]) == 0
    rows = capsys.readouterr().out.strip().splitlines()[2:]
    assert len(rows) == 2 and "+0.0000 [+0.0000, +0.0000]" in rows[1]  # the same model, the same draws
    assert f"| {a['loss']:.4f} |" in rows[0]  # seed 0 is the number train.py logs
    export_dir = str(tmp_path / "w")
    from training.export import export_model

    export_model(model, export_dir, {"steps": 0})
    assert evaluate_main([export_dir, "--seeds", "2", "--val-count", "4", "--record"]) == 0
    kept = json.load(open(os.path.join(export_dir, "model.json")))["training"]["validation_over_seeds"]
    assert kept["seeds"] == 2 and kept["loss"] > 0 and set(kept) >= {"loss_sd", "cd", "eos"}
    assert load_model(export_dir).config["width"] == 32  # the engine still reads the folder
    assert evaluate_main([str(tmp_path / "missing")]) == 2
    assert "no weights folder or checkpoint" in capsys.readouterr().err


def test_a_run_leaves_no_progress_thread_behind(tmp_path):
    """tqdm's monitor thread, once started, lives as long as the process; in the test run it woke
    beside bpy's operators and crashed the process (blender_tests run after these)."""
    import threading

    tqdm = pytest.importorskip("tqdm")
    train_main(["--out", str(tmp_path / "run"), "--steps", "2", "--val-every", "2"] + TINY)
    assert not tqdm.tqdm._instances
    assert not [t for t in threading.enumerate() if type(t).__name__ == "TMonitor" and t.is_alive()]


def test_the_training_head_goes_on_from_the_bundled_weights():
    """training/lineage keeps the newest run's export, bundled or not, because checkpoints are
    not in git and a session's runs die with it; the next run starts from it (--init-from)."""
    head_dir = os.path.join(ROOT, "training", "lineage")
    with open(os.path.join(head_dir, "model.json"), encoding="utf-8") as fh:
        head = json.load(fh)
    with open(os.path.join(ROOT, "primitive_anything_addon", "weights", "model.json"), encoding="utf-8") as fh:
        bundled = json.load(fh)
    assert head["model"] == bundled["model"]
    # The bundled run is the head itself or one of its ancestors, so training never forks away from it.
    assert bundled["training"] in list(chain(head["training"]))
    assert head["training"]["lineage"]["steps"] >= bundled["training"]["lineage"]["steps"]
    model = load_model(head_dir)
    assert model.meta["model"] == bundled["model"]
