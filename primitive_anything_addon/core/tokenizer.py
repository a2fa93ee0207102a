"""Discrete primitive tokens: one row of 10 integers per primitive.

Columns: class, tx, ty, tz, rx, ry, rz, sx, sy, sz.  Translation uses 128 bins on
[-1, 1] and scale 128 bins on [0, 1] (bin centres, the release's formula).  Rotation
uses 180 bins of 2 degrees, but centred on multiples of 2 degrees (bin 90 is exactly 0,
bin 0 is +-180) because angles wrap: with centred bins every unrotated box would come
back tilted by 1 degree about each axis.
Rows are canonicalized and sorted by centroid z, then y, then x (lowest first); the
sequence ends with EOS, which the model predicts with its own head.

Example: a 0.4 x 0.4 x 0.1 seat (half-extents 0.2, 0.2, 0.05) at z = 0.3 over one
cylindrical leg (radius 0.05, half-height 0.15) at z = 0.15:

    >>> from primitive_anything_addon.core.primitives import Assembly
    >>> a = Assembly([0, 1], [[0, 0, 0.3], [0, 0, 0.15]], [[0, 0, 0]] * 2,
    ...              [[0.2, 0.2, 0.05], [0.05, 0.05, 0.15]])
    >>> encode(a)
    array([[  1,  64,  64,  73,  90,  90,  90,   6,   6,  19],
           [  0,  64,  64,  83,  90,  90,  90,  25,  25,   6]])

(decode() of that gives back the leg first, then the seat, to within half a bin.)
"""
from __future__ import annotations

import numpy as np

from .canonical import canonicalize
from .primitives import Assembly

N_CLASS = 3
N_TRANSLATION = 128
N_ROTATION = 180
N_SCALE = 128
TRANSLATION_RANGE = (-1.0, 1.0)
ROTATION_RANGE = (-np.pi, np.pi)
SCALE_RANGE = (0.0, 1.0)
N_COLUMNS = 10

# Worst-case round-trip errors inside the ranges: half a bin.
TRANSLATION_STEP = (TRANSLATION_RANGE[1] - TRANSLATION_RANGE[0]) / N_TRANSLATION
ROTATION_STEP = (ROTATION_RANGE[1] - ROTATION_RANGE[0]) / N_ROTATION
SCALE_STEP = (SCALE_RANGE[1] - SCALE_RANGE[0]) / N_SCALE


def quantize(values, lo, hi, n):
    """bin = clamp(round((v - lo) / (hi - lo) * n - 0.5), 0, n - 1)."""
    b = np.round((np.asarray(values, dtype=np.float64) - lo) / (hi - lo) * n - 0.5)
    return np.clip(b, 0, n - 1).astype(np.int64)


def dequantize(bins, lo, hi, n):
    """Bin centres: lo + (bin + 0.5) * (hi - lo) / n."""
    return lo + (np.asarray(bins, dtype=np.float64) + 0.5) * (hi - lo) / n


def quantize_angle(angles):
    """Radians -> bins 0..179 with bin 90 at 0 and wrap-around at +-pi."""
    b = np.round((np.asarray(angles, dtype=np.float64) - ROTATION_RANGE[0]) / ROTATION_STEP)
    return (b.astype(np.int64) % N_ROTATION)


def dequantize_angle(bins):
    return ROTATION_RANGE[0] + np.asarray(bins, dtype=np.float64) * ROTATION_STEP


def encode(assembly: Assembly) -> np.ndarray:
    """Assembly in the normalized frame -> (n, 10) int64 token rows, canonical and ordered."""
    return encode_with_order(assembly)[0]


def encode_with_order(assembly: Assembly):
    """``encode`` plus where each primitive went in the sorted rows.

    returns rows (n, 10) int64, equal to ``encode(assembly)``, and rank (n,) int64 with
    rank[i] the token row of primitive i (so per-primitive data such as the owner of a
    surface sample can follow the tokens: ``rank[owner]``).
    """
    a = canonicalize(assembly)
    rows = np.empty((len(a), N_COLUMNS), dtype=np.int64)
    rows[:, 0] = a.kinds
    rows[:, 1:4] = quantize(a.translation, *TRANSLATION_RANGE, N_TRANSLATION)
    rows[:, 4:7] = quantize_angle(a.rotation)
    rows[:, 7:10] = quantize(a.scale, *SCALE_RANGE, N_SCALE)
    # Sort on the quantized values so that equal bins order the same way everywhere.
    order = np.lexsort([rows[:, c] for c in (9, 8, 7, 6, 5, 4, 0, 1, 2, 3)])
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    return rows[order], rank


def decode(rows) -> Assembly:
    """(n, 10) int token rows -> Assembly (bin centres)."""
    rows = np.asarray(rows, dtype=np.int64).reshape(-1, N_COLUMNS)
    return Assembly(
        rows[:, 0],
        dequantize(rows[:, 1:4], *TRANSLATION_RANGE, N_TRANSLATION),
        dequantize_angle(rows[:, 4:7]),
        dequantize(rows[:, 7:10], *SCALE_RANGE, N_SCALE),
    )
