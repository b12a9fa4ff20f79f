"""LP solver back-ends: many small LPs stacked into one solve, through cvxpy or scipy.

Every stacked LP is ``max t_k s.t. G_k z_k <= h_k``; a back-end takes a :class:`Batch`
(the rows of all problems as flat arrays, or a list of ``(G_k, h_k)`` through
:meth:`Stack.solve`) and returns the solutions ``z_k`` (and, where the solver gives
them, the duals ``y_k >= 0`` of the rows and each LP's status).  The block-diagonal
matrix of a batch is built once per solver call (:meth:`Batch.sparse`).
:func:`make_stack` picks the back-end for a solver name, cvxpy-style: ``"CLARABEL"``
(the default, its matrices handed to Clarabel directly), any other installed cvxpy LP
solver through cvxpy, or ``"LINPROG"`` for :func:`scipy.optimize.linprog` (HiGHS)
without cvxpy.  Solver statuses map to cvxpy's names: ``"optimal"``,
``"optimal_inaccurate"``; anything else on these feasible, bounded problems is a
:class:`~icr_regrasp.core.errors.SolverError`.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys

import numpy as np

from ..core.errors import SolverError
from ..core.options import DEFAULT_SOLVER

__all__ = ["LINPROG", "DEFAULT_SOLVER", "Batch", "Stack", "CvxpyStack", "LinprogStack",
           "ClarabelStack", "make_stack",
           "register_backend", "assemble", "solver_defaults", "unit_scale", "dual_bounds"]

LINPROG = "LINPROG"   # solver name: scipy.optimize.linprog (HiGHS) directly, no cvxpy
_CHUNK_ROWS = 60000     # rows per stacked solve (bounds the solver's memory)


#: every LP is posed at a perimeter in [2**POSED_OCTAVE, 2**(POSED_OCTAVE + 1)) (:func:`unit_scale`)
POSED_OCTAVE = 9


def solver_defaults(solver, tolerance, perimeter) -> dict:
    """Default options of ``solver`` from
    :attr:`Tolerance.solver_rel <icr_regrasp.core.tolerance.Tolerance.solver_rel>`.

    Every LP is posed at a perimeter of the same size, whatever the object's
    (:func:`unit_scale`), so these tolerances are relative to the object: Clarabel gets
    duality-gap and feasibility tolerances ``solver_rel * L'`` (absolute, ``L'`` the posed
    perimeter) and ``solver_rel`` (relative), ECOS the same gap tolerances; other solvers
    keep their own defaults.  A stacked solve's gap bounds only the sum of its LPs'
    errors, so each LP is checked against its own dual bound instead (:func:`dual_bounds`),
    and every result is certified.

    Parameters
    ----------
    solver : str
    tolerance : Tolerance
    perimeter : float
        The object's perimeter L.

    Examples
    --------
    >>> from icr_regrasp.core.tolerance import Tolerance
    >>> sorted(solver_defaults("CLARABEL", Tolerance(), 10.0))
    ['tol_feas', 'tol_gap_abs', 'tol_gap_rel']
    >>> d = solver_defaults("CLARABEL", Tolerance(), 600.0)
    >>> d == solver_defaults("CLARABEL", Tolerance(), 600.0 / 2**20)
    True
    >>> solver_defaults("HIGHS", Tolerance(), 10.0)
    {}
    """
    r = tolerance.solver_rel
    posed = float(perimeter) / unit_scale(perimeter)
    if solver == "CLARABEL":
        return {"tol_gap_abs": r * posed, "tol_gap_rel": r, "tol_feas": r}
    if solver == "ECOS":
        return {"abstol": r * posed, "reltol": r}
    return {}


def unit_scale(perimeter) -> float:
    """The power of two the lengths of an LP are divided by before it is solved.

    The posed perimeter ``L / unit_scale(L)`` lies in ``[512, 1024)``
    (:data:`POSED_OCTAVE`) whatever L, so that an object scaled by any factor gives
    the solver LPs of the same size and the solver's tolerances are relative to the
    object.  A power of two, so that dividing the data by it and multiplying the
    solution back rounds nothing (and objects of that size are solved as given).

    Examples
    --------
    >>> unit_scale(563.09), unit_scale(0.0563), unit_scale(5.6e6)
    (1.0, 6.103515625e-05, 8192.0)
    """
    return float(2.0 ** (math.floor(math.log2(float(perimeter))) - POSED_OCTAVE))


_BACKENDS = {}     # solver name -> Stack subclass; every other name goes to cvxpy


def register_backend(name, stack_class) -> None:
    """Make ``solver=name`` use ``stack_class`` (a :class:`Stack` subclass) instead of cvxpy.

    ``LINPROG`` is registered this way; tests register fake back-ends.
    """
    if not (isinstance(stack_class, type) and issubclass(stack_class, Stack)):
        raise TypeError(f"a back-end is a Stack subclass, got {stack_class!r}")
    _BACKENDS[str(name).upper()] = stack_class


def make_stack(solver, opts):
    """The back-end for ``solver`` (already upper-cased) with options ``opts``."""
    return _BACKENDS.get(solver, CvxpyStack)(solver, opts)


class Batch:
    """Many LPs ``max t_k s.t. G_k z_k <= h_k`` with the same number of variables, as flat
    arrays: rows ``G`` (R, nv) and ``h`` (R,), problem ``k`` owning rows
    ``off[k]:off[k+1]``; ``lo``, ``hi`` (K, nv) optionally bound every feasible ``z_k``
    (for :func:`dual_bounds`).  ``t`` is the last variable.

    Examples
    --------
    >>> G = np.array([[0.0, 1.0], [1.0, 1.0]]); h = np.array([1.0, 3.0])
    >>> b = Batch.from_list([(G, h), (G, h)])
    >>> b.size, b.nv, b.off.tolist()
    (2, 2, [0, 2, 4])
    """

    def __init__(self, G, h, off, lo=None, hi=None):
        self.G = np.asarray(G, float)
        self.h = np.asarray(h, float)
        self.off = np.asarray(off, np.int64)
        self.lo, self.hi = lo, hi
        self.nv = self.G.shape[1]
        self.size = len(self.off) - 1

    @classmethod
    def from_list(cls, probs, boxes=None):
        """A batch from a list of ``(G_k, h_k)`` (and boxes ``(lo_k, hi_k)``)."""
        G = np.concatenate([np.asarray(g, float) for g, _ in probs])
        h = np.concatenate([np.asarray(hh, float) for _, hh in probs])
        off = np.r_[0, np.cumsum([len(hh) for _, hh in probs])]
        lo = hi = None
        if boxes is not None:
            lo = np.stack([np.asarray(b[0], float) for b in boxes])
            hi = np.stack([np.asarray(b[1], float) for b in boxes])
        return cls(G, h, off, lo, hi)

    def take(self, start, stop):
        """Problems ``start .. stop - 1`` as a batch (views)."""
        r0, r1 = self.off[start], self.off[stop]
        sl = slice(start, stop)
        return Batch(self.G[r0:r1], self.h[r0:r1], self.off[start:stop + 1] - r0,
                     None if self.lo is None else self.lo[sl],
                     None if self.hi is None else self.hi[sl])

    def problems(self):
        """The problems as a list of ``(G_k, h_k)``."""
        return [(self.G[a:b], self.h[a:b]) for a, b in zip(self.off[:-1], self.off[1:])]

    def sparse(self):
        """The block-diagonal stack as one CSC matrix (variables of problem k at
        ``k * nv .. k * nv + nv - 1``).
        """
        from scipy import sparse  # imported here: the Voronoi method needs no scipy

        R, nv = self.G.shape
        k = np.repeat(np.arange(self.size), np.diff(self.off))
        rows = np.repeat(np.arange(R), nv)
        cols = (k[:, None] * nv + np.arange(nv)).ravel()
        vals = self.G.ravel()
        nz = vals != 0
        return sparse.csc_matrix((vals[nz], (rows[nz], cols[nz])), shape=(R, self.size * nv))


class Stack:
    """Many independent LPs max t_k s.t. G_k z_k <= h_k, stacked into few solves.

    Subclasses implement :meth:`_solve_chunk`, which gets a :class:`Batch` and returns
    the solutions ``z_k`` of one stacked solve (an array (K, nv) or a list) and may set
    ``self.chunk_duals`` (the row duals ``y >= 0``: one flat array over the batch's rows,
    a list per problem, or ``None``) and ``self.chunk_status`` (``"optimal"`` or
    ``"optimal_inaccurate"``).  After :meth:`solve_batch` (or :meth:`solve`),
    :attr:`duals`, :attr:`statuses` and :attr:`bounds` hold them per problem.
    """

    def __init__(self, solver, opts):
        self.solver, self.opts = solver, opts
        self.solves = 0
        self.status = "optimal"          # the worst status of any stacked solve so far
        self.duals, self.statuses, self.bounds = [], [], []
        self.chunk_duals, self.chunk_status = None, "optimal"
        #: lengths are divided by this before a solve and multiplied back after
        #: (:func:`unit_scale`); the duals and dual bounds are those of the given LPs
        self.scale = 1.0

    def solve(self, problems, boxes=None):
        """``problems``: list of (G, h) with t the last variable.  Returns list of z.

        ``boxes``: optional list of ``(lo, hi)`` arrays bounding every feasible ``z_k``;
        with them and the duals, :attr:`bounds` holds each LP's dual upper bound
        (:func:`dual_bounds`), else ``nan``.
        """
        out, duals, statuses, bounds = [None] * len(problems), [None] * len(problems), \
            [None] * len(problems), [None] * len(problems)
        groups = {}
        for k, (G, _) in enumerate(problems):
            groups.setdefault(np.shape(G)[1], []).append(k)
        for idx in groups.values():
            batch = Batch.from_list([problems[k] for k in idx],
                                    None if boxes is None else [boxes[k] for k in idx])
            Z = self.solve_batch(batch)
            y = self.duals
            for m, k in enumerate(idx):
                out[k] = Z[m]
                duals[k] = None if y is None else y[batch.off[m]:batch.off[m + 1]]
                statuses[k] = self.statuses[m]
                bounds[k] = float(self.bounds[m])
        self.duals, self.statuses, self.bounds = duals, statuses, bounds
        return out

    def solve_batch(self, batch):
        """Solve a :class:`Batch` in chunks of at most ``_CHUNK_ROWS`` rows.

        Returns the solutions (K, nv); sets :attr:`duals` (flat over the batch's rows, or
        ``None`` if the solver gave none), :attr:`statuses` (K,) and :attr:`bounds` (K,)
        (dual bounds with the batch's boxes, else ``nan``).
        """
        K = batch.size
        Z = np.empty((K, batch.nv))
        y = np.empty(len(batch.h))
        have_y = True
        statuses = np.empty(K, object)
        start = 0
        while start < K:
            # as many problems as fit in _CHUNK_ROWS rows (at least one)
            stop = int(np.searchsorted(batch.off, batch.off[start] + _CHUNK_ROWS, side="right")) - 1
            stop = min(max(stop, start + 1), K)
            chunk = batch.take(start, stop)
            posed = chunk if self.scale == 1.0 else Batch(chunk.G, chunk.h / self.scale, chunk.off)
            self.chunk_duals, self.chunk_status = None, "optimal"
            Z[start:stop] = self.scale * np.asarray(self._solve_chunk(posed),
                                                    float).reshape(stop - start, -1)
            cd = self.chunk_duals
            if cd is None:
                have_y = False
            else:
                r0, r1 = batch.off[start], batch.off[stop]
                y[r0:r1] = np.concatenate([np.ravel(v) for v in cd]) \
                    if isinstance(cd, (list, tuple)) else np.ravel(cd)
            statuses[start:stop] = self.chunk_status
            if self.chunk_status != "optimal":
                self.status = self.chunk_status
            start = stop
        self.duals = y if have_y else None
        self.statuses = statuses
        if have_y and batch.lo is not None:
            self.bounds = _dual_bounds(batch, y)
        else:
            self.bounds = np.full(K, np.nan)
        return Z

    def _solve_chunk(self, batch):  # pragma: no cover - abstract
        raise NotImplementedError


@contextlib.contextmanager
def _banner_off_stdout(active):
    """Send what a C solver library prints on file descriptor 1 to stderr (HiGHS's banner).

    Python-level ``sys.stdout`` is flushed first and untouched otherwise, so the
    tables of the command line stay clean when piped.
    """
    if not active:
        yield
        return
    try:
        sys.stdout.flush()
        saved = os.dup(1)
    except (OSError, ValueError, AttributeError):  # no real stdout (captured, closed)
        yield
        return
    try:
        os.dup2(2, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


class CvxpyStack(Stack):
    """The stacked LPs solved through cvxpy with any installed LP solver."""

    def _solve_chunk(self, batch):
        import cvxpy as cp  # imported here: cvxpy's first import costs ~1 s

        Gs, h = batch.sparse(), batch.h
        nv = batch.nv
        z = cp.Variable(batch.size * nv)
        tidx = np.arange(batch.size) * nv + nv - 1
        con = Gs @ z <= h
        prob = cp.Problem(cp.Maximize(cp.sum(z[tidx])), [con])
        opts = dict(self.opts)
        try:
            with _banner_off_stdout(self.solver == "HIGHS" and not opts.get("verbose")):
                prob.solve(solver=self.solver, **opts)
        except cp.error.SolverError as err:
            raise SolverError(f"LP solver {self.solver} failed: {err}") from err
        except (ValueError, TypeError) as err:
            raise SolverError(f"LP solver {self.solver} rejected the problem or its options "
                              f"{sorted(opts)}: {err}") from err
        self.solves += 1
        st = prob.status
        if st == cp.OPTIMAL_INACCURATE:
            self.chunk_status = "optimal_inaccurate"
        elif st != cp.OPTIMAL or z.value is None:
            # every stacked LP is feasible and bounded by construction
            raise SolverError(f"LP solver {self.solver} returned status {st!r} on a feasible, "
                              f"bounded problem")
        y = con.dual_value
        if y is not None:
            self.chunk_duals = np.asarray(y, float).ravel()
        return np.asarray(z.value, float).reshape(batch.size, nv)


class LinprogStack(Stack):
    """The same stacked LPs solved by :func:`scipy.optimize.linprog` (HiGHS), without cvxpy.

    Chosen with ``solver="LINPROG"``; ``**solver_opts`` go to linprog's
    ``options`` (e.g. ``presolve=False``, ``dual_feasibility_tolerance=1e-10``).
    """

    def _solve_chunk(self, batch):
        from scipy.optimize import linprog  # imported here: only this back-end needs it

        nv = batch.nv
        c = np.zeros(batch.size * nv)
        c[nv - 1::nv] = -1.0
        opts = dict(self.opts)
        method = opts.pop("method", "highs")
        try:
            res = linprog(c, A_ub=batch.sparse(), b_ub=batch.h, bounds=(None, None),
                          method=method, options=opts or None)
        except (ValueError, TypeError) as err:
            raise SolverError(f"LP solver LINPROG ({method}) rejected the problem or its options "
                              f"{sorted(opts)}: {err}") from err
        self.solves += 1
        if res.status != 0 or res.x is None:
            raise SolverError(f"LP solver LINPROG ({method}) returned status {res.status} "
                              f"({res.message}) on a feasible, bounded problem")
        marg = getattr(getattr(res, "ineqlin", None), "marginals", None)
        if marg is not None:
            self.chunk_duals = -np.asarray(marg, float)   # minimising -sum t: duals are <= 0
        return np.asarray(res.x, float).reshape(batch.size, nv)


def dual_bounds(probs, duals, boxes):
    """Upper bounds on each LP's optimum from its duals (weak duality, any accuracy).

    For ``max t s.t. G z <= h`` and any ``y >= 0`` with residual ``r = G^T y - e_t``,
    every feasible ``z`` in the box ``[lo, hi]`` has
    ``t = y^T G z - r^T z <= h^T y - r^T z0 + |r|^T w`` (``z0`` the box centre, ``w`` its
    half-widths), so the bound holds however inaccurate the solver's duals are.

    Examples
    --------
    >>> G = np.array([[0.0, 1.0], [1.0, 1.0]]); h = np.array([1.0, 3.0])   # t <= 1, x + t <= 3
    >>> box = (np.array([-5.0, -1.0]), np.array([5.0, 1.0]))
    >>> float(dual_bounds([(G, h)], [np.array([1.0, 0.0])], [box])[0])
    1.0
    """
    out = np.empty(len(probs))
    groups = {}
    for k, (G, _) in enumerate(probs):
        groups.setdefault(np.shape(G)[1], []).append(k)
    for idx in groups.values():
        batch = Batch.from_list([probs[k] for k in idx], [boxes[k] for k in idx])
        y = np.concatenate([np.ravel(np.asarray(duals[k], float)) for k in idx])
        out[idx] = _dual_bounds(batch, y)
    return out


def _dual_bounds(batch, y):
    """:func:`dual_bounds` of every problem of a :class:`Batch`, duals ``y`` flat."""
    y = np.maximum(np.asarray(y, float), 0.0)
    starts = batch.off[:-1]
    r = np.add.reduceat(batch.G * y[:, None], starts, axis=0)
    r[:, -1] -= 1.0
    hy = np.add.reduceat(batch.h * y, starts)
    z0 = 0.5 * (batch.lo + batch.hi)
    w = 0.5 * (batch.hi - batch.lo)
    return hy - np.einsum("kv,kv->k", r, z0) + np.einsum("kv,kv->k", np.abs(r), w)


class ClarabelStack(Stack):
    """The stacked LPs handed to Clarabel directly: the block-diagonal matrix is built
    once (:meth:`Batch.sparse`) and passed as Clarabel's ``A``, no cvxpy canonicalisation.

    Chosen for ``solver="CLARABEL"``; ``**solver_opts`` are Clarabel settings
    (``tol_gap_abs``, ``max_iter``, …).  The same solver through cvxpy gives the same
    LPs; results are certified either way.
    """

    def _solve_chunk(self, batch):
        import clarabel  # imported here: only this back-end needs it
        from scipy import sparse

        nv = batch.nv
        nvar = batch.size * nv
        q = np.zeros(nvar)
        q[nv - 1::nv] = -1.0
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        opts = dict(self.opts)
        opts.pop("verbose", None)
        for key, val in opts.items():
            try:
                setattr(settings, key, val)
            except (AttributeError, TypeError, ValueError) as err:
                raise SolverError(f"LP solver CLARABEL rejected the option {key}={val!r}: "
                                  f"{err}") from err
        h = batch.h
        try:
            sol = clarabel.DefaultSolver(sparse.csc_matrix((nvar, nvar)), q, batch.sparse(), h,
                                         [clarabel.NonnegativeConeT(len(h))], settings).solve()
        except (ValueError, TypeError, RuntimeError) as err:
            raise SolverError(f"LP solver CLARABEL failed: {err}") from err
        self.solves += 1
        st = str(sol.status)
        if st == "AlmostSolved":
            self.chunk_status = "optimal_inaccurate"
        elif st != "Solved":
            raise SolverError(f"LP solver CLARABEL returned status {st!r} on a feasible, "
                              f"bounded problem")
        self.chunk_duals = np.asarray(sol.z, float)
        return np.asarray(sol.x, float).reshape(batch.size, nv)


def assemble(probs):
    """Block-diagonal stack of problems (G_k, h_k) with equal numbers of variables: one
    sparse matrix, the rhs, variable offsets.

    Examples
    --------
    >>> G = np.array([[0.0, 1.0], [1.0, 1.0]]); h = np.array([1.0, 3.0])
    >>> Gs, hs, off = assemble([(G, h), (G, h)])
    >>> Gs.shape, off.tolist()
    ((4, 4), [0, 2, 4])
    """
    batch = Batch.from_list(probs)
    return batch.sparse(), batch.h, np.arange(batch.size + 1) * batch.nv


register_backend(LINPROG, LinprogStack)
register_backend(DEFAULT_SOLVER, ClarabelStack)
