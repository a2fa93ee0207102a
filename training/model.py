"""The shape-conditioned auto-regressive primitive transformer (torch, for training).

Reads bottom-up: point embedding -> attention -> blocks -> encoder -> token embedding ->
cascaded heads -> PrimitiveTransformer.  Parameter names match the NumPy engine in
primitive_anything_addon/core/engine.py one for one, so export is a plain dict copy.

Sequence layout (L = n_latents):
    [latent_0 .. latent_{L-1}] [SOS] [prim_1] .. [prim_n]
Latents attend to each other freely (prefix); SOS and primitive tokens are causal.
The output at SOS + j predicts "stop now" (EOS head) and, if not, primitive j + 1
through cascaded heads: class <- f; t <- [f, e_c]; r <- [f, e_c, e_t]; s <- [f, e_c, e_t, e_r].
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import torch
import torch.nn as nn
import torch.nn.functional as F

from primitive_anything_addon.core import tokenizer as tok


@dataclass
class ModelConfig:
    n_points: int = 1024  # surface samples the model reads
    n_latents: int = 64  # farthest-point samples used as query tokens (the first points)
    max_primitives: int = 96
    width: int = 256
    depth: int = 6
    heads: int = 8
    fourier: int = 6  # frequencies per axis for point positions
    class_dim: int = 48
    value_dim: int = 16  # embedding size per discrete value (x, y, z each)

    def to_dict(self):
        return asdict(self)


def fourier_features(xyz, n_freq):
    """(…, 3) -> (…, 3 + 6 * n_freq): xyz, sin and cos at octave frequencies."""
    freqs = (2.0 ** torch.arange(n_freq, dtype=xyz.dtype, device=xyz.device)) * math.pi
    ang = xyz[..., None] * freqs  # (…, 3, F)
    return torch.cat([xyz, torch.sin(ang).flatten(-2), torch.cos(ang).flatten(-2)], dim=-1)


class MLP(nn.Module):
    def __init__(self, n_in, n_hidden, n_out):
        super().__init__()
        self.fc = nn.Linear(n_in, n_hidden)
        self.proj = nn.Linear(n_hidden, n_out)

    def forward(self, x):
        return self.proj(F.gelu(self.fc(x), approximate="tanh"))  # tanh form: NumPy has no erf


class SelfAttention(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.heads = cfg.heads
        self.qkv = nn.Linear(cfg.width, 3 * cfg.width)
        self.proj = nn.Linear(cfg.width, cfg.width)

    def forward(self, x, mask):
        B, T, C = x.shape
        q, k, v = self.qkv(x).split(C, dim=2)
        q, k, v = (t.view(B, T, self.heads, C // self.heads).transpose(1, 2) for t in (q, k, v))  # (B, nh, T, hs)
        y = F.scaled_dot_product_attention(q, k, v, attn_mask=mask)  # (B, nh, T, hs)
        return self.proj(y.transpose(1, 2).reshape(B, T, C))


class Block(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.ln1 = nn.LayerNorm(cfg.width)
        self.attn = SelfAttention(cfg)
        self.ln2 = nn.LayerNorm(cfg.width)
        self.mlp = MLP(cfg.width, 4 * cfg.width, cfg.width)

    def forward(self, x, mask):
        x = x + self.attn(self.ln1(x), mask)
        return x + self.mlp(self.ln2(x))


class CrossAttention(nn.Module):
    """Latent queries read every point: the encoder's only O(L * N) step."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.heads = cfg.heads
        self.q = nn.Linear(cfg.width, cfg.width)
        self.kv = nn.Linear(cfg.width, 2 * cfg.width)
        self.proj = nn.Linear(cfg.width, cfg.width)

    def forward(self, x, ctx):
        B, L, C = x.shape
        N = ctx.shape[1]
        hs = C // self.heads
        q = self.q(x).view(B, L, self.heads, hs).transpose(1, 2)  # (B, nh, L, hs)
        k, v = self.kv(ctx).split(C, dim=2)
        k = k.view(B, N, self.heads, hs).transpose(1, 2)  # (B, nh, N, hs)
        v = v.view(B, N, self.heads, hs).transpose(1, 2)
        y = F.scaled_dot_product_attention(q, k, v)  # (B, nh, L, hs)
        return self.proj(y.transpose(1, 2).reshape(B, L, C))


class PointEncoder(nn.Module):
    """Points with normals -> n_latents tokens (perceiver-style, queries = FPS points)."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.cfg = cfg
        n_in = 3 + 6 * cfg.fourier + 3
        self.point_mlp = MLP(n_in, cfg.width, cfg.width)
        self.ln_q = nn.LayerNorm(cfg.width)
        self.ln_kv = nn.LayerNorm(cfg.width)
        self.cross = CrossAttention(cfg)
        self.ln2 = nn.LayerNorm(cfg.width)
        self.mlp = MLP(cfg.width, 4 * cfg.width, cfg.width)

    def forward(self, points, normals):
        feats = self.point_mlp(torch.cat([fourier_features(points, self.cfg.fourier), normals], -1))  # (B, N, C)
        x = feats[:, : self.cfg.n_latents]  # (B, L, C): the FPS points come first
        x = x + self.cross(self.ln_q(x), self.ln_kv(feats))
        return x + self.mlp(self.ln2(x))


class PrimitiveEmbedding(nn.Module):
    """Discrete attributes -> embeddings; shared by the token input and the cascaded heads."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.emb_class = nn.Embedding(tok.N_CLASS, cfg.class_dim)
        self.emb_t = nn.Embedding(3 * tok.N_TRANSLATION, cfg.value_dim)
        self.emb_r = nn.Embedding(3 * tok.N_ROTATION, cfg.value_dim)
        self.emb_s = nn.Embedding(3 * tok.N_SCALE, cfg.value_dim)
        self.register_buffer("axis", torch.arange(3), persistent=False)

    def parts(self, rows):
        """rows (…, 10) int -> e_c (…, 48), e_t, e_r, e_s (…, 48 each)."""
        e_c = self.emb_class(rows[..., 0])
        e_t = self.emb_t(rows[..., 1:4] + self.axis * tok.N_TRANSLATION).flatten(-2)
        e_r = self.emb_r(rows[..., 4:7] + self.axis * tok.N_ROTATION).flatten(-2)
        e_s = self.emb_s(rows[..., 7:10] + self.axis * tok.N_SCALE).flatten(-2)
        return e_c, e_t, e_r, e_s


class PrimitiveTransformer(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.cfg = cfg
        C = cfg.width
        self.encoder = PointEncoder(cfg)
        self.embed = PrimitiveEmbedding(cfg)
        n_token = cfg.class_dim + 9 * cfg.value_dim
        self.prim_in = nn.Linear(n_token, C)
        self.sos = nn.Parameter(torch.zeros(C))
        self.pos = nn.Parameter(torch.zeros(cfg.max_primitives + 1, C))
        self.blocks = nn.ModuleList(Block(cfg) for _ in range(cfg.depth))
        self.ln_f = nn.LayerNorm(C)
        e_c, e_v = cfg.class_dim, 3 * cfg.value_dim
        self.head_eos = MLP(C, C, 1)
        self.head_class = MLP(C, C, tok.N_CLASS)
        self.head_t = MLP(C + e_c, C, 3 * tok.N_TRANSLATION)
        self.head_r = MLP(C + e_c + e_v, C, 3 * tok.N_ROTATION)
        self.head_s = MLP(C + e_c + 2 * e_v, C, 3 * tok.N_SCALE)
        self.apply(self._init)
        nn.init.normal_(self.sos, std=0.02)
        nn.init.normal_(self.pos, std=0.02)

    @staticmethod
    def _init(m):
        if isinstance(m, nn.Linear):
            nn.init.normal_(m.weight, std=0.02)
            nn.init.zeros_(m.bias)
        elif isinstance(m, nn.Embedding):
            nn.init.normal_(m.weight, std=0.02)

    def num_params(self):
        return sum(p.numel() for p in self.parameters())

    def token_inputs(self, rows):
        """rows (B, n, 10) -> (B, n, C) token vectors."""
        return self.prim_in(torch.cat(self.embed.parts(rows), dim=-1))

    def features(self, points, normals, rows):
        """Trunk output at SOS and after each given primitive.

        points, normals (B, N, 3); rows (B, n, 10) -> f (B, n + 1, C)
        """
        B, n = rows.shape[:2]
        L = self.cfg.n_latents
        lat = self.encoder(points, normals)  # (B, L, C)
        seq = torch.cat([self.sos.expand(B, 1, -1), self.token_inputs(rows)], dim=1) + self.pos[: n + 1]  # (B, n+1, C)
        x = torch.cat([lat, seq], dim=1)  # (B, L+n+1, C)
        T = x.shape[1]
        i = torch.arange(T, device=x.device)
        mask = (i[None, :] <= i[:, None]) | (i[None, :] < L)  # prefix-LM: (T, T) True = may attend
        for block in self.blocks:
            x = block(x, mask)
        return self.ln_f(x[:, L:])

    def heads(self, f, rows):
        """Cascaded logits with teacher forcing on ``rows`` (the attributes already decided).

        f (B, n, C), rows (B, n, 10) -> dict of logits: class (B, n, 3),
        t (B, n, 3, 128), r (B, n, 3, 180), s (B, n, 3, 128)
        """
        e_c, e_t, e_r, _ = self.embed.parts(rows)
        B, n = f.shape[:2]
        return {
            "class": self.head_class(f),
            "t": self.head_t(torch.cat([f, e_c], -1)).view(B, n, 3, tok.N_TRANSLATION),
            "r": self.head_r(torch.cat([f, e_c, e_t], -1)).view(B, n, 3, tok.N_ROTATION),
            "s": self.head_s(torch.cat([f, e_c, e_t, e_r], -1)).view(B, n, 3, tok.N_SCALE),
        }

    def forward(self, points, normals, rows, history=None):
        """Logits at every step: step j predicts EOS-or-primitive j+1 of ``rows`` (B, n, 10).

        history : what the trunk reads as the primitives so far (default ``rows``; training may
            pass a jittered copy, data.jitter_history); the cascade reads ``rows``.
        Returns dict with eos (B, n+1) and attribute logits for the n real primitives.
        """
        f = self.features(points, normals, rows if history is None else history)  # (B, n+1, C)
        out = self.heads(f[:, :-1], rows)
        out["eos"] = self.head_eos(f)[..., 0]
        return out

    @torch.no_grad()
    def generate_greedy(self, points, normals, max_primitives=None, min_primitives=1):
        """Reference greedy decoding without a cache (for parity tests). One cloud: (N, 3)."""
        n_max = min(max_primitives or self.cfg.max_primitives, self.cfg.max_primitives)
        rows = torch.zeros((1, 0, 10), dtype=torch.long)
        p, nrm = points[None], normals[None]
        for j in range(n_max):
            f = self.features(p, nrm, rows)[:, -1:]  # (1, 1, C)
            if j >= min_primitives and torch.sigmoid(self.head_eos(f)[0, 0, 0]) > 0.5:
                break
            row = torch.zeros((1, 1, 10), dtype=torch.long)
            row[..., 0] = self.head_class(f).argmax(-1)
            e_c, _, _, _ = self.embed.parts(row)
            row[..., 1:4] = self.head_t(torch.cat([f, e_c], -1)).view(1, 1, 3, -1).argmax(-1)
            _, e_t, _, _ = self.embed.parts(row)
            row[..., 4:7] = self.head_r(torch.cat([f, e_c, e_t], -1)).view(1, 1, 3, -1).argmax(-1)
            _, _, e_r, _ = self.embed.parts(row)
            row[..., 7:10] = self.head_s(torch.cat([f, e_c, e_t, e_r], -1)).view(1, 1, 3, -1).argmax(-1)
            rows = torch.cat([rows, row], dim=1)
        return rows[0].numpy()
