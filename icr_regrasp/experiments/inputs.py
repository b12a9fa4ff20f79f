"""The shapes of a sweep: shape specs (built-in names and families, folders, files,
polygons) resolved into named vertex lists a worker can build from.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..core.errors import IcrRegraspError, InvalidInputError
from ..core.options import IMAGE_SUFFIXES
from ..core.tolerance import DEFAULT_TOLERANCE
from ..geometry.polygon import Polygon
from ..geometry.shapes import FAMILIES, builtin, family_members
from ..io.shapefiles import read_shape, shape_files

__all__ = ["resolve_shapes"]


def resolve_shapes(shapes, *, sizes=None, tolerance=DEFAULT_TOLERANCE, max_edges=None) -> list:
    """Expand shape specs into ``(name, vertices)`` jobs, in order.

    A spec is ``builtin:FAMILY`` (the family at each of ``sizes``, default
    :data:`~icr_regrasp.geometry.shapes.DEFAULT_SIZES`), ``builtin:NAME``, a folder
    (every shape file in it, see :func:`~icr_regrasp.io.shapefiles.load_folder`), a
    shape file, a :class:`~icr_regrasp.geometry.polygon.Polygon`, or a pair
    ``(name, vertices)`` (not validated here: a bad ring fails in its task).

    Returns a list of ``(name, vertices_or_None, error_or_None)``: a file in a
    folder that cannot be read gives its error instead of vertices, so the
    sweep reports it.

    Raises
    ------
    InvalidInputError
        For an unknown ``builtin:`` name, a path that does not exist, an
        unreadable single file, or two shapes with the same name.

    Examples
    --------
    >>> [name for name, _, _ in resolve_shapes(["builtin:star", "builtin:square"], sizes=[16, 32])]
    ['star-16', 'star-32', 'square']
    """
    if isinstance(shapes, (str, os.PathLike, Polygon)):
        shapes = [shapes]
    jobs = []
    for spec in shapes:
        if isinstance(spec, Polygon):
            jobs.append(_Job(spec.name, spec.vertices))
        elif isinstance(spec, (tuple, list)) and len(spec) == 2 and isinstance(spec[0], str):
            jobs.append(_Job(spec[0], np.asarray(spec[1], dtype=float).tolist()))
        elif isinstance(spec, (str, os.PathLike)):
            jobs += _path_jobs(os.fsdecode(spec), sizes, tolerance, max_edges)
        else:
            raise InvalidInputError(f"a sweep shape is a spec string, a Polygon or (name, vertices), "
                                    f"got {type(spec).__name__}")
    _check_names(jobs)
    return [(j.name, None if j.vertices is None else np.asarray(j.vertices).tolist(), j.error)
            for j in jobs]


def _path_jobs(s, sizes, tolerance, max_edges):
    """The jobs of a spec string: ``builtin:`` names and families, a folder, or a file."""
    if s.startswith("builtin:"):
        key = s[len("builtin:"):]
        names = (family_members(key, sizes, max_edges=max_edges) if key in FAMILIES
                 else [key])
        return [_Job(nm, builtin(nm, tolerance=tolerance, max_edges=max_edges).vertices)
                for nm in names]
    if Path(s).is_dir():
        files = shape_files(s)
        if not files:
            raise InvalidInputError(f"no shape files in folder {s!r}")
        jobs = []
        for f in files:
            try:
                jobs.append(_Job(f.stem, read_shape(f, name=f.stem, tolerance=tolerance).vertices))
            except IcrRegraspError as err:
                jobs.append(_Job(f.stem, error=f"{type(err).__name__}: {err}"))
        return jobs
    if s.lower().endswith(IMAGE_SUFFIXES):
        raise InvalidInputError(
            f"{s!r} is an image; a sweep reads outlines (JSON, CSV, WKT, SVG): trace it "
            "with ir.from_image(path) and pass the polygon (or save it as JSON)")
    if Path(s).exists():
        P = read_shape(s, tolerance=tolerance)
        return [_Job(P.name, P.vertices)]
    raise InvalidInputError(f"no such shape file or folder: {s!r} "
                            "(use builtin:NAME or builtin:FAMILY for built-in shapes)")


def _check_names(jobs):
    """Refuse two shapes with one name (rows are keyed by name)."""
    seen, dups = set(), set()
    for j in jobs:
        (dups if j.name in seen else seen).add(j.name)
    if dups:
        raise InvalidInputError(
            f"two shapes share the name(s) {sorted(dups)}; rows are keyed by name: give each shape "
            "once (e.g. leave out builtin:NAME when its family or a folder already has it, or "
            "rename one of the files)")


class _Job:
    """One shape of a sweep: a name and its vertices, or the error that loading it gave."""

    __slots__ = ("name", "vertices", "error")

    def __init__(self, name, vertices=None, error=None):
        self.name, self.vertices, self.error = str(name), vertices, error
