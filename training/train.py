"""Train the primitive transformer on the procedural corpus; resumable, CPU or GPU, DDP-ready.

    nohup .venv/bin/python -m training.train --out runs/main --minutes 100 > train.log 2>&1 &
    torchrun --nproc_per_node 2 -m training.train --out runs/ddp --backend gloo   # several processes

Re-running the same command resumes from <out>/ckpt.pt.  Every --ckpt-minutes the model,
optimizer and data position are saved; --minutes bounds the wall-clock time of this run.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from dataclasses import fields, replace

import numpy as np
import torch
import torch.distributed as dist

from training.corpus.complexity import COUNT_BUCKETS, check_shares
from training.data import CorpusBatches, collate, jitter_history, own_history, validation_samples
from training.export import load_start, run_record
from training.loss import PrimitiveLoss
from training.model import ModelConfig, PrimitiveTransformer

RESUME_JUMP = 1_000_000  # sample indices skipped at each resume, so no sample is seen twice
CHAMFER_WEIGHT = 2.0  # the loss's weight on the Chamfer term (the bundled weights' setting); training.evaluate too
VAL_COUNT = 64  # held-out validation samples


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description="train the primitive transformer")
    ap.add_argument("--out", required=True, help="run directory (checkpoint, log, config)")
    ap.add_argument("--steps", type=int, default=6000, help="total optimizer steps (sets the LR schedule)")
    ap.add_argument("--minutes", type=float, default=0, help="training time budget over all resumed segments; the LR schedule follows it (0 = none)")
    ap.add_argument("--batch", type=int, default=32, help="samples per step per process")
    ap.add_argument("--lr", type=float, default=6e-4)
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--weight-decay", type=float, default=0.05)
    ap.add_argument("--chamfer-weight", type=float, default=CHAMFER_WEIGHT)
    ap.add_argument("--data-seed", type=int, default=1)
    ap.add_argument("--history-noise", type=float, default=0.0,
                    help="share of the primitives so far the trunk reads jittered (data.jitter_history; 0 = exact)")
    ap.add_argument("--own-history", type=float, default=0.0,
                    help="share of the primitives so far the trunk reads as the model's own predictions "
                         "(scheduled sampling, data.own_history; 0 = the truth)")
    ap.add_argument("--count-shares", type=float, nargs=3, metavar=("FEW", "SOME", "MANY"), default=None,
                    help="weights of the " + ", ".join(f"{lo}-{hi}" for lo, hi, _ in COUNT_BUCKETS)
                         + " primitive buckets in the training stream (default the paper's "
                         + " ".join(f"{p:g}" for _, _, p in COUNT_BUCKETS) + "; validation keeps the paper's)")
    ap.add_argument("--square", action="store_true",
                    help="train and validate on samples turned square to their upright faces, as the add-on reads "
                         "every input (corpus.sample.squared)")
    ap.add_argument("--bf16", action="store_true",
                    help="the model's forward pass under bfloat16 autocast (weights, optimizer, loss and "
                         "validation stay float32): 1.75x the samples/s on CPUs with AVX512-BF16, slower without")
    ap.add_argument("--workers", type=int, default=1, help="data loader processes per training process")
    ap.add_argument("--val-every", type=int, default=250)
    ap.add_argument("--val-count", type=int, default=VAL_COUNT)
    ap.add_argument("--ckpt-minutes", type=float, default=5)
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0 = torch default)")
    ap.add_argument("--backend", default=None, help="DDP backend (default: nccl on GPU, gloo on CPU)")
    ap.add_argument("--init-from", default=None,
                    help="a new run (step 0, fresh optimizer and schedule) starting from this checkpoint's "
                         "weights and model size, or from an exported weights folder (the bundled "
                         "primitive_anything_addon/weights); use another --data-seed so no sample is seen twice")
    ap.add_argument("--reencode", type=int, nargs=2, metavar=("POINTS", "LATENTS"), default=None,
                    help="with --init-from: read POINTS points through LATENTS queries instead of the start's "
                         "counts (no weight depends on either, so a trained model can learn to use more)")
    for f in fields(ModelConfig):  # model size flags, e.g. --width 192 --depth 6
        ap.add_argument("--" + f.name.replace("_", "-"), type=type(f.default), default=f.default)
    args = ap.parse_args(argv)
    if args.count_shares:
        try:  # here, not as a loader worker's traceback
            check_shares(args.count_shares)
        except ValueError as exc:
            ap.error(f"--count-shares: {exc}")
    if args.reencode and not args.init_from:
        ap.error("--reencode changes a trained model's encoder counts: it needs --init-from "
                 "(a new model takes --n-points and --n-latents)")
    return args


def lr_at(step, args, elapsed_s=0.0):
    """Warmup, then cosine to 5% over whichever runs out first: steps or --minutes."""
    if step < args.warmup:
        return args.lr * (step + 1) / args.warmup
    progress = (step - args.warmup) / max(1, args.steps - args.warmup)
    if args.minutes:
        progress = max(progress, elapsed_s / (args.minutes * 60))
    progress = min(1.0, progress)
    return args.lr * (0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * progress)))


def setup_distributed(args):
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world > 1:
        backend = args.backend or ("nccl" if torch.cuda.is_available() else "gloo")
        dist.init_process_group(backend)
        return dist.get_rank(), world
    return 0, 1


def device_for(rank):
    if torch.cuda.is_available():
        torch.cuda.set_device(rank % torch.cuda.device_count())
        return torch.device("cuda", rank % torch.cuda.device_count())
    return torch.device("cpu")


@torch.no_grad()
def validate(model, loss_fn, val, n_latents, device, seed=0):
    """Teacher-forced validation loss (and per-part losses) on fixed held-out samples.

    The Chamfer term draws Gumbel noise; unseeded, it moved the loss by +-0.03 between two
    evaluations of one model, more than a segment's gain.  A fixed seed makes two checkpoints
    comparable; training's own random stream is left where it was.
    """
    model.eval()
    totals, count = {}, 0
    with torch.random.fork_rng(devices=[device] if device.type == "cuda" else []):
        torch.manual_seed(seed)
        for i in range(0, len(val), 16):
            pts, nrm, rows, lengths = (t.to(device) for t in collate(val[i : i + 16], n_latents))
            loss, parts = loss_fn(model(pts, nrm, rows), rows, lengths)
            for k, v in {"loss": float(loss), **parts}.items():
                totals[k] = totals.get(k, 0.0) + v * len(lengths)
            count += len(lengths)
    model.train()
    return {k: v / count for k, v in totals.items()}


def batch_loss(net, loss_fn, pts, nrm, rows, lengths, history=None, bf16=False):
    """One batch's loss, the forward pass under bfloat16 autocast with ``bf16`` (--bf16).

    The loss reads float32 logits: its Gumbel bins and Chamfer distances are fine differences.
    -> (loss, parts)
    """
    with torch.autocast(pts.device.type, dtype=torch.bfloat16, enabled=bf16):
        out = net(pts, nrm, rows, history)
    return loss_fn({k: v.float() for k, v in out.items()}, rows, lengths)


def optimizer_step(model, opt, loss):
    """Backward, gradients clipped to norm 1, one AdamW step."""
    opt.zero_grad(set_to_none=True)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
    opt.step()


def save(path, model, opt, step, args, data_base, started_step, training_info, elapsed_s):
    tmp = path + ".tmp"
    torch.save(
        {
            "model": model.state_dict(),
            "opt": opt.state_dict(),
            "step": step,
            "config": model.cfg.to_dict(),
            "args": vars(args),
            "data_base": data_base,
            "segment_start_step": started_step,
            "training_info": training_info,
            "elapsed_s": elapsed_s,
        },
        tmp,
    )
    os.replace(tmp, path)  # never leave a half-written checkpoint


def main(argv=None):
    args = parse_args(argv)
    rank, world = setup_distributed(args)
    device = device_for(rank)
    if args.threads:
        torch.set_num_threads(args.threads)
    torch.manual_seed(1234 + rank)
    os.makedirs(args.out, exist_ok=True)
    ckpt_path = os.path.join(args.out, "ckpt.pt")

    cfg = ModelConfig(**{f.name: getattr(args, f.name) for f in fields(ModelConfig)})
    step, data_base, info, elapsed_before = 0, 0, {}, 0.0
    ckpt = torch.load(ckpt_path, map_location="cpu", weights_only=False) if os.path.exists(ckpt_path) else None
    start = None  # weights a new run starts from (--init-from); a resumed run ignores them
    if args.init_from and not ckpt:
        start = load_start(args.init_from)  # a checkpoint or exported weights (model.json + model.npz)
        cfg = ModelConfig(**start["config"])
        if args.reencode:
            cfg = replace(cfg, n_points=args.reencode[0], n_latents=args.reencode[1])
        # a checkpoint keeps its step and minutes beside its info; an exported folder has them folded in
        start_info = run_record(start) if "elapsed_s" in start else dict(start.get("training_info") or {})
        info = {"init_from": {"checkpoint": args.init_from, "step": start["step"], "training_info": start_info}}
    if ckpt:
        cfg = ModelConfig(**ckpt["config"])  # the run's model is fixed by its first segment
        step = ckpt["step"]
        data_base = ckpt["data_base"] + (step - ckpt["segment_start_step"]) * args.batch * world + RESUME_JUMP
        info = ckpt.get("training_info", {})
        elapsed_before = ckpt.get("elapsed_s", 0.0)
    origin = {"init_from": info["init_from"]} if "init_from" in info else {}  # kept through every resumed segment
    model = PrimitiveTransformer(cfg).to(device)
    decay = [p for n, p in model.named_parameters() if p.dim() >= 2 and "emb" not in n and n != "pos"]
    other = [p for n, p in model.named_parameters() if not (p.dim() >= 2 and "emb" not in n and n != "pos")]
    opt = torch.optim.AdamW([{"params": decay, "weight_decay": args.weight_decay}, {"params": other, "weight_decay": 0.0}], lr=args.lr, betas=(0.9, 0.98))
    if ckpt:
        model.load_state_dict(ckpt["model"])
        opt.load_state_dict(ckpt["opt"])
    elif start:
        model.load_state_dict(start["model"])
    ddp = torch.nn.parallel.DistributedDataParallel(model) if world > 1 else model
    loss_fn = PrimitiveLoss(chamfer_weight=args.chamfer_weight).to(device)

    stream = CorpusBatches(args.data_seed, args.batch, cfg.n_points, cfg.n_latents, cfg.max_primitives, start=data_base + rank, stride=world,
                           shares=args.count_shares, square=args.square)
    loader = torch.utils.data.DataLoader(stream, batch_size=None, num_workers=args.workers, persistent_workers=args.workers > 0, prefetch_factor=4 if args.workers else None)
    val = validation_samples(args.val_count, cfg.n_points, cfg.max_primitives, square=args.square) if rank == 0 else []

    log_path = os.path.join(args.out, "log.jsonl")
    if rank == 0:
        # Every segment's command line is kept: a resumed run's record must say how all of it was made.
        config_path, segments = os.path.join(args.out, "config.json"), []
        if ckpt and os.path.exists(config_path):
            with open(config_path) as fh:
                old = json.load(fh)
            segments = old.get("segments") or [{"command": old.get("command", ""), "start_step": 0}]
        command = " ".join(sys.argv if argv is None else ["python -m training.train", *argv])
        segments.append({"command": command, "start_step": step})
        with open(config_path, "w") as fh:
            json.dump({"model": cfg.to_dict(), "args": vars(args), "command": command, "segments": segments}, fh, indent=2)
        origin_text = f" from {args.init_from} (its step {start['step']})" if start else ""
        print(f"model {model.num_params() / 1e6:.2f}M parameters, {'resuming' if ckpt else 'starting'} at step {step}"
              f"{origin_text}, data index {data_base}", flush=True)

    segment_start, t_start, t_ckpt = step, time.time(), time.time()
    seen, t_rate, loss_avg = 0, time.time(), None
    bar, close_bar = _progress(args.steps, step, rank)
    try:
        for pts, nrm, rows, lengths in loader:
            if step >= args.steps:
                break
            pts, nrm, rows, lengths = (t.to(device, non_blocking=True) for t in (pts, nrm, rows, lengths))
            elapsed = elapsed_before + _clock(t_start, world, device)
            for g in opt.param_groups:
                g["lr"] = lr_at(step, args, elapsed)
            with torch.autocast(device.type, dtype=torch.bfloat16, enabled=args.bf16):
                history = own_history(model, pts, nrm, jitter_history(rows, args.history_noise), args.own_history)
            loss, parts = batch_loss(ddp, loss_fn, pts, nrm, rows, lengths, history, args.bf16)
            optimizer_step(model, opt, loss)
            step += 1
            seen += len(lengths) * world
            value = float(loss.detach())
            loss_avg = value if loss_avg is None else 0.98 * loss_avg + 0.02 * value
            out_of_time = bool(args.minutes) and elapsed > args.minutes * 60
            if rank != 0:
                if out_of_time:
                    break
                continue
            rate = seen / max(1e-9, time.time() - t_rate)
            bar(step, f"loss {loss_avg:.3f} cd {parts['cd']:.4f} {rate:.1f} samples/s")
            record = None
            if step % 50 == 0:
                record = {"step": step, "loss": loss_avg, **parts, "lr": opt.param_groups[0]["lr"], "samples_per_s": rate, "elapsed_s": time.time() - t_start}
            if step % args.val_every == 0 or step == args.steps or out_of_time:  # the last weights get scores too
                v = validate(model, loss_fn, val, cfg.n_latents, device)
                record = {**(record or {"step": step}), **{"val_" + k: x for k, x in v.items()}}
                info = {**origin, "steps": step, "data_seed": args.data_seed, "batch": args.batch * world, "samples_per_s": rate, "validation": v}
                print(f"\nstep {step} val " + " ".join(f"{k} {x:.4f}" for k, x in v.items()), flush=True)
            if record:
                with open(log_path, "a") as fh:
                    fh.write(json.dumps(record) + "\n")
            if time.time() - t_ckpt > args.ckpt_minutes * 60 or step == args.steps or out_of_time:
                save(ckpt_path, model, opt, step, args, data_base, segment_start, info, elapsed_before + time.time() - t_start)
                t_ckpt = time.time()
            if out_of_time:
                print(f"\ntime limit reached at step {step}", flush=True)
                break
    finally:
        close_bar()
    if world > 1:
        dist.barrier()
        dist.destroy_process_group()


def _clock(t_start, world, device):
    """Seconds since t_start as rank 0 counts them: under DDP every rank then takes the same
    learning rate and stops at the same step (a rank leaving alone would hang the others)."""
    seconds = time.time() - t_start
    if world > 1:
        t = torch.tensor([seconds], dtype=torch.float64, device=device)
        dist.broadcast(t, 0)
        seconds = float(t)
    return seconds


def _progress(total, start, rank):
    """A one-line progress bar on stderr (tqdm when available) -> (update, close).

    No tqdm monitor thread: once started it lives as long as the process (closing the bar does
    not end it), and in the test run it woke beside bpy's operators and crashed the process.
    The bar is refreshed by hand every 10 steps, which is all the monitor would have done.
    """
    def nothing():
        return None

    if rank != 0:
        return (lambda step, text: None), nothing
    try:
        from tqdm import tqdm
    except ImportError:
        return (lambda step, text: print(f"step {step}/{total} {text}", flush=True) if step % 50 == 0 else None), nothing
    tqdm.monitor_interval = 0  # before the first bar: no monitor thread is started
    bar = tqdm(total=total, initial=start, dynamic_ncols=True, mininterval=5)

    def update(step, text):
        bar.n = step
        bar.set_postfix_str(text, refresh=False)
        bar.refresh() if step % 10 == 0 else None

    return update, bar.close


if __name__ == "__main__":
    main()
