"""Validation loss of trained weights: the number train.py logs, over several Gumbel seeds.

    .venv/bin/python -m training.evaluate primitive_anything_addon/weights runs/cand14 --seeds 8

Each argument is an exported weights folder or a torch checkpoint.  The Chamfer term draws
Gumbel noise, so one evaluation is one draw; every model here sees the same draws (seeds
0..N-1 on the same samples), and the differences to the first model are paired.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np
import torch

from primitive_anything_addon.core.engine import CONFIG_FILE
from training.data import validation_samples
from training.export import load_start
from training.loss import PrimitiveLoss
from training.model import ModelConfig, PrimitiveTransformer
from training.train import CHAMFER_WEIGHT, VAL_COUNT, validate


def load(path):
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no weights folder or checkpoint there")
    start = load_start(path)
    model = PrimitiveTransformer(ModelConfig(**start["config"]))
    model.load_state_dict(start["model"])
    return model


def evaluate(paths, seeds=8, val_count=VAL_COUNT, chamfer_weight=CHAMFER_WEIGHT, square=False):
    """-> [(path, {part: (seeds,) array})] for each model, on the same samples and draws."""
    models = [load(p) for p in paths]
    cfg = models[0].cfg
    if any((m.cfg.n_points, m.cfg.max_primitives, m.cfg.n_latents) != (cfg.n_points, cfg.max_primitives, cfg.n_latents)
           for m in models):
        raise ValueError("the models read different points or sequence lengths; compare like with like")
    val = validation_samples(val_count, cfg.n_points, cfg.max_primitives, square=square)
    loss_fn = PrimitiveLoss(chamfer_weight=chamfer_weight)
    device = torch.device("cpu")
    out = []
    for path, model in zip(paths, models):
        runs = [validate(model, loss_fn, val, cfg.n_latents, device, seed=s) for s in range(seeds)]
        out.append((path, {k: np.array([r[k] for r in runs]) for k in runs[0]}))
    return out


def report(results):
    lines = []
    base = results[0][1]["loss"]
    keys = [k for k in results[0][1] if k != "loss"]
    lines.append("| weights | loss, seed 0 | loss, mean +- sd over seeds | minus the first, mean [min, max] | "
                 + " | ".join(keys) + " |")
    lines.append("|---" * (4 + len(keys)) + "|")
    for path, parts in results:
        loss, diff = parts["loss"], parts["loss"] - base
        lines.append(f"| {path} | {loss[0]:.4f} | {loss.mean():.4f} +- {loss.std():.4f} | "
                     f"{diff.mean():+.4f} [{diff.min():+.4f}, {diff.max():+.4f}] | "
                     + " | ".join(f"{parts[k].mean():.4f}" for k in keys) + " |")
    return "\n".join(lines)


def record(path, parts, seeds, val_count, square=False):
    """Keep the evaluation in an exported folder's model.json, beside the one draw training logged."""
    config = os.path.join(path, CONFIG_FILE)
    with open(config, encoding="utf-8") as fh:
        meta = json.load(fh)
    meta.setdefault("training", {})["validation_over_seeds"] = {
        "seeds": seeds, "val_count": val_count, "square": square, "loss_sd": round(float(parts["loss"].std()), 4),
        **{k: round(float(v.mean()), 4) for k, v in parts.items()}}
    tmp = config + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(meta, fh, indent=2)
    os.replace(tmp, config)


def main(argv=None):
    ap = argparse.ArgumentParser(description="validation loss of trained weights, over several Gumbel seeds")
    ap.add_argument("weights", nargs="+", help="exported weights folders or torch checkpoints; the first is the baseline")
    ap.add_argument("--seeds", type=int, default=8, help="Gumbel seeds (0..N-1), the same for every model")
    ap.add_argument("--val-count", type=int, default=VAL_COUNT, help="held-out samples, as train.py --val-count")
    ap.add_argument("--chamfer-weight", type=float, default=CHAMFER_WEIGHT, help="as train.py --chamfer-weight")
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0 = torch default)")
    ap.add_argument("--square", action="store_true", help="the held-out samples turned square, as train.py --square")
    ap.add_argument("--record", action="store_true", help="write each folder's result into its model.json")
    args = ap.parse_args(argv)
    if args.seeds < 1 or args.val_count < 1:
        ap.error("--seeds and --val-count must be at least 1")
    if args.threads:
        torch.set_num_threads(args.threads)
    try:
        results = evaluate(args.weights, args.seeds, args.val_count, args.chamfer_weight, args.square)
    except (FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(report(results))
    if args.record:
        for path, parts in results:
            if os.path.isdir(path):
                record(path, parts, args.seeds, args.val_count, args.square)
    return 0


if __name__ == "__main__":
    sys.exit(main())
