"""The bundled model in NumPy: rebuilds the network from weights.npz + config.json alone.

Mirrors training/model.py name for name (torch parameter names are the .npz keys), with
a key/value cache for decoding.  Runs in any stock Blender: NumPy only, float32 maths on
float16-stored weights.
"""
from __future__ import annotations

import json
import os
from dataclasses import replace

import numpy as np

from . import progress
from . import tokenizer as tok
from .decoding import DecodeOptions, choose_each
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


THIN = 8  # rows up to which a product runs as weight @ x.T (see linear)


def linear(x, p):
    """x (..., in) -> (..., out) with p["weight"] (out, in), torch's layout.

    One 2-D product (a stacked matmul would call BLAS once per leading index).  A decoding step
    has one to four rows; NumPy's OpenBLAS multiplies those fastest as weight @ x.T (measured for
    a 192 -> 768 layer: 47 us for four rows against 78 as x @ weight.T or as x @ W with W stored
    (in, out); for its 768 -> 192 partner, one row, 8 us against 27 as x @ W).
    """
    x2 = x.reshape(-1, x.shape[-1])
    w = p["weight"]
    y = (w @ x2.T).T if len(x2) <= THIN else x2 @ w.T
    return (y + p["bias"]).reshape(*x.shape[:-1], w.shape[0])


def mlp(x, p):
    return linear(gelu(linear(x, p["fc"])), p["proj"])


def attention(q, k, v, mask=None):
    """q (..., nh, T, hs), k/v (..., nh, S, hs), mask (T, S) bool True = may attend -> (..., nh, T, hs)."""
    w = q @ k.swapaxes(-1, -2) / np.sqrt(q.shape[-1])
    if mask is not None:
        w = np.where(mask, w, -np.inf)
    w = np.exp(w - w.max(-1, keepdims=True))
    return (w / w.sum(-1, keepdims=True)) @ v


def fourier_features(xyz, n_freq):
    freqs = (2.0 ** np.arange(n_freq, dtype=np.float32)) * np.float32(np.pi)
    ang = xyz[..., None] * freqs  # (N, 3, F)
    return np.concatenate([xyz, np.sin(ang).reshape(len(xyz), -1), np.cos(ang).reshape(len(xyz), -1)], -1)


def _nest(flat):
    """{'a.b.weight': arr} -> {'a': {'b': {'weight': arr}}}, as float32."""
    root = {}
    for key, value in flat.items():
        node = root
        *path, leaf = key.split(".")
        for part in path:
            node = node.setdefault(part, {})
        node[leaf] = np.ascontiguousarray(value, dtype=np.float32)
    return root


class Cache:
    """Keys and values seen so far for a batch of sequences that advance together.

    Preallocated per layer as (batch, nh, capacity, hs), so a step writes one column instead of
    copying the whole history; the first ``length`` positions are filled.
    """

    def __init__(self, depth, batch, heads, capacity, head_size):
        shape = (batch, heads, capacity, head_size)
        self.keys = [np.zeros(shape, np.float32) for _ in range(depth)]
        self.values = [np.zeros(shape, np.float32) for _ in range(depth)]
        self.length = 0

    def extend(self, layer, k, v):
        """Store k, v (batch or 1, nh, T, hs) after the filled positions -> all keys, values so far."""
        end = self.length + k.shape[-2]
        self.keys[layer][:, :, self.length : end] = k
        self.values[layer][:, :, self.length : end] = v
        return self.keys[layer][:, :, :end], self.values[layer][:, :, :end]

    def keep(self, index):
        """Only the sequences at ``index`` go on."""
        self.keys = [k[index] for k in self.keys]
        self.values = [v[index] for v in self.values]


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
        """(..., T, C) -> (..., nh, T, hs)."""
        return x.reshape(*x.shape[:-1], self.heads, -1).swapaxes(-3, -2)

    def _block(self, x, p, cache, layer, mask):
        h = layer_norm(x, p["ln1"])
        q, k, v = np.split(linear(h, p["attn"]["qkv"]), 3, axis=-1)
        q, k, v = self._split_heads(q), self._split_heads(k), self._split_heads(v)
        if cache is not None:
            k, v = cache.extend(layer, k, v)
        y = attention(q, k, v, mask).swapaxes(-3, -2).reshape(x.shape)
        x = x + linear(y, p["attn"]["proj"])
        return x + mlp(layer_norm(x, p["ln2"]), p["mlp"])

    def _trunk(self, x, cache, mask):
        """x (..., T, C) -> (..., T, C); with a cache, x follows the positions it holds."""
        for i in range(self.depth):
            x = self._block(x, self.p["blocks"][str(i)], cache, i, mask)
        if cache is not None:
            cache.length += x.shape[-2]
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
        n = len(rows)  # may be 0: the uncached decoder's first step
        e_t = e["emb_t"]["weight"][rows[:, 1:4] + ax * tok.N_TRANSLATION].reshape(n, 3 * e["emb_t"]["weight"].shape[1])
        e_r = e["emb_r"]["weight"][rows[:, 4:7] + ax * tok.N_ROTATION].reshape(n, 3 * e["emb_r"]["weight"].shape[1])
        e_s = e["emb_s"]["weight"][rows[:, 7:10] + ax * tok.N_SCALE].reshape(n, 3 * e["emb_s"]["weight"].shape[1])
        return e_c, e_t, e_r, e_s

    def _embed(self, rows):
        """Token vectors for rows (n, 10), before their positions are added -> (n, C)."""
        return linear(np.concatenate(self._parts(rows), -1), self.p["prim_in"])

    def _token(self, rows, start):
        """Token vectors for rows placed at primitive positions start+1, start+2, ..."""
        return self._embed(rows) + self.p["pos"][start + 1 : start + 1 + len(rows)]

    def _prefix_tokens(self, points, normals):
        """The latent tokens followed by <SOS>: (L + 1, C)."""
        lat = self.encode(points, normals)
        return np.concatenate([lat, (self.p["sos"] + self.p["pos"][0])[None]], 0)

    def _mask(self, T):
        """Prefix-LM mask over T tokens: latents see each other, the rest is causal."""
        i = np.arange(T)
        return (i[None, :] <= i[:, None]) | (i[None, :] < self.n_latents)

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
        if temperature is not None:
            options = replace(options, temperature=temperature)
        return self._sample_rows(f[None], [options], [rng])[0]

    def _sample_rows(self, f, options, rngs):
        """One primitive per sequence from features f (A, C) -> (A, 10) int.

        The heads run once for all; each sequence draws with its own options and random stream,
        in the order a lone sequence would: class, then translation, rotation, scale.
        """
        A = len(f)
        rows = np.zeros((A, 10), dtype=np.int64)

        groups = {}  # sequences with the same filters are filtered together
        for b, o in enumerate(options):
            groups.setdefault((o.temperature, o.top_k, o.top_p), []).append(b)

        def pick(logits, columns):  # logits (A, k, bins) for the k attributes in columns
            for (temperature, top_k, top_p), members in groups.items():
                rows[members, columns] = choose_each(logits[members], temperature, top_k, top_p,
                                                     [rngs[b] for b in members])

        pick(mlp(f, self.p["head_class"])[:, None], slice(0, 1))
        e_c, _, _, _ = self._parts(rows)
        pick(mlp(np.concatenate([f, e_c], -1), self.p["head_t"]).reshape(A, 3, -1), slice(1, 4))
        _, e_t, _, _ = self._parts(rows)
        pick(mlp(np.concatenate([f, e_c, e_t], -1), self.p["head_r"]).reshape(A, 3, -1), slice(4, 7))
        _, _, e_r, _ = self._parts(rows)
        pick(mlp(np.concatenate([f, e_c, e_t, e_r], -1), self.p["head_s"]).reshape(A, 3, -1), slice(7, 10))
        return rows

    # -- decoding ------------------------------------------------------------------------
    def generate(self, points, normals, options: DecodeOptions | None = None, use_cache=True):
        """Decode primitives for one point cloud in the model frame -> (n, 10) token rows.

        points, normals : (N, 3) with the first n_latents being farthest-point samples.
        use_cache=False recomputes the whole sequence at every step: the slow reference that
        the cached decoder is tested against.
        """
        options = options or DecodeOptions()
        if use_cache:
            return self.generate_many(points, normals, [options])[0]
        rng = np.random.default_rng(options.seed)
        judge = _CoverageJudge(points, rng) if options.candidates > 1 else None
        rows = []
        for j in range(max(0, min(options.max_primitives, self.max_primitives))):
            f = self.features(points, normals, np.array(rows, dtype=np.int64))[-1]
            if j >= options.min_primitives and self.eos_probability(f) > 0.5:
                break
            row = self.sample_row(f, options, rng)
            if judge is not None:
                row = judge.best_of(row, lambda: self.sample_row(f, options, rng, temperature=1.0), options.candidates)
            rows.append(row)
        return np.array(rows, dtype=np.int64).reshape(-1, 10)

    def generate_many(self, points, normals, options):
        """Several answers for one point cloud, decoded side by side -> a list of (n, 10) token rows.

        Answer i is generate(points, normals, options[i]): each keeps its own options and random
        stream.  They share the prefix (the encoder and the latent tokens through the trunk, the
        same for all) and each step's Python work; a finished answer leaves the batch.  (The
        products themselves save little: NumPy's OpenBLAS takes about as long for four rows as
        for four single rows.)
        """
        options = [o or DecodeOptions() for o in options]
        rngs = [np.random.default_rng(o.seed) for o in options]
        n_max = [max(0, min(o.max_primitives, self.max_primitives)) for o in options]
        judges = [_CoverageJudge(points, r) if o.candidates > 1 else None for o, r in zip(options, rngs)]
        rows = [[] for _ in options]
        x = self._prefix_tokens(points, normals)
        cache = Cache(self.depth, 1, self.heads, len(x) + max(n_max, default=0), self.width // self.heads)
        f = self._trunk(x[None], cache, self._mask(len(x)))[:, -1]
        live = list(range(len(options)))  # the answer each batch row decodes
        cache.keep(np.zeros(len(live), dtype=np.int64))
        f = np.repeat(f, len(live), 0)
        for j in range(max(n_max, default=0)):
            progress.check()
            eos = self.eos_probability(f)
            go = [b for b, i in enumerate(live) if j < n_max[i] and not (j >= options[i].min_primitives and eos[b] > 0.5)]
            if len(go) < len(live):
                live, f = [live[b] for b in go], f[go]
                cache.keep(go)
            if not live:
                break
            new = self._sample_rows(f, [options[i] for i in live], [rngs[i] for i in live])
            for b, i in enumerate(live):
                if judges[i] is not None:
                    again = lambda b=b, i=i: self.sample_row(f[b], options[i], rngs[i], temperature=1.0)  # noqa: E731
                    new[b] = judges[i].best_of(new[b], again, options[i].candidates)
                rows[i].append(new[b])
            go = [b for b, i in enumerate(live) if len(rows[i]) < n_max[i]]  # the full ones need no next step
            if len(go) < len(live):
                live, new = [live[b] for b in go], new[go]
                cache.keep(go)
            if not live:
                break
            x = self._embed(new) + self.p["pos"][j + 1]
            f = self._trunk(x[:, None], cache, None)[:, -1]
        return [np.array(r, dtype=np.int64).reshape(-1, 10) for r in rows]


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
    if p["head_s"]["proj"]["weight"].shape != (3 * tok.N_SCALE, C):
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
