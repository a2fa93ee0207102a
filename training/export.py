"""Export a trained checkpoint as the add-on's bundled model: fp16 .npz + JSON config.

    python -m training.export runs/main/ckpt.pt --out primitive_anything_addon/weights

The .npz keys are the torch parameter names; the NumPy engine rebuilds the network from
these two files alone (nothing is pickled, so Blender never unpickles anything).
"""
from __future__ import annotations

import argparse
import json
import os

import numpy as np
import torch

from primitive_anything_addon.core.engine import CONFIG_FILE, FORMAT_VERSION, WEIGHTS_FILE

NOT_EXPORTED = {"embed.axis"}  # buffers the engine recomputes


def export_model(model, out_dir, training_info=None, dtype=np.float16):
    """Write model.npz and model.json for ``model`` (a PrimitiveTransformer) into out_dir."""
    os.makedirs(out_dir, exist_ok=True)
    state = model.state_dict()
    flat = {k: v.detach().cpu().numpy().astype(dtype) for k, v in state.items() if k not in NOT_EXPORTED}
    names = {n for n, _ in model.named_parameters()}
    assert names == set(flat), f"exported keys differ from parameters: {sorted(names ^ set(flat))}"
    np.savez_compressed(os.path.join(out_dir, WEIGHTS_FILE), **flat)
    meta = {
        "format_version": FORMAT_VERSION,
        "model": model.cfg.to_dict(),
        "weights_dtype": np.dtype(dtype).name,
        "parameters": int(sum(v.size for v in flat.values())),
        "training": training_info or {},
    }
    with open(os.path.join(out_dir, CONFIG_FILE), "w", encoding="utf-8") as fh:
        json.dump(meta, fh, indent=2)
    return meta


def import_weights(directory):
    """Exported weights as a checkpoint a new run can start from (train.py --init-from).

    The inverse of export_model, for when the torch checkpoint is gone: the bundled fp16
    weights are in git, checkpoints are not.  -> {"config", "model", "step", "training_info"}
    """
    from training.model import ModelConfig, PrimitiveTransformer

    with open(os.path.join(directory, CONFIG_FILE), encoding="utf-8") as fh:
        meta = json.load(fh)
    if meta.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{directory}: weights format {meta.get('format_version')!r}, expected {FORMAT_VERSION}")
    model = PrimitiveTransformer(ModelConfig(**meta["model"]))
    state = model.state_dict()
    with np.load(os.path.join(directory, WEIGHTS_FILE), allow_pickle=False) as data:
        missing = set(state) - set(data.files) - NOT_EXPORTED
        if missing or set(data.files) - set(state):
            raise ValueError(f"{directory}: weights do not match their config ({sorted(missing)[:3]} ...)")
        for k in data.files:
            state[k] = torch.from_numpy(data[k].astype(np.float32))
    training = meta.get("training") or {}
    return {"config": meta["model"], "model": state, "step": training.get("steps", 0), "training_info": training}


def load_start(path):
    """A torch checkpoint or an exported weights folder, as a checkpoint dict (config, model, step)."""
    if os.path.isdir(path):
        return import_weights(path)
    return torch.load(path, map_location="cpu", weights_only=False)


def chain(info):
    """A run's training record and every record it started from (--init-from), newest first."""
    while info:
        yield info
        info = (info.get("init_from") or {}).get("training_info")


def lineage(info):
    """Totals over a run and the chain of runs it started from (--init-from, recorded under init_from).

    A run's own ``steps`` and ``training_minutes`` count only that run; what the weights have
    been through is the sum down the chain.  -> {"runs", "steps", "samples", "training_minutes"}
    (minutes None when a run in the chain did not record them).
    """
    runs, steps, samples, minutes = 0, 0, 0, 0.0
    for info in chain(info):
        runs += 1
        n = int(info.get("steps") or 0)
        steps += n
        samples += n * int(info.get("batch") or 0)
        if minutes is not None and info.get("training_minutes") is not None:
            minutes += float(info["training_minutes"])
        else:
            minutes = None
    return {"runs": runs, "steps": steps, "samples": samples,
            "training_minutes": None if minutes is None else round(minutes, 1)}


def run_record(ckpt):
    """A checkpoint's training_info with what the checkpoint keeps beside it: its exact step and minutes."""
    info = dict(ckpt.get("training_info") or {})
    info["validation_step"] = info.pop("steps", None)  # the step of the latest validation
    info["steps"] = ckpt["step"]
    info["training_minutes"] = round(ckpt.get("elapsed_s", 0.0) / 60, 1)
    return info


def _as_module(command):
    """sys.argv[0] under ``python -m`` is the script's path; write the command as typed."""
    script, _, rest = command.partition(" ")
    if script.endswith(os.path.join("training", "train.py")):
        return "python -m training.train " + rest
    return command


def main(argv=None):
    from training.model import ModelConfig, PrimitiveTransformer

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--out", default="primitive_anything_addon/weights")
    args = ap.parse_args(argv)
    ckpt = torch.load(args.checkpoint, map_location="cpu", weights_only=False)
    model = PrimitiveTransformer(ModelConfig(**ckpt["config"]))
    model.load_state_dict(ckpt["model"])
    info = run_record(ckpt)
    run_config = os.path.join(os.path.dirname(os.path.abspath(args.checkpoint)), "config.json")
    if os.path.exists(run_config):  # how the run was made: the exact command line of each segment
        with open(run_config, encoding="utf-8") as fh:
            run = json.load(fh)
        segments = run.get("segments") or [{"command": run.get("command") or "", "start_step": 0}]
        info["segments"] = [{**seg, "command": _as_module(seg["command"])} for seg in segments]
        info["command"] = info["segments"][-1]["command"]
    info["lineage"] = lineage(info)
    meta = export_model(model, args.out, info)
    print(f"wrote {args.out}: {meta['parameters']:,} parameters")


if __name__ == "__main__":
    main()
