"""LP solver back-ends: many small LPs stacked into one solve, through cvxpy or scipy.

Every stacked LP is ``max t_k s.t. G_k z_k <= h_k``; a back-end takes a list of
``(G_k, h_k)`` and returns the solutions ``z_k``.  :func:`make_stack` picks the
back-end for a solver name, cvxpy-style: any installed cvxpy LP solver
(``"CLARABEL"`` by default), or ``"LINPROG"`` for :func:`scipy.optimize.linprog`
(HiGHS) without cvxpy.  Solver statuses map to cvxpy's names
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

__all__ = ["LINPROG", "DEFAULT_SOLVER", "Stack", "CvxpyStack", "LinprogStack", "make_stack",
           "register_backend", "assemble", "solver_defaults"]

LINPROG = "LINPROG"   # solver name: scipy.optimize.linprog (HiGHS) directly, no cvxpy
DEFAULT_SOLVER = "CLARABEL"
_CHUNK_ROWS = 60000     # rows per stacked solve (bounds the solver's memory)


def solver_defaults(solver, tolerance, perimeter) -> dict:
    """Default options of ``solver``: Clarabel's gap and feasibility tolerances from
    :attr:`Tolerance.solver_rel <icr_regrasp.tolerance.Tolerance.solver_rel>`.
    """
    if solver == "CLARABEL":
        r = tolerance.solver_rel
        return {"tol_gap_abs": r * perimeter, "tol_gap_rel": r, "tol_feas": r}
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

    Subclasses implement :meth:`_solve_chunk`.
    """

    def __init__(self, solver, opts):
        self.solver, self.opts = solver, opts
        self.solves = 0
        self.status = "optimal"

    def solve(self, problems):
        """``problems``: list of (G, h) with t the last variable.  Returns list of z."""
        out = []
        start = 0
        while start < len(problems):
            rows, stop = 0, start
            while stop < len(problems) and (rows == 0 or rows + len(problems[stop][1]) <= _CHUNK_ROWS):
                rows += len(problems[stop][1])
                stop += 1
            out.extend(self._solve_chunk(problems[start:stop]))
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
        prob = cp.Problem(cp.Maximize(cp.sum(z[tidx])), [Gs @ z <= h])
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
            self.status = "optimal_inaccurate"
        elif st != cp.OPTIMAL or z.value is None:
            # every stacked LP is feasible and bounded by construction
            raise SolverError(f"LP solver {self.solver} returned status {st!r} on a feasible, "
                              f"bounded problem")
        zv = z.value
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
        return [res.x[off[k]:off[k + 1]] for k in range(len(probs))]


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
