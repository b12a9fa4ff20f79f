"""LP solver back-ends: many small LPs stacked into one solve, through cvxpy or scipy.

Every stacked LP is ``max t_k s.t. G_k z_k <= h_k``; a back-end takes a list of
``(G_k, h_k)`` and returns the solutions ``z_k`` (and, where the solver gives them,
the duals ``y_k >= 0`` of the rows and each LP's status).  :func:`make_stack` picks the
back-end for a solver name, cvxpy-style: ``"CLARABEL"`` (the default, its matrices
assembled here and handed to Clarabel directly), any other installed cvxpy LP solver
through cvxpy, or ``"LINPROG"`` for :func:`scipy.optimize.linprog` (HiGHS) without
cvxpy.  Solver statuses map to cvxpy's names
(:data:`STATUS`): ``"optimal"``, ``"optimal_inaccurate"``; anything else on
these feasible, bounded problems is a :class:`~icr_regrasp.errors.SolverError`.
"""

from __future__ import annotations

import contextlib
import os
import sys

import numpy as np
from scipy import sparse

from ..errors import SolverError

__all__ = ["LINPROG", "DEFAULT_SOLVER", "Stack", "CvxpyStack", "LinprogStack", "ClarabelStack",
           "make_stack",
           "register_backend", "assemble", "solver_defaults", "dual_bounds"]

LINPROG = "LINPROG"   # solver name: scipy.optimize.linprog (HiGHS) directly, no cvxpy
DEFAULT_SOLVER = "CLARABEL"
_CHUNK_ROWS = 60000     # rows per stacked solve (bounds the solver's memory)


def solver_defaults(solver, tolerance, perimeter) -> dict:
    """Default options of ``solver`` from
    :attr:`Tolerance.solver_rel <icr_regrasp.tolerance.Tolerance.solver_rel>`.

    Clarabel gets duality-gap and feasibility tolerances ``solver_rel * L`` (absolute)
    and ``solver_rel`` (relative), ECOS the same gap tolerances; other solvers keep their
    own defaults.  A stacked
    solve's gap bounds only the sum of its LPs' errors, so each LP is checked against
    its own dual bound instead (:func:`dual_bounds`), and every result is certified.

    Examples
    --------
    >>> from icr_regrasp.tolerance import Tolerance
    >>> sorted(solver_defaults("CLARABEL", Tolerance(), 10.0))
    ['tol_feas', 'tol_gap_abs', 'tol_gap_rel']
    >>> solver_defaults("HIGHS", Tolerance(), 10.0)
    {}
    """
    r = tolerance.solver_rel
    if solver == "CLARABEL":
        return {"tol_gap_abs": r * perimeter, "tol_gap_rel": r, "tol_feas": r}
    if solver == "ECOS":
        return {"abstol": r * perimeter, "reltol": r}
    return {}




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


class Stack:
    """Many independent LPs max t_k s.t. G_k z_k <= h_k, stacked into few solves.

    Subclasses implement :meth:`_solve_chunk`, which returns the solutions ``z_k`` of one
    stacked solve and may set ``self.chunk_duals`` (the row duals ``y_k >= 0`` of each LP,
    or ``None``) and ``self.chunk_status`` (``"optimal"`` or ``"optimal_inaccurate"``).
    After :meth:`solve`, :attr:`duals` and :attr:`statuses` hold them per problem.
    """

    def __init__(self, solver, opts):
        self.solver, self.opts = solver, opts
        self.solves = 0
        self.status = "optimal"          # the worst status of any stacked solve so far
        self.duals, self.statuses = [], []
        self.chunk_duals, self.chunk_status = None, "optimal"

    def solve(self, problems, boxes=None):
        """``problems``: list of (G, h) with t the last variable.  Returns list of z.

        ``boxes``: optional list of ``(lo, hi)`` arrays bounding every feasible ``z_k``;
        with them and the duals, :attr:`bounds` holds each LP's dual upper bound
        (:func:`dual_bounds`), else ``nan``.
        """
        out, self.duals, self.statuses, self.bounds = [], [], [], []
        start = 0
        while start < len(problems):
            rows, stop = 0, start
            while stop < len(problems) and (rows == 0 or rows + len(problems[stop][1]) <= _CHUNK_ROWS):
                rows += len(problems[stop][1])
                stop += 1
            self.chunk_duals, self.chunk_status = None, "optimal"
            zs = self._solve_chunk(problems[start:stop])
            out.extend(zs)
            if boxes is not None and self.chunk_duals is not None:
                self.bounds.extend(dual_bounds(problems[start:stop], self.chunk_duals,
                                               boxes[start:stop]).tolist())
            else:
                self.bounds.extend([np.nan] * len(zs))
            self.duals.extend(self.chunk_duals if self.chunk_duals is not None
                              else [None] * len(zs))
            self.statuses.extend([self.chunk_status] * len(zs))
            if self.chunk_status != "optimal":
                self.status = self.chunk_status
            start = stop
        return out

    def _solve_chunk(self, probs):  # pragma: no cover - abstract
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

    def _solve_chunk(self, probs):
        import cvxpy as cp  # imported here: cvxpy's first import costs ~1 s

        Gs, h, off = assemble(probs)
        z = cp.Variable(int(off[-1]))
        tidx = off[1:] - 1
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
        zv = z.value
        y = con.dual_value
        if y is not None:
            y = np.asarray(y, float).ravel()
            roff = _row_offsets(probs)
            self.chunk_duals = [y[roff[k]:roff[k + 1]] for k in range(len(probs))]
        return [zv[off[k]:off[k + 1]] for k in range(len(probs))]


class LinprogStack(Stack):
    """The same stacked LPs solved by :func:`scipy.optimize.linprog` (HiGHS), without cvxpy.

    Chosen with ``solver="LINPROG"``; ``**solver_opts`` go to linprog's
    ``options`` (e.g. ``presolve=False``, ``dual_feasibility_tolerance=1e-10``).
    """

    def _solve_chunk(self, probs):
        from scipy.optimize import linprog  # imported here: only this back-end needs it

        Gs, h, off = assemble(probs)
        c = np.zeros(int(off[-1]))
        c[off[1:] - 1] = -1.0
        opts = dict(self.opts)
        method = opts.pop("method", "highs")
        try:
            res = linprog(c, A_ub=Gs, b_ub=h, bounds=(None, None), method=method,
                          options=opts or None)
        except (ValueError, TypeError) as err:
            raise SolverError(f"LP solver LINPROG ({method}) rejected the problem or its options "
                              f"{sorted(opts)}: {err}") from err
        self.solves += 1
        if res.status != 0 or res.x is None:
            raise SolverError(f"LP solver LINPROG ({method}) returned status {res.status} "
                              f"({res.message}) on a feasible, bounded problem")
        marg = getattr(getattr(res, "ineqlin", None), "marginals", None)
        if marg is not None:
            y = -np.asarray(marg, float)          # minimising -sum t: duals of <= rows are <= 0
            roff = _row_offsets(probs)
            self.chunk_duals = [y[roff[k]:roff[k + 1]] for k in range(len(probs))]
        return [res.x[off[k]:off[k + 1]] for k in range(len(probs))]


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
        groups.setdefault(G.shape, []).append(k)
    for idx in groups.values():           # problems of one shape at once
        G = np.stack([probs[k][0] for k in idx])
        h = np.stack([probs[k][1] for k in idx])
        y = np.maximum(np.stack([np.asarray(duals[k], float) for k in idx]), 0.0)
        lo = np.stack([boxes[k][0] for k in idx])
        hi = np.stack([boxes[k][1] for k in idx])
        r = np.einsum("kmv,km->kv", G, y)
        r[:, -1] -= 1.0
        out[idx] = (np.einsum("km,km->k", h, y) - np.einsum("kv,kv->k", r, 0.5 * (lo + hi))
                    + np.einsum("kv,kv->k", np.abs(r), 0.5 * (hi - lo)))
    return out


class ClarabelStack(Stack):
    """The stacked LPs handed to Clarabel directly: the block-diagonal matrix is built
    once (:func:`assemble`) and passed as Clarabel's ``A``, no cvxpy canonicalisation.

    Chosen for ``solver="CLARABEL"``; ``**solver_opts`` are Clarabel settings
    (``tol_gap_abs``, ``max_iter``, …).  The same solver through cvxpy gives the same
    LPs; results are certified either way.
    """

    def _solve_chunk(self, probs):
        import clarabel  # imported here: only this back-end needs it

        Gs, h, off = assemble(probs)
        nvar = int(off[-1])
        q = np.zeros(nvar)
        q[off[1:] - 1] = -1.0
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
        try:
            sol = clarabel.DefaultSolver(sparse.csc_matrix((nvar, nvar)), q, Gs.tocsc(), h,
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
        x, y = np.asarray(sol.x), np.asarray(sol.z)
        roff = _row_offsets(probs)
        self.chunk_duals = [y[roff[k]:roff[k + 1]] for k in range(len(probs))]
        return [x[off[k]:off[k + 1]] for k in range(len(probs))]


def _row_offsets(probs):
    return np.r_[0, np.cumsum([len(hh) for _, hh in probs])]


def assemble(probs):
    """Block-diagonal stack of problems (G_k, h_k): one CSR matrix, the rhs, variable offsets."""
    nv = np.array([G.shape[1] for G, _ in probs])
    nr = np.array([len(hh) for _, hh in probs])
    off = np.r_[0, np.cumsum(nv)]
    roff = np.r_[0, np.cumsum(nr)]
    # one COO matrix for the block-diagonal stack (scipy.sparse.block_diag is slow
    # for many tiny blocks)
    vals = np.concatenate([G.ravel() for G, _ in probs])
    rows = np.concatenate([np.repeat(np.arange(roff[k], roff[k + 1]), nv[k])
                           for k in range(len(probs))])
    cols = np.concatenate([np.tile(np.arange(off[k], off[k + 1]), nr[k])
                           for k in range(len(probs))])
    nzm = vals != 0
    Gs = sparse.csr_matrix((vals[nzm], (rows[nzm], cols[nzm])), shape=(roff[-1], off[-1]))
    h = np.concatenate([hh for _, hh in probs])
    return Gs, h, off


register_backend(LINPROG, LinprogStack)
register_backend(DEFAULT_SOLVER, ClarabelStack)
