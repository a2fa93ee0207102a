"""Rows: equal primitives repeated at an equal step (a fence's pickets, a staircase's treads, shelves).

    from primitive_anything_addon.core.rows import row_members
    in_row = row_members(assembly)       # (n,) bool

Each primitive pays a price in the choice between answers (postprocess.py), so one slab over a
staircase's open treads wins against the treads whenever it fits nearly as well, although the
gaps between them show in the samples and a person would block out every tread.  A row of equal
parts at an equal step is structure, not detail: post-processing prices its members as it prices
the decoder's parts kept whole (``whole_cost``).  Equal means the same kind and sorted half-extents
within ``SHAPE_TOL``; a row is at least ``MIN_LENGTH`` of them, each the step from the last
within ``STEP_TOL`` of the step.
"""
from __future__ import annotations

import numpy as np

MIN_LENGTH = 3  # two of a kind are a pair (mirror images, a table's legs), not yet a row
SHAPE_TOL = 0.35  # half-extents (sorted) differ by at most this fraction of the larger ...
SHAPE_FLOOR = 0.005  # ... plus this (model frame: refinement's noise on thin boards)
STEP_TOL = 0.2  # each centre within this fraction of the step from where the row puts it
MIN_STEP = 0.01  # model frame: two primitives closer than this are duplicates, not a row


def row_members(a) -> np.ndarray:
    """Which primitives of ``a`` belong to a row.  -> (n,) bool"""
    n = len(a)
    member = np.zeros(n, dtype=bool)
    if n < MIN_LENGTH:
        return member
    s = np.sort(a.scale, axis=1)
    c = a.translation
    same = (a.kinds[:, None] == a.kinds[None, :]) & np.all(
        np.abs(s[:, None] - s[None, :]) <= SHAPE_TOL * np.maximum(s[:, None], s[None, :]) + SHAPE_FLOOR, axis=2)
    np.fill_diagonal(same, False)
    for i in range(n):
        if same[i].sum() < MIN_LENGTH - 1:
            continue
        for j in np.flatnonzero(same[i]):
            if member[i] and member[j]:
                continue
            step = c[j] - c[i]
            length = float(np.linalg.norm(step))
            if length < MIN_STEP:
                continue
            chain, last = [i, int(j)], int(j)
            while True:  # extend the row forward, one step at a time
                miss = np.linalg.norm(c - (c[last] + step), axis=1)
                miss[~same[i]] = np.inf
                miss[chain] = np.inf
                k = int(np.argmin(miss))
                if miss[k] > STEP_TOL * length:
                    break
                chain.append(k)
                last = k
            if len(chain) >= MIN_LENGTH:
                member[chain] = True
    return member
