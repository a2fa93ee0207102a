"""Training loss: cross-entropy on the discrete attributes, BCE on EOS, and a Chamfer term
between the predicted and the true primitive made differentiable with straight-through
Gumbel-softmax over the bins (the paper's ablation: it improves every metric).
"""
from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from primitive_anything_addon.core import tokenizer as tok
from primitive_anything_addon.core.sampling import canonical_samples


def euler_to_matrix(e):
    """Torch twin of core.primitives.euler_to_matrix: (…, 3) -> (…, 3, 3), R = Rz Ry Rx."""
    cx, cy, cz = torch.cos(e).unbind(-1)
    sx, sy, sz = torch.sin(e).unbind(-1)
    rows = [
        cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx,
        sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx,
        -sy, cy * sx, cy * cx,
    ]  # fmt: skip
    return torch.stack(rows, -1).view(*e.shape[:-1], 3, 3)


def canonical_point_sets(k=32, seed=0):
    """(3, k, 3) fixed points on the canonical cuboid, cylinder and sphere surfaces."""
    rng = np.random.default_rng(seed)
    sets = [canonical_samples(np.full(k, kind), np.ones((k, 3)), rng)[0] for kind in range(3)]
    return torch.tensor(np.stack(sets), dtype=torch.float32)


def bin_centres():
    t = tok.dequantize(np.arange(tok.N_TRANSLATION), *tok.TRANSLATION_RANGE, tok.N_TRANSLATION)
    r = tok.dequantize_angle(np.arange(tok.N_ROTATION))
    s = tok.dequantize(np.arange(tok.N_SCALE), *tok.SCALE_RANGE, tok.N_SCALE)
    return [torch.tensor(v, dtype=torch.float32) for v in (t, r, s)]


class PrimitiveLoss(torch.nn.Module):
    def __init__(self, chamfer_weight=1.0, tau=1.0, n_shape_points=32):
        super().__init__()
        self.chamfer_weight = chamfer_weight
        self.tau = tau
        self.register_buffer("shape_points", canonical_point_sets(n_shape_points), persistent=False)
        for name, v in zip(("t_val", "r_val", "s_val"), bin_centres()):
            self.register_buffer(name, v, persistent=False)

    def soft_value(self, logits, values):
        """Straight-through Gumbel-softmax: exact bin value forward, soft gradient back."""
        y = F.gumbel_softmax(logits, tau=self.tau, hard=True)  # (…, nbins)
        return (y * values).sum(-1)

    def primitive_points(self, kinds, t, r, s):
        """(M,) kinds and (M, 3) params -> (M, k, 3) points on each primitive."""
        P = self.shape_points[kinds]  # (M, k, 3)
        R = euler_to_matrix(r)  # (M, 3, 3)
        return torch.einsum("mij,mkj->mki", R, P * s[:, None, :]) + t[:, None, :]

    def forward(self, out, rows, lengths):
        """out: model logits; rows (B, n, 10) padded; lengths (B,) -> (loss, parts dict)."""
        B, n = rows.shape[:2]
        steps = torch.arange(n + 1, device=rows.device)
        eos_valid = steps[None, :] <= lengths[:, None]  # (B, n+1)
        eos_target = (steps[None, :] == lengths[:, None]).float()
        loss_eos = F.binary_cross_entropy_with_logits(out["eos"][eos_valid], eos_target[eos_valid])

        valid = steps[None, :n] < lengths[:, None]  # (B, n)
        r = rows[valid]  # (M, 10)
        ce = lambda logits, target: F.cross_entropy(logits.reshape(-1, logits.shape[-1]), target.reshape(-1))
        loss_class = ce(out["class"][valid], r[:, 0])
        loss_t = ce(out["t"][valid], r[:, 1:4])
        loss_r = ce(out["r"][valid], r[:, 4:7])
        loss_s = ce(out["s"][valid], r[:, 7:10])

        t_hat = self.soft_value(out["t"][valid], self.t_val)
        r_hat = self.soft_value(out["r"][valid], self.r_val)
        s_hat = self.soft_value(out["s"][valid], self.s_val)
        pred = self.primitive_points(r[:, 0], t_hat, r_hat, s_hat)
        true = self.primitive_points(r[:, 0], self.t_val[r[:, 1:4]], self.r_val[r[:, 4:7]], self.s_val[r[:, 7:10]])
        d = torch.cdist(pred, true)  # (M, k, k)
        loss_cd = (d.min(2).values.mean(1) + d.min(1).values.mean(1)).mean()

        loss = loss_eos + loss_class + loss_t + loss_r + loss_s + self.chamfer_weight * loss_cd
        parts = {"eos": loss_eos, "class": loss_class, "t": loss_t, "r": loss_r, "s": loss_s, "cd": loss_cd}
        return loss, {k: float(v.detach()) for k, v in parts.items()}
