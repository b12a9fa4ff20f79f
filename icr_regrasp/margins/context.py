"""The block grid of the LP method: one axis of a graph's pieces, cell by cell.

A :class:`Context` holds, for one switching graph (or one hand case) and one
shared axis, the pieces seen with ``x`` the shared coordinate: their
normalised half-planes, which of them are their whole cell, the pieces of each
node per cell, the unwrapped cell boundaries, and the table of the blocks
built so far (:class:`~icr_regrasp.margins.blocks.BlockTable`), grown as the
enumeration asks for new blocks.
"""

from __future__ import annotations

import math

import numpy as np

from .blocks import block_table

__all__ = ["Context"]


class Context:
    """Per-(graph, axis) geometry: pieces seen with x = shared coordinate.

    Parameters
    ----------
    polygon : Polygon
        The object (its edge grid: ``n``, ``L``, the cumulative arc lengths).
    tolerance : Tolerance
        Lengths below ``tolerance.length(L)`` count as zero.
    cells : array_like, shape (P, 2)
        The grid cell ``(i, j)`` of each piece.
    halfplanes : array_like, shape (P, M, 3)
        Each piece's half-planes ``a u + b w + c >= 0``.
    piece_node : array_like, shape (P,)
        The node of each piece; a node has at most one piece per cell.
    axis : {"u", "w"}
        The coordinate the two grasps of a switch share (``x`` here).

    Attributes
    ----------
    table : BlockTable or None
        The blocks built so far (:meth:`blocks` adds to it).
    """

    def __init__(self, polygon, tolerance, cells, halfplanes, piece_node, axis):
        """Pieces ``halfplanes`` (P, M, 3), at most one per grid cell ``cells`` (P, 2) of a
        node ``piece_node`` (P,), on the polygon's edge grid; ``axis`` the shared one.
        """
        poly = polygon
        self.n, self.L = poly.n, poly.perimeter
        self.cum = poly.cumulative
        self._cum = self.cum.tolist()
        self.tol = tolerance.length(self.L)
        swap = axis == "w"
        cells = np.asarray(cells)
        cells = cells[:, ::-1] if swap else cells
        H = np.asarray(halfplanes, float)
        hx, hy = (H[..., 1], H[..., 0]) if swap else (H[..., 0], H[..., 1])
        hc = H[..., 2]
        nrm = np.abs(hx) + np.abs(hy)
        nrm = np.where(nrm > 0, nrm, 1.0)
        self.hx, self.hy, self.hc = hx / nrm, hy / nrm, hc / nrm
        x0, x1 = self.cum[cells[:, 0]], self.cum[cells[:, 0] + 1]
        y0, y1 = self.cum[cells[:, 1]], self.cum[cells[:, 1] + 1]
        corners = [(x0, y0), (x1, y0), (x0, y1), (x1, y1)]
        vals = np.stack([self.hx * cx[:, None] + self.hy * cy[:, None] + self.hc
                         for cx, cy in corners])
        self.redundant = np.all(vals >= 0, axis=0)          # (P, 4): holds on the whole cell
        self.full = self.redundant.all(axis=1)               # the piece is its whole cell
        # inside a block, a cell's half-planes are checked at its worst corners only
        worst = self.hc + self.hx * np.where(self.hx > 0, x0[:, None], x1[:, None]) \
            + self.hy * np.where(self.hy > 0, y0[:, None], y1[:, None])
        self.inner_ok = np.all(self.redundant | (worst >= -self.tol), axis=1)
        self.cells = cells
        node = np.asarray(piece_node)
        n = self.n
        key = (node.astype(np.int64) * n + cells[:, 0]) * n + cells[:, 1]
        order = np.argsort(key, kind="stable")
        self.order, self.key = order, key[order]
        # occupied cells per node (one code per cell) and whether the cell is whole
        self.okey, first = np.unique(self.key, return_index=True)
        self.ofull = np.logical_or.reduceat(self.full[order], first) if len(first) else \
            np.zeros(0, bool)
        # X(k) for unwrapped cell boundaries k in -n .. 3n + 1 (index k + n)
        k = np.arange(-n, 3 * n + 2)
        self.Xu = self.cum[k % n] + (k // n) * self.L
        self._nn = int(node.max(initial=0)) + 1
        self._ids = {}          # block key -> row in the block table (huge grids)
        self._known = np.zeros(0, np.int64)      # block codes seen (sorted) and their rows
        self._known_id = np.zeros(0, np.int64)
        self.table = None       # the block table (BlockTable)

    @classmethod
    def of_graph(cls, sg, axis):
        """The context of a switching graph's own pieces and nodes."""
        gs = sg.grasps
        return cls(sg.polygon, gs.tolerance, gs.cells, gs.halfplanes, sg.nodes.piece_node, axis)

    def X(self, k):
        if isinstance(k, (int, np.integer)):
            return self._cum[k % self.n] + (k // self.n) * self.L
        k = np.asarray(k)
        return self.cum[k % self.n] + (k // self.n) * self.L

    def cell_of(self, x):
        """Unwrapped index of the cell [X(k), X(k+1)) holding coordinate x (arrays too)."""
        if np.ndim(x) == 0:
            q = math.floor(x / self.L)
            r = x - q * self.L
            k = int(np.searchsorted(self.cum, r, side="right")) - 1
            return min(max(k, 0), self.n - 1) + q * self.n
        x = np.asarray(x, float)
        q = np.floor(x / self.L)
        r = x - q * self.L
        k = np.searchsorted(self.cum, r, side="right") - 1
        return np.clip(k, 0, self.n - 1) + q.astype(np.int64) * self.n

    def pieces_at(self, node, cols, rows):
        """Pieces of ``node`` in fundamental cells (cols, rows): (first, count) arrays."""
        k = (np.int64(node) * self.n + cols) * self.n + rows
        lo = np.searchsorted(self.key, k, side="left")
        hi = np.searchsorted(self.key, k, side="right")
        return lo, hi - lo

    def _code(self, keys):
        """One int64 per block key (K, 5) ``(node, i0, i1, j0, j1)``, or None if the
        codes would not fit.
        """
        n = self.n
        if self._nn * 16 * n ** 4 >= 2 ** 62:
            return None
        node, i0, i1, j0, j1 = keys.T
        return (((node * (4 * n) + i0 + n) * n + i1 - i0) * (2 * n) + j0) * (2 * n) + j1 - j0

    def blocks(self, keys):
        """Rows of the block table for block keys (K, 5) ``(node, i0, i1, j0, j1)``;
        new blocks are built (:func:`~icr_regrasp.margins.blocks.block_table`), -1 for
        blocks admitting no square.
        """
        keys = np.asarray(keys, np.int64).reshape(-1, 5)
        code = self._code(keys)
        if code is None:                                     # huge grids: tuples
            uk, inv = np.unique(keys, axis=0, return_inverse=True)
            tup = list(map(tuple, uk.tolist()))
            got = np.array([self._ids.get(t, -2) for t in tup], np.int64)
        else:
            uc, first, inv = np.unique(code, return_index=True, return_inverse=True)
            uk = keys[first]
            pos = np.minimum(np.searchsorted(self._known, uc), len(self._known) - 1)
            got = np.where(self._known[pos] == uc, self._known_id[pos], -2) \
                if len(self._known) else np.full(len(uc), -2, np.int64)
        inv = inv.ravel()
        new = np.flatnonzero(got == -2)
        if len(new):
            tab = block_table(self, uk[new])
            start = 0 if self.table is None else self.table.size
            self.table = tab if self.table is None else self.table.extend(tab)
            nid = np.where(tab.ok, start + np.arange(len(new)), -1)
            got[new] = nid
            if code is None:
                for i, v in zip(new.tolist(), nid.tolist()):
                    self._ids[tup[i]] = v
            else:
                kc = np.r_[self._known, uc[new]]
                o = np.argsort(kc, kind="stable")
                self._known, self._known_id = kc[o], np.r_[self._known_id, nid][o]
        return got[inv]
