"""The result of an optimal switch, and its certification by the exact size formula."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..icr import icr_size

__all__ = ["SwitchResult", "infeasible", "certify"]

AXES = ("u", "w")


@dataclass
class SwitchResult:
    """The optimal switch of one switching edge along one axis.

    Parameters
    ----------
    a, b : int
        The two nodes (``a`` is left before the switch, ``b`` entered).
    axis : {"u", "w"}
        ``"u"``: the kept finger is the first coordinate (shared ``u = c``);
        ``"w"``: the kept finger is the second coordinate (shared ``w = c``).
    value : float
        The margin ``t*`` (half-side of both squares); ``nan`` if infeasible.
    kept : float
        The shared coordinate ``c`` in ``[0, L)``.
    center_a, center_b : tuple of float
        Square centres ``(u, w)`` in grasp-space order in nodes ``a``, ``b``.
    status : {"optimal", "optimal_inaccurate", "infeasible"}
        Solver status, as cvxpy reports it.
    stats : dict
        ``method``, ``solver``, ``num_lps``, ``seconds`` and method extras.

    Examples
    --------
    >>> r = SwitchResult(0, 1, "w", 0.5, 3.0, (1.0, 3.0), (7.0, 3.0))
    >>> r.squares()
    [[3.0, 1.0, 0.5], [3.0, 7.0, 0.5]]
    """

    a: int
    b: int
    axis: str
    value: float
    kept: float
    center_a: tuple
    center_b: tuple
    status: str = "optimal"
    stats: dict = field(default_factory=dict)

    def squares(self) -> list:
        """The two squares in the plan's kept-first format ``[[c, x_a, t], [c, x_b, t]]``."""
        other = 1 if self.axis == "u" else 0
        t = float(self.value)
        c = float(self.kept)
        return [[c, float(self.center_a[other]), t], [c, float(self.center_b[other]), t]]


def infeasible(a, b, axis, stats) -> SwitchResult:
    """The result for an edge and axis with no switch (``value`` and squares ``nan``)."""
    nan = math.nan
    return SwitchResult(int(a), int(b), axis or "u", nan, nan, (nan, nan), (nan, nan),
                        "infeasible", dict(stats))


def certify(sg, res):
    """Check both squares with the exact size formula; warn when the solver was inaccurate."""
    tol = sg.grasps.tolerance.certify_rel * sg.perimeter
    sizes = icr_size(sg, np.array([res.center_a[0], res.center_b[0]]),
                     np.array([res.center_a[1], res.center_b[1]]))
    nodes = sg.nodes_at(np.array([res.center_a[0], res.center_b[0]]),
                        np.array([res.center_a[1], res.center_b[1]]))
    cert = float(sizes.min()) if nodes[0] == res.a and nodes[1] == res.b else 0.0
    res.stats["certified"] = cert
    if res.status == "optimal_inaccurate":
        warnings.warn(f"LP solver {res.stats['solver']} reported an inaccurate solution for "
                      f"edge ({res.a}, {res.b}) axis {res.axis}; the squares were checked with "
                      f"the exact size formula", RuntimeWarning, stacklevel=3)
    if cert < res.value - tol:
        if res.status == "optimal":
            warnings.warn(f"LP solver {res.stats['solver']}: squares of edge ({res.a}, {res.b}) "
                          f"axis {res.axis} fail the exact size check ({cert:.6g} < "
                          f"{res.value:.6g}); margin reduced to the certified value",
                          RuntimeWarning, stacklevel=3)
        res.status = "optimal_inaccurate"
        res.value = cert
    return res
