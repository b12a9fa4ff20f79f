"""The optimal finger switch of a switching edge, as exact LPs over convex pieces.

For a switching edge (a, b) of the switching graph with a u-overlap, the
optimal switch maximises the margin ``t`` over grasps ``v_a`` in node ``a``
and ``v_b`` in node ``b`` sharing their first coordinate ``c`` such that both
axis-aligned squares of half-side ``t`` centred at ``v_a`` and ``v_b`` lie in
the grasp set (likewise for a w-overlap with the second coordinate shared).
See ``docs/formulations.md`` for the formulation and its proof of exactness.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["SwitchResult", "optimal_switch", "switch_margins"]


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
