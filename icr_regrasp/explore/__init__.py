"""``icr-regrasp explore``: an interactive page on a local web server.

The page shows the object, its grasp space, the switching graph and regrasp
plans side by side, with the library's exact answers behind every click; the
server also answers scripts through a small JSON API
(:mod:`icr_regrasp.explore.api`, served by :mod:`icr_regrasp.explore.server`).

This module holds the command's options (:func:`add_parser`, light: it imports
neither the library's computing modules nor the server); the command itself is
:func:`icr_regrasp.explore.command.run`.
"""

from __future__ import annotations

import argparse

from ..core.cliargs import int_at_least, number

__all__ = ["add_parser", "DEFAULT_SHAPE", "DEFAULT_HALF_ANGLE", "DEFAULT_PORT", "MAX_EDGES",
           "MAX_UPLOAD_BYTES"]

DEFAULT_SHAPE = "builtin:star-128"
DEFAULT_HALF_ANGLE = 20.0
DEFAULT_PORT = 8765
MAX_EDGES = 1000             # polygons larger than this are refused (``--max-edges``)
MAX_UPLOAD_BYTES = 1 << 20   # shape uploads and request bodies (``--max-upload``)


def _port(text):
    if text == "auto":
        return 0
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"a port is 0-65535, got {value}")
    return value


def add_parser(subparsers):
    """Register the ``explore`` sub-command's options on an argparse ``subparsers`` object.

    Returns the sub-parser; the caller sets the function that runs it
    (:func:`icr_regrasp.explore.command.run`).
    """
    p = subparsers.add_parser(
        "explore", help="an interactive page: grasp space, switching graph, plans (local server)",
        description="Start a local web server with an interactive page on the grasp set, the "
                    "switching graph and regrasp plans of a shape, and open it in the browser.")
    p.add_argument("shape", nargs="?", default=DEFAULT_SHAPE,
                   help=f"shape file (JSON, CSV, WKT, SVG) or builtin:NAME (default {DEFAULT_SHAPE})")
    p.add_argument("--half-angle", type=number, default=DEFAULT_HALF_ANGLE, metavar="DEG",
                   help=f"friction-cone half-angle in degrees (default {DEFAULT_HALF_ANGLE:g})")
    p.add_argument("--hand", metavar="HAND.json",
                   help="open the page with this hand (icr-regrasp-hand/1): reachable arcs, "
                        "finger links, plans for its fingers")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=_port, default=None, metavar="N",
                   help=f"port (default {DEFAULT_PORT}, or a free one if it is taken; "
                        "0 or 'auto': a free port)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    p.add_argument("--max-edges", type=int_at_least(3), default=MAX_EDGES, metavar="N",
                   help=f"refuse shapes with more than N edges (default {MAX_EDGES})")
    p.add_argument("--max-upload", type=int_at_least(3), default=MAX_UPLOAD_BYTES, metavar="BYTES",
                   help=f"refuse uploads larger than this (default {MAX_UPLOAD_BYTES})")
    return p
