"""One documented tolerance object, relative to the object's size.

All geometric comparisons in icr_regrasp go through a :class:`Tolerance`.
Lengths in grasp space are arc lengths, so the natural scale is the
perimeter ``L`` of the polygon: a tolerance ``rel`` means an absolute
length ``rel * L``.  Nothing else in the package uses a literal epsilon.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Tolerance", "DEFAULT_TOLERANCE"]


@dataclass(frozen=True)
class Tolerance:
    """Tolerances, each relative to the perimeter ``L`` of the object.

    Parameters
    ----------
    rel : float, default 1e-9
        Length tolerance as a fraction of ``L``.  Two interval endpoints closer
        than ``rel * L`` are the same point; an overlap shorter than that has
        no positive length; a piece thinner than that is empty.
    fc_rel : float, default 1e-12
        Margin, as a fraction of ``L``, by which the force-closure
        inequalities must hold to count as *strict* in the direct test.
    geometry_rel : float, default 1e-10
        Tolerance for validating the polygon itself (coincident vertices,
        zero-length edges, touching edges), as a fraction of its diameter.
    angle_slack : float, default 1e-12
        Slack on the cosine of the 2α normal pre-filter (dimensionless): a
        pair of edges within it of the limit is still clipped, so rounding
        never drops a piece; the exact clipping decides.

    Examples
    --------
    >>> tol = Tolerance()
    >>> tol.length(812.4)
    8.124e-07
    """

    rel: float = 1e-9
    fc_rel: float = 1e-12
    geometry_rel: float = 1e-10
    angle_slack: float = 1e-12

    def length(self, perimeter: float) -> float:
        """Absolute length tolerance for an object of perimeter ``perimeter``."""
        return self.rel * perimeter

    def fc(self, perimeter: float) -> float:
        """Absolute margin for the strict force-closure inequalities."""
        return self.fc_rel * perimeter


DEFAULT_TOLERANCE = Tolerance()
