"""What the commands share: the shape and the hand of the options, plan files, pictures."""

from __future__ import annotations

import importlib.util
import os
import re

from ..core.errors import InvalidInputError, PlanFormatError
from ..core.formats import read_text_file
from ..core.options import DEFAULT_SOLVER, IMAGE_SUFFIXES, MAX_EDGES
from ..hand.model import Hand
from ..io.shapefiles import load_shape

__all__ = ["unique", "hand_of", "load_spec", "load", "no_hand", "margin_kwargs",
           "read_plan_text", "need_matplotlib", "check_figure_path", "FIGURE_TYPES", "save_figure",
           "safe_name"]


def unique(values):
    """``values`` without repeats, in order (``--half-angles 10 10`` is one angle)."""
    return list(dict.fromkeys(values))


def hand_of(args, poly):
    path = getattr(args, "hand", None)
    return None if path is None else Hand.from_file(path, poly)


def load_spec(spec, **kw):
    """:func:`load_shape` with a clear word for images (outlines come from ``ir.from_image``)."""
    if str(spec).lower().endswith(IMAGE_SUFFIXES):
        raise InvalidInputError(
            f"{spec!r} is an image; the command line reads outlines (JSON, CSV, WKT, SVG). "
            "Trace it in Python with ir.from_image(path) and save the polygon as JSON, e.g. "
            "json.dump(ir.from_image(path).to_dict(), open('shape.json', 'w'))")
    return load_shape(spec, **kw)


def load(args):
    return load_spec(args.shape, max_edges=getattr(args, "max_edges", MAX_EDGES))


def no_hand(args, what):
    if getattr(args, "hand", None) is not None:
        raise InvalidInputError(f"{what} is not available with --hand yet")


def margin_kwargs(args):
    return {"method": args.method, "solver": args.solver or DEFAULT_SOLVER, "cache": args.cache,
            "jobs": args.jobs, "progress": not args.no_progress}


def read_plan_text(path):
    """The text of a plan file (size-limited like every input file)."""
    return read_text_file(path, "plan file", error=PlanFormatError)


def need_matplotlib():
    if importlib.util.find_spec("matplotlib") is None:
        raise InvalidInputError("pictures need matplotlib: pip install 'icr_regrasp[plot]'")


def check_figure_path(path):
    """Refuse a picture path that is a folder or has an unknown suffix (before any work)."""
    if os.path.isdir(path) or path.endswith(("/", os.sep)):
        raise InvalidInputError(f"--plot needs a file name (e.g. picture.png), {path!r} is a folder")
    suffix = os.path.splitext(path)[1].lower().lstrip(".")
    if suffix and suffix not in FIGURE_TYPES:
        raise InvalidInputError(f"cannot draw a picture as {path!r}: the suffix .{suffix} is not "
                                f"one of {', '.join('.' + t for t in FIGURE_TYPES)}")


FIGURE_TYPES = ("png", "svg", "pdf", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp", "svgz",
                 "pgf", "raw", "rgba")


def save_figure(fig, path, *, say=True):
    """Save a figure (PNG, SVG, PDF … by suffix; ``.png`` added when there is none)."""
    check_figure_path(path)
    if not os.path.splitext(path)[1]:
        path = path + ".png"
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fig.savefig(path, dpi=110)
    if say:
        print(f"wrote {path}")
    return path


def safe_name(name) -> str:
    """A file-name stem made from a shape name: letters, digits, ``._-`` only, never a path."""
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", str(name)).strip("._")[:80]
    return stem or "shape"
