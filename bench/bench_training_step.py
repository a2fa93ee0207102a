"""Training throughput: one optimizer step in float32 against the same step under bfloat16
autocast (train.py --bf16), on the same batches, alternated so that both see the same machine.

    .venv/bin/python bench/bench_training_step.py                       # the bundled model's size
    .venv/bin/python bench/bench_training_step.py --threads 2 --rounds 5
    .venv/bin/python bench/bench_training_step.py --start runs/sq21/ckpt.pt --square

Prints the median step time and samples/s for each, and the mean loss of each (the two train
the same copy of the model in turn, so the losses only say that neither has gone wrong).  The
batches are made before the clock starts: this is the model's step, not the data loader's
(train.py's samples/s is lower by what the loader takes from the same cores).
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time

import torch

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from training.data import CorpusBatches  # noqa: E402
from training.loss import PrimitiveLoss  # noqa: E402
from training.model import ModelConfig, PrimitiveTransformer  # noqa: E402
from training.train import batch_loss, load_start, optimizer_step  # noqa: E402

WEIGHTS = os.path.join(ROOT, "primitive_anything_addon", "weights")


def step(model, loss_fn, opt, batch, bf16):
    """One training step as train.py takes it (exact histories).  -> loss"""
    loss, _ = batch_loss(model, loss_fn, *batch, bf16=bf16)
    optimizer_step(model, opt, loss)
    return float(loss.detach())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--start", default=WEIGHTS, help="a checkpoint or exported weights folder (its size and weights)")
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--batches", type=int, default=4, help="distinct batches, each timed once per round")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0 = torch default)")
    ap.add_argument("--square", action="store_true", help="squared samples (train.py --square)")
    args = ap.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    start = load_start(args.start)
    cfg = ModelConfig(**start["config"])
    model = PrimitiveTransformer(cfg)
    model.load_state_dict(start["model"])
    loss_fn = PrimitiveLoss()
    opt = torch.optim.AdamW(model.parameters(), lr=1e-6)  # small: the model stays where it started
    stream = iter(CorpusBatches(5, args.batch, cfg.n_points, cfg.n_latents, cfg.max_primitives, square=args.square))
    batches = [next(stream) for _ in range(args.batches)]
    for bf16 in (False, True):  # warm-up: oneDNN picks its kernels on the first call
        step(model, loss_fn, opt, batches[0], bf16)
    times, losses = {False: [], True: []}, {False: [], True: []}
    for _ in range(args.rounds):
        for bf16 in (False, True):
            for batch in batches:
                t = time.perf_counter()
                losses[bf16].append(step(model, loss_fn, opt, batch, bf16))
                times[bf16].append(time.perf_counter() - t)
    print(f"{model.num_params() / 1e6:.2f}M parameters, batch {args.batch}, {torch.get_num_threads()} threads, "
          f"torch {torch.__version__}, {platform.processor() or platform.machine()}")
    median = {bf16: statistics.median(times[bf16]) for bf16 in times}
    for bf16 in (False, True):
        print(f"{'bfloat16 autocast' if bf16 else 'float32':18s} step {median[bf16]:.3f} s  "
              f"{args.batch / median[bf16]:6.1f} samples/s  mean loss {statistics.mean(losses[bf16]):.3f}")
    print(f"bfloat16 / float32 speed: {median[False] / median[True]:.2f}x")


if __name__ == "__main__":
    main()
