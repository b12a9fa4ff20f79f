"""The solver-comparison workbench: every formulation of the optimal switch.

Each :class:`Formulation` takes a switching graph and a list of switching
edges ``(a, b, axis)`` and returns ``{(a, b, axis): SwitchResult}`` with the
margin ``t*``, the two squares and solve statistics.  ``python -m
formulations.compare`` runs them all on the same edges (see README.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

__all__ = ["Formulation", "available", "LP_SOLVERS"]

# cvxpy solvers that accept LPs, in the order they are tried; only the installed
# ones are used.  OSQP (a QP solver that also takes LPs) runs only when asked for
# by name: on these LPs it stops at its iteration limit.
LP_SOLVERS = ("CLARABEL", "HIGHS", "ECOS", "SCS", "SCIPY", "GLOP", "GLPK", "CBC", "PDLP",
              "MOSEK", "GUROBI", "CPLEX", "XPRESS", "COPT", "OSQP")
_ON_REQUEST = {"OSQP"}
# first-order (ADMM / PDHG) solvers promise less than the interior-point and
# simplex ones: measured worst |t - t*| / L on the benchmark shapes is 9.3e-7 for
# SCS at its default eps (its results beyond 1e-9 L are reported optimal_inaccurate)
_FIRST_ORDER = {"SCS": 1e-5, "OSQP": 1e-5, "PDLP": 1e-5}


@dataclass(frozen=True)
class Formulation:
    """One way to compute optimal switches.

    Attributes
    ----------
    name : str
        ``"lp/CLARABEL"``, ``"linprog/HIGHS"``, ``"voronoi"``, ``"erosion"`` …
    family : str
        ``"lp"`` (block LPs through cvxpy), ``"linprog"`` (the same LPs through
        scipy, no cvxpy), ``"voronoi"`` (Section VIII-B search) or ``"erosion"``.
    solver : str or None
    tolerance_rel : float
        The accuracy the method promises, relative to the perimeter: exact
        methods 1e-9, the bisection its stopping width.
    """

    name: str
    family: str
    solver: str | None = None
    tolerance_rel: float = 1e-9

    def solve(self, sg, edges) -> dict:
        """Optimal switches of ``edges`` (triples ``(a, b, axis)``) on ``sg``."""
        import icr_regrasp as ir

        t0 = time.perf_counter()
        if self.family == "lp":
            out = ir.switch_margins(sg, method="lp", solver=self.solver, edges=edges)
        elif self.family == "linprog":
            out = ir.switch_margins(sg, method="lp", solver="LINPROG", edges=edges)
        elif self.family == "voronoi":
            out = ir.switch_margins(sg, method="voronoi", edges=edges)
        elif self.family == "erosion":
            from .erosion import erosion_switch

            out = {e: erosion_switch(sg, *e, rel=self.tolerance_rel) for e in edges}
        else:  # pragma: no cover - guarded by available()
            raise ValueError(f"unknown formulation family {self.family!r}")
        total = time.perf_counter() - t0
        for r in out.values():
            r.stats.setdefault("seconds", total / max(len(out), 1))
            r.stats["batch_total"] = total
        return out


def available(solvers=None, *, include=("lp", "linprog", "voronoi", "erosion")) -> list:
    """The formulations this installation can run (optionally only the given LP solvers)."""
    import cvxpy as cp

    installed = set(cp.installed_solvers())
    want = [s.upper() for s in solvers] if solvers else None
    out = []
    if "lp" in include:
        for s in LP_SOLVERS:
            if s in installed and (s in want if want is not None else s not in _ON_REQUEST):
                out.append(Formulation(f"lp/{s}", "lp", s, _FIRST_ORDER.get(s, 1e-9)))
    if "linprog" in include and (want is None or "LINPROG" in want or "HIGHS" in want):
        out.append(Formulation("linprog/HIGHS", "linprog", "LINPROG"))
    if "voronoi" in include:
        out.append(Formulation("voronoi", "voronoi"))
    if "erosion" in include:
        out.append(Formulation("erosion", "erosion", tolerance_rel=1e-7))
    return out
