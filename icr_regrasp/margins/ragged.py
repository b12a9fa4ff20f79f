"""Vectorised helpers over ragged groups (the LP method's enumeration and stacking).

A ragged array is a flat array cut into consecutive groups; these helpers index,
search and cut such groups without a Python loop over them.
"""

from __future__ import annotations

import numpy as np

__all__ = ["expand", "first_of_groups", "last_true", "run_starts"]


def expand(counts):
    """For ragged groups of ``counts``: (group index, index within the group) per element."""
    counts = np.asarray(counts, np.int64)
    g = np.repeat(np.arange(len(counts)), counts)
    start = np.cumsum(counts) - counts
    return g, np.arange(len(g)) - start[g]


def last_true(pred, k, lo, hi):
    """The largest integer ``k`` in [lo, hi] with ``pred(k)`` true, starting from a guess
    (``pred`` monotone: true up to some point); ``lo`` where none holds beyond it.
    """
    k = np.clip(k, lo, hi)
    while True:
        up = (k < hi) & pred(np.minimum(k + 1, hi))
        down = (k > lo) & ~pred(k)
        if not (up.any() or down.any()):
            return k
        k = k + up - down


def first_of_groups(ok):
    """Index of the first element of each group in a sorted group-id array ``ok``."""
    return np.flatnonzero(np.r_[True, ok[1:] != ok[:-1]]) if len(ok) else np.zeros(0, np.int64)


def run_starts(q, row, first):
    """Run starts (rows consecutive within a group ``q``) and group starts, as masks."""
    g = np.zeros(len(q), bool)
    g[first] = True
    start = g.copy()
    start[1:] |= row[1:] != row[:-1] + 1
    return start, g
