"""The bundled model in NumPy: rebuilds the network from weights.npz + config.json alone.

Mirrors training/model.py name for name (torch parameter names are the .npz keys), with
a key/value cache for decoding.  Runs in any stock Blender: NumPy only, float32 maths on
float16-stored weights.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass

import numpy as np

from . import tokenizer as tok
from .decoding import DecodeOptions, choose
from .primitives import Assembly
from .sampling import sample_primitives

FORMAT_VERSION = 1
WEIGHTS_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "weights")
WEIGHTS_FILE, CONFIG_FILE = "model.npz", "model.json"
LN_EPS = 1e-5  # torch.nn.LayerNorm default


class WeightsError(RuntimeError):
    """The bundled model is missing, corrupt, or from an incompatible version."""


def gelu(x):
    return 0.5 * x * (1.0 + np.tanh(0.7978845608028654 * (x + 0.044715 * x * x * x)))


def layer_norm(x, p):
    mu = x.mean(-1, keepdims=True)
    var = ((x - mu) ** 2).mean(-1, keepdims=True)
    return (x - mu) / np.sqrt(var + LN_EPS) * p["weight"] + p["bias"]


def linear(x, p):
    return x @ p["wt"] + p["bias"]


def mlp(x, p):
    return linear(gelu(linear(x, p["fc"])), p["proj"])


def attention(q, k, v, mask=None):
    """q (nh, T, hs), k/v (nh, S, hs), mask (T, S) bool True = may attend -> (nh, T, hs)."""
    w = q @ k.transpose(0, 2, 1) / np.sqrt(q.shape[-1])
    if mask is not None:
        w = np.where(mask, w, -np.inf)
    w = np.exp(w - w.max(-1, keepdims=True))
    return (w / w.sum(-1, keepdims=True)) @ v


def fourier_features(xyz, n_freq):
    freqs = (2.0 ** np.arange(n_freq, dtype=np.float32)) * np.float32(np.pi)
    ang = xyz[..., None] * freqs  # (N, 3, F)
    return np.concatenate([xyz, np.sin(ang).reshape(len(xyz), -1), np.cos(ang).reshape(len(xyz), -1)], -1)


def _nest(flat):
    """{'a.b.weight': arr} -> {'a': {'b': {'weight': arr}}}; Linear weights pre-transposed as 'wt'."""
    root = {}
    for key, value in flat.items():
        node = root
        *path, leaf = key.split(".")
        for part in path:
            node = node.setdefault(part, {})
        value = value.astype(np.float32)
        if leaf == "weight" and value.ndim == 2 and not path[-1].startswith("emb_"):
            node["wt"] = np.ascontiguousarray(value.T)
        else:
            node[leaf] = value
    return root


@dataclass
class Cache:
    """Per-layer keys and values seen so far: lists of (nh, S, hs)."""

    keys: list
    values: list


class Model:
    """The primitive transformer in NumPy.  Build with ``load_model`` or ``Model(config, flat)``."""

    def __init__(self, config, flat_weights):
        self.config = dict(config)
        self.p = _nest(flat_weights)
        c = self.config
        self.width, self.heads, self.depth = c["width"], c["heads"], c["depth"]
        self.n_latents, self.max_primitives = c["n_latents"], c["max_primitives"]
        self.n_points = c["n_points"]

    # -- trunk -----------------------------------------------------------------------
    def _split_heads(self, x):
        T = x.shape[0]
        return x.reshape(T, self.heads, -1).transpose(1, 0, 2)  # (nh, T, hs)

    def _block(self, x, p, cache, layer, mask):
        h = layer_norm(x, p["ln1"])
        q, k, v = np.split(linear(h, p["attn"]["qkv"]), 3, axis=-1)
        q, k, v = self._split_heads(q), self._split_heads(k), self._split_heads(v)
        if cache is not None:
            if layer < len(cache.keys):
                k = np.concatenate([cache.keys[layer], k], axis=1)
                v = np.concatenate([cache.values[layer], v], axis=1)
                cache.keys[layer], cache.values[layer] = k, v
            else:
                cache.keys.append(k), cache.values.append(v)
        y = attention(q, k, v, mask).transpose(1, 0, 2).reshape(x.shape)
        x = x + linear(y, p["attn"]["proj"])
        return x + mlp(layer_norm(x, p["ln2"]), p["mlp"])

    def _trunk(self, x, cache, mask):
        for i in range(self.depth):
            x = self._block(x, self.p["blocks"][str(i)], cache, i, mask)
        return layer_norm(x, self.p["ln_f"])

    # -- encoder and embeddings ----------------------------------------------------------
    def encode(self, points, normals):
        """(N, 3) points (first n_latents are the FPS queries) -> (L, C) latent tokens."""
        p = self.p["encoder"]
        pts = np.asarray(points, dtype=np.float32)
        feats = mlp(np.concatenate([fourier_features(pts, self.config["fourier"]), np.asarray(normals, np.float32)], -1), p["point_mlp"])
        x = feats[: self.n_latents]
        q = self._split_heads(linear(layer_norm(x, p["ln_q"]), p["cross"]["q"]))
        k, v = np.split(linear(layer_norm(feats, p["ln_kv"]), p["cross"]["kv"]), 2, axis=-1)
        y = attention(q, self._split_heads(k), self._split_heads(v)).transpose(1, 0, 2).reshape(x.shape)
        x = x + linear(y, p["cross"]["proj"])
        return x + mlp(layer_norm(x, p["ln2"]), p["mlp"])

    def _parts(self, rows):
        """rows (n, 10) -> e_c (n, 48), e_t, e_r, e_s (n, 48)."""
        e = self.p["embed"]
        ax = np.arange(3)
        e_c = e["emb_class"]["weight"][rows[:, 0]]
        e_t = e["emb_t"]["weight"][rows[:, 1:4] + ax * tok.N_TRANSLATION].reshape(len(rows), -1)
        e_r = e["emb_r"]["weight"][rows[:, 4:7] + ax * tok.N_ROTATION].reshape(len(rows), -1)
        e_s = e["emb_s"]["weight"][rows[:, 7:10] + ax * tok.N_SCALE].reshape(len(rows), -1)
        return e_c, e_t, e_r, e_s

    def _token(self, rows, start):
        """Token vectors for rows placed at primitive positions start+1, start+2, ..."""
        x = linear(np.concatenate(self._parts(rows), -1), self.p["prim_in"])
        return x + self.p["pos"][start + 1 : start + 1 + len(rows)]

    def _prefix_tokens(self, points, normals):
        """The latent tokens followed by <SOS>: (L + 1, C)."""
        lat = self.encode(points, normals)
        return np.concatenate([lat, (self.p["sos"] + self.p["pos"][0])[None]], 0)

    def _mask(self, T):
        """Prefix-LM mask over T tokens: latents see each other, the rest is causal."""
        i = np.arange(T)
        return (i[None, :] <= i[:, None]) | (i[None, :] < self.n_latents)

    def _prefix(self, points, normals, cache):
        x = self._prefix_tokens(points, normals)
        return self._trunk(x, cache, self._mask(len(x)))[-1]

    # -- heads -------------------------------------------------------------------------
    def eos_probability(self, f):
        return 1.0 / (1.0 + np.exp(-mlp(f, self.p["head_eos"])[..., 0]))

    def head_logits(self, f, rows):
        """Teacher-forced cascaded logits, as training/model.py heads(): f (n, C), rows (n, 10)."""
        e_c, e_t, e_r, _ = self._parts(rows)
        n = len(f)
        return {
            "class": mlp(f, self.p["head_class"]),
            "t": mlp(np.concatenate([f, e_c], -1), self.p["head_t"]).reshape(n, 3, -1),
            "r": mlp(np.concatenate([f, e_c, e_t], -1), self.p["head_r"]).reshape(n, 3, -1),
            "s": mlp(np.concatenate([f, e_c, e_t, e_r], -1), self.p["head_s"]).reshape(n, 3, -1),
        }

    def features(self, points, normals, rows):
        """Uncached trunk features at SOS and after each row: (n + 1, C)."""
        rows = np.asarray(rows, dtype=np.int64).reshape(-1, 10)
        x = np.concatenate([self._prefix_tokens(points, normals), self._token(rows, 0)], 0)
        return self._trunk(x, None, self._mask(len(x)))[self.n_latents :]

    def logits(self, points, normals, rows):
        """Full (uncached) forward, same outputs as the torch model's forward for one cloud."""
        rows = np.asarray(rows, dtype=np.int64).reshape(-1, 10)
        f = self.features(points, normals, rows)
        out = self.head_logits(f[:-1], rows)
        out["eos"] = mlp(f, self.p["head_eos"])[..., 0]
        return out

    def sample_row(self, f, options, rng, temperature=None):
        """One primitive from feature f (C,) through the cascaded heads -> (10,) int."""
        temp = options.temperature if temperature is None else temperature
        pick = lambda logits: choose(logits, temp, options.top_k, options.top_p, rng)
        row = np.zeros((1, 10), dtype=np.int64)
        f = f[None]
        row[0, 0] = pick(mlp(f, self.p["head_class"]))[0]
        e_c, _, _, _ = self._parts(row)
        row[0, 1:4] = pick(mlp(np.concatenate([f, e_c], -1), self.p["head_t"]).reshape(3, -1))
        _, e_t, _, _ = self._parts(row)
        row[0, 4:7] = pick(mlp(np.concatenate([f, e_c, e_t], -1), self.p["head_r"]).reshape(3, -1))
        _, _, e_r, _ = self._parts(row)
        row[0, 7:10] = pick(mlp(np.concatenate([f, e_c, e_t, e_r], -1), self.p["head_s"]).reshape(3, -1))
        return row[0]

    # -- decoding ------------------------------------------------------------------------
    def generate(self, points, normals, options: DecodeOptions | None = None, use_cache=True):
        """Decode primitives for one point cloud in the model frame -> (n, 10) token rows.

        points, normals : (N, 3) with the first n_latents being farthest-point samples.
        """
        options = options or DecodeOptions()
        rng = np.random.default_rng(options.seed)
        n_max = max(0, min(options.max_primitives, self.max_primitives))
        cache = Cache([], []) if use_cache else None
        f = self._prefix(points, normals, cache)
        rows = []
        judge = _CoverageJudge(points, rng) if options.candidates > 1 else None
        for j in range(n_max):
            if j >= options.min_primitives and self.eos_probability(f) > 0.5:
                break
            row = self.sample_row(f, options, rng)
            if judge is not None:
                row = judge.best_of(row, lambda: self.sample_row(f, options, rng, temperature=1.0), options.candidates)
            rows.append(row)
            if j + 1 == n_max:
                break
            if use_cache:
                x = self._token(row[None], j)
                f = self._trunk(x, cache, None)[-1]
            else:
                f = self.features(points, normals, np.array(rows))[-1]
        return np.array(rows, dtype=np.int64).reshape(-1, 10)


class _CoverageJudge:
    """The release demo's trick: keep a new primitive only if it brings the primitives
    closer to the input points (one-way Chamfer input -> primitives); otherwise try other
    candidates at temperature 1 and keep the best one."""

    SAMPLES = 256

    def __init__(self, points, rng):
        self.points = np.asarray(points, dtype=np.float64)
        self.dist = np.full(len(self.points), 4.0)  # no primitive yet: farther than the frame
        self.rng = rng

    def _with(self, row):
        a = tok.decode(row[None])
        s, _, _ = sample_primitives(a, self.SAMPLES, self.rng)
        d = np.sqrt(((self.points[:, None, :] - s[None]) ** 2).sum(-1)).min(1)
        return np.minimum(self.dist, d)

    def best_of(self, row, draw, n):
        best_row, best_d = row, self._with(row)
        score = best_d.mean()
        if score < self.dist.mean() - 1e-4:
            self.dist = best_d
            return best_row
        for _ in range(n - 1):
            cand = draw()
            d = self._with(cand)
            if d.mean() < score:
                best_row, best_d, score = cand, d, d.mean()
        self.dist = best_d
        return best_row


_CACHE: dict = {}


def load_model(directory=None) -> Model:
    """The bundled model (cached per directory).  Raises WeightsError with a clear message.

    directory : folder with model.npz + model.json; default $PRIMITIVE_ANYTHING_WEIGHTS,
        else the weights bundled with the add-on.
    """
    directory = os.path.abspath(directory or os.environ.get("PRIMITIVE_ANYTHING_WEIGHTS") or WEIGHTS_DIR)
    cfg_path, w_path = os.path.join(directory, CONFIG_FILE), os.path.join(directory, WEIGHTS_FILE)
    for path in (cfg_path, w_path):
        if not os.path.isfile(path):
            raise WeightsError(f"model file missing: {path}")
    key = (directory, os.path.getmtime(cfg_path), os.path.getmtime(w_path))  # re-exported weights reload
    if key in _CACHE:
        return _CACHE[key]
    try:
        with open(cfg_path, encoding="utf-8") as fh:
            meta = json.load(fh)
        with np.load(w_path, allow_pickle=False) as data:
            flat = {k: data[k] for k in data.files}
    except Exception as exc:  # any unreadable file is the same problem for the user
        raise WeightsError(f"model files are unreadable or corrupt ({type(exc).__name__}: {exc})") from None
    if meta.get("format_version") != FORMAT_VERSION:
        raise WeightsError(f"model format version {meta.get('format_version')!r} is not supported (expected {FORMAT_VERSION})")
    try:
        model = Model(meta["model"], flat)
        _check_shapes(model)
    except (KeyError, ValueError, TypeError) as exc:
        raise WeightsError(f"model weights do not match their config ({exc})") from None
    model.meta = meta
    _CACHE[key] = model
    return model


def _check_shapes(model: Model):
    c, p = model.config, model.p
    C = c["width"]
    if p["pos"].shape != (c["max_primitives"] + 1, C):
        raise ValueError(f"pos has shape {p['pos'].shape}")
    if len(p["blocks"]) != c["depth"]:
        raise ValueError(f"{len(p['blocks'])} blocks for depth {c['depth']}")
    if p["head_s"]["proj"]["wt"].shape != (C, 3 * tok.N_SCALE):
        raise ValueError("scale head has the wrong shape")
    for flat in _leaves(p):
        if not np.all(np.isfinite(flat)):
            raise ValueError("non-finite weights")


def _leaves(tree):
    for v in tree.values():
        if isinstance(v, dict):
            yield from _leaves(v)
        else:
            yield v
