"""Connected grasp sets (the nodes of the switching graph).

Pieces in neighbouring cells are joined when their closures share a boundary
segment of positive length on the common cell line (``u = L_{i+1}`` or
``w = L_{j+1}``, seams included).  The decision uses the pieces' own
intervals on that line, computed in exact local coordinates (clipping keeps
``s = l_i`` bit-exact on the cell side), so it never depends on a polygon
union.  Components come from a vectorised union-find (:func:`_component_roots`;
no scipy on the way from a shape to its switching graph).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..geometry.arcs import merge_arcs
from .pieces import GraspSet

__all__ = ["NodeSet", "Portal", "connected_nodes"]

_DENSE_CELLS = 1 << 24   # up to this many cells, neighbours are found in a cell -> piece table
_ROWS = 1 << 14          # portal rows written at once


@dataclass(frozen=True)
class Portal:
    """A shared boundary segment between two joined pieces.

    ``axis`` 0: the pieces meet across the line ``u = line`` (piece ``a`` on the
    left, ``b`` on the right); 1: across ``w = line`` (``a`` below, ``b`` above).
    ``lo, hi`` bound the segment in the other coordinate.  Coordinates are
    those of piece ``a``'s cell; ``b``'s copy is shifted by ``-L`` along
    ``axis`` when the portal lies on the seam (``line == L``).
    """

    a: int
    b: int
    axis: int
    line: float
    lo: float
    hi: float


class NodeSet:
    """The partition of the pieces into connected sets on the torus.

    Attributes
    ----------
    grasps : GraspSet
    piece_node : ndarray of int, shape (P,)
        Node id of each piece.  Nodes are numbered in the order of their
        first piece (by cell, then kind).
    portals : ndarray, shape (Q, 6)
        Rows ``(a, b, axis, line, lo, hi)`` as in :class:`Portal`.
    offsets : ndarray of int, shape (P, 2)
        Lift of each piece to the plane: piece ``k`` of a node sits at
        ``vertices + offsets[k] * L`` in one connected copy of its node.
    """

    def __init__(self, grasps: GraspSet):
        self.grasps = grasps
        P = grasps.num_pieces
        self.portals = self._find_portals(grasps)
        a = self.portals[:, 0].astype(np.int64)
        b = self.portals[:, 1].astype(np.int64)
        # each set is named by its first piece, so ids follow the first pieces' order
        roots = _component_roots(P, a, b)
        first = roots == np.arange(P)
        self.piece_node = (np.cumsum(first) - 1)[roots]
        self.num_nodes = int(np.count_nonzero(first))

    @staticmethod
    def _find_portals(grasps) -> np.ndarray:
        """The portal rows (subclasses with other piece layouts override this)."""
        return _portals(grasps)

    # ----------------------------------------------------------- per node
    @cached_property
    def node_pieces(self) -> list:
        """Piece indices of each node."""
        order = np.argsort(self.piece_node, kind="stable")
        cuts = np.searchsorted(self.piece_node[order], np.arange(1, self.num_nodes))
        return np.split(order, cuts)

    @cached_property
    def areas(self) -> np.ndarray:
        """Area of each node."""
        return np.bincount(self.piece_node, weights=self.grasps.areas, minlength=self.num_nodes)

    @cached_property
    def u_arcs(self) -> list:
        """Projection of each node on the u axis, as arcs ``(start, end)``."""
        return merge_arcs(*_projection(self.grasps, self.piece_node, self.num_nodes, 0),
                          self.num_nodes, self.grasps.polygon.perimeter, self._eps)

    @cached_property
    def w_arcs(self) -> list:
        """Projection of each node on the w axis, as arcs ``(start, end)``."""
        return merge_arcs(*_projection(self.grasps, self.piece_node, self.num_nodes, 1),
                          self.num_nodes, self.grasps.polygon.perimeter, self._eps)

    @property
    def _eps(self) -> float:
        return self.grasps.tolerance.length(self.grasps.polygon.perimeter)

    @cached_property
    def _lift(self):
        """Offsets of the pieces and, per node, whether it winds around the torus.

        One BFS over the piece adjacency (from a virtual root joined to the
        first piece of every node), then the seam shifts summed along the tree
        by pointer doubling, so no Python loop runs over the pieces.
        """
        from scipy.sparse import coo_matrix  # imported here: scipy.sparse costs ~0.2 s to import
        from scipy.sparse.csgraph import breadth_first_order

        P = self.grasps.num_pieces
        L = self.grasps.polygon.perimeter
        wraps = np.zeros(self.num_nodes, dtype=bool)
        if P == 0:
            return np.zeros((0, 2), np.int64), wraps
        a = self.portals[:, 0].astype(np.int64)
        b = self.portals[:, 1].astype(np.int64)
        axis = self.portals[:, 2].astype(np.int64)
        seam = self.portals[:, 3] >= L - self._eps
        s = np.zeros((len(a), 2), np.int64)
        s[np.flatnonzero(seam), axis[seam]] = 1
        roots = np.array([p[0] for p in self.node_pieces], dtype=np.int64)
        rows = np.r_[a, b, np.full(len(roots), P)]
        cols = np.r_[b, a, roots]
        adj = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(P + 1, P + 1)).tocsr()
        _order, pred = breadth_first_order(adj, P, directed=False)
        pred = pred[:P].copy()
        top = pred == P
        pred[top] = np.flatnonzero(top)
        # shift of the tree edge pred[k] -> k
        code = coo_matrix((np.r_[np.arange(1, len(a) + 1), -np.arange(1, len(a) + 1)],
                           (np.r_[a, b], np.r_[b, a])), shape=(P, P)).tocsr()
        c = np.asarray(code[pred, np.arange(P)]).ravel().astype(np.int64)
        step = np.zeros((P, 2), np.int64)
        nz = c != 0
        step[nz] = np.sign(c[nz])[:, None] * s[np.abs(c[nz]) - 1]
        off, anc = step, pred
        while True:  # invariant: off[k] = shifts from k up to anc[k]
            off = off + off[anc]
            nxt = anc[anc]
            if np.array_equal(nxt, anc):
                break
            anc = nxt
        bad = np.any(off[a] + s != off[b], axis=1)
        wraps[self.piece_node[a[bad]]] = True
        return off, wraps

    @property
    def offsets(self) -> np.ndarray:
        return self._lift[0]

    @property
    def wraps(self) -> np.ndarray:
        """True for nodes that wind around the torus (no single planar copy)."""
        return self._lift[1]

    def node_geometry(self, node: int):
        """The node as a shapely (Multi)Polygon in the fundamental square [0, L)²."""
        import shapely

        polys = [self.grasps.pieces[k].to_shapely() for k in self.node_pieces[node]]
        return shapely.union_all(polys)

    def portal(self, k: int) -> Portal:
        a, b, axis, line, lo, hi = self.portals[k]
        return Portal(int(a), int(b), int(axis), float(line), float(lo), float(hi))


def _component_roots(n, a, b) -> np.ndarray:
    """The smallest vertex of each vertex's connected component (vertices ``0 … n-1``, edges ``a[k]-b[k]``).

    A vectorised union-find: each round hooks the larger root of every edge
    whose ends have different roots onto the smaller one, then jumps pointers
    until every vertex points at its root; a vertex never points above
    itself, so the roots are the components' smallest vertices.  Only the
    edges still joining two roots go on to the next round.

    Examples
    --------
    >>> _component_roots(6, np.array([4, 1, 5]), np.array([3, 2, 1])).tolist()
    [0, 1, 1, 3, 3, 1]
    """
    dt = np.int32 if n < np.iinfo(np.int32).max else np.int64
    parent = np.arange(n, dtype=dt)
    lo, hi = np.minimum(a, b).astype(dt), np.maximum(a, b).astype(dt)
    while len(lo):
        np.minimum.at(parent, hi, lo)
        while True:
            up = parent[parent]
            if np.array_equal(up, parent):
                break
            parent = up
        ra, rb = parent[lo], parent[hi]
        keep = ra != rb
        lo, hi = np.minimum(ra[keep], rb[keep]), np.maximum(ra[keep], rb[keep])
    return parent.astype(np.int64)


def connected_nodes(grasps: GraspSet) -> NodeSet:
    """Partition the pieces of a grasp set into nodes (connected sets)."""
    return NodeSet(grasps)


def _projection(G: GraspSet, piece_node, num_nodes, axis):
    """``(labels, lo, hi)``: intervals whose union per node is its projection on ``axis``.

    A whole-cell piece projects onto its cell's whole column (``axis`` 0) or
    row: one interval per node and column stands for all of them (the clipped
    pieces of that column lie inside it, so the union is unchanged); the
    clipped pieces give their own bounds, as :attr:`GraspSet.bounds` does.
    """
    n = G.polygon.n
    cum = G.polygon.cumulative
    whole = np.flatnonzero(G.whole)
    cut = np.flatnonzero(~G.whole)
    col = G.cells[whole, axis]
    key = piece_node[whole] * n + col
    if num_nodes * n <= 4 * len(key) + (1 << 16):
        mark = np.zeros(num_nodes * n, bool)
        mark[key] = True
        key = np.flatnonzero(mark)
    else:
        key = np.unique(key)
    lab, col = np.divmod(key, n)
    v = G.local[cut, :, axis] + cum[G.cells[cut, axis]][:, None]  # NaN padding: fmin/fmax skip it
    return (np.concatenate([lab, piece_node[cut]]),
            np.concatenate([cum[col], np.fmin.reduce(v, axis=1)]),
            np.concatenate([cum[col + 1], np.fmax.reduce(v, axis=1)]))


def _side_intervals(G: GraspSet):
    """Each piece's interval on its four cell sides (NaN where it does not touch).

    Whole-cell pieces cover their sides entirely; only the clipped ones are
    measured from their vertices.
    """
    P = G.num_pieces
    lens = G.polygon.edge_lengths
    li = lens[G.cells[:, 0]]
    lj = lens[G.cells[:, 1]]
    zero = np.zeros(P)
    right, left, top, bottom = ((zero.copy(), lj.copy()), (zero.copy(), lj.copy()),
                                (zero.copy(), li.copy()), (zero.copy(), li.copy()))
    cut = np.flatnonzero(~G.whole)
    if len(cut):
        s = G.local[cut, :, 0]
        r = G.local[cut, :, 1]
        eps = G.tolerance.length(G.polygon.perimeter)

        def interval(side, on, coord):
            # NaN marks vertices off the side; fmin/fmax skip NaN, all-NaN rows stay NaN
            c = np.where(on, coord, np.nan)
            side[0][cut] = np.fmin.reduce(c, axis=1)
            side[1][cut] = np.fmax.reduce(c, axis=1)

        with np.errstate(invalid="ignore"):
            interval(right, np.abs(s - li[cut, None]) <= eps, r)
            interval(left, np.abs(s) <= eps, r)
            interval(top, np.abs(r - lj[cut, None]) <= eps, s)
            interval(bottom, np.abs(r) <= eps, s)
    return right, left, top, bottom, P


def _portals(G: GraspSet) -> np.ndarray:
    right, left, top, bottom, P = _side_intervals(G)
    if P == 0:
        return np.zeros((0, 6))
    n = G.polygon.n
    cum = G.polygon.cumulative
    ci, cj = G.cells[:, 0], G.cells[:, 1]
    keys = ci * n + cj                             # sorted: pieces are in cell order
    eps = G.tolerance.length(G.polygon.perimeter)
    # a cell holds at most two pieces: ``pair`` where a piece's cell continues in the next
    pair = np.zeros(P + 1, bool)
    np.equal(keys[1:], keys[:-1], out=pair[:P - 1])
    starts = np.flatnonzero(~pair[:P])             # last piece of each cell
    starts[1:] = starts[:-1] + 1
    starts[0] = 0                                  # first piece of each cell
    if n * n <= _DENSE_CELLS:
        first = np.full(n * n, P, np.int32 if P < 2**31 else np.int64)   # first piece of
        first[keys[starts]] = starts                                       # each cell, P: none

        def find(nk):
            return first[nk]
    else:
        ukeys = keys[starts]

        def find(nk):
            q = np.searchsorted(ukeys, nk)
            q = np.minimum(q, len(ukeys) - 1)
            return np.where(ukeys[q] == nk, starts[q], P)
    found = []
    last_row = np.searchsorted(ci, n - 1)          # pieces of row i = n - 1 (u wraps)
    last_col = cj == n - 1                         # pieces of column j = n - 1 (w wraps)
    for axis, (mine, theirs) in enumerate(((right, left), (top, bottom))):
        has = np.flatnonzero(~np.isnan(mine[0]))
        if axis == 0:                              # the cell (i + 1, j)
            nk = keys + n
            nk[last_row:] -= n * n
        else:                                      # the cell (i, j + 1)
            nk = keys + 1
            nk[last_col] -= n
        if len(has) < P:
            nk = nk[has]
        q = find(nk)
        hit = q < P
        a = np.flatnonzero(hit) if len(has) == P else has[hit]
        q = q[hit]
        for off in (0, 1):
            if off:
                two = pair[q]
                a, q = a[two], q[two] + 1
            olo = np.maximum(mine[0][a], theirs[0][q])
            ohi = np.minimum(mine[1][a], theirs[1][q])
            good = ohi - olo > eps
            found.append((axis, a[good], q[good], olo[good], ohi[good]))
    out = np.empty((sum(len(f[1]) for f in found), 6))
    pos = 0
    for axis, a, q, olo, ohi in found:
        ca, cb = (ci[a], cj[a]) if axis == 0 else (cj[a], ci[a])
        for s in range(0, len(a), _ROWS):     # row blocks: the six columns written in cache
            e = min(len(a), s + _ROWS)
            rows = out[pos + s:pos + e]
            rows[:, 0], rows[:, 1], rows[:, 2] = a[s:e], q[s:e], axis
            rows[:, 3] = cum[ca[s:e] + 1]
            base = cum[cb[s:e]]
            np.add(base, olo[s:e], out=rows[:, 4])
            np.add(base, ohi[s:e], out=rows[:, 5])
        pos += len(a)
    return out
