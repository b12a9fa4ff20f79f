"""``icr-regrasp explore``: an interactive page on a local web server.

The page shows the object, its grasp space, the switching graph and regrasp
plans side by side, with the library's exact answers behind every click; the
server also answers scripts through a small JSON API
(:mod:`icr_regrasp.explore.api`, served by :mod:`icr_regrasp.explore.server`).

This module holds the command line (:func:`add_parser`, :func:`run`).
"""

from __future__ import annotations

import argparse
import logging
import sys
import webbrowser

from .._cliargs import int_at_least, number
from .api import DEFAULT_HALF_ANGLE, DEFAULT_SHAPE, MAX_EDGES, MAX_UPLOAD_BYTES, Explorer
from .server import LOCAL_HOSTS, bind, create_app, serve

__all__ = ["add_parser", "run"]

DEFAULT_PORT = 8765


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
    """Register the ``explore`` sub-command on an argparse ``subparsers`` object."""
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
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    """Run ``icr-regrasp explore`` with parsed ``args``; returns the exit code."""
    explorer = Explorer(args.shape, args.half_angle, hand=args.hand, max_edges=args.max_edges,
                        max_upload_bytes=args.max_upload)
    explorer.graph({"half_angle_deg": args.half_angle})      # fail now on a bad shape or angle
    local = args.host in LOCAL_HOSTS
    if not local:
        print(f"icr-regrasp: warning: listening on {args.host}: anyone who can reach this "
              "machine can use the page and its API (there is no authentication)",
              file=sys.stderr)
    port = DEFAULT_PORT if args.port is None else args.port
    try:
        sock = bind(args.host, port)
    except OSError as err:
        if args.port is not None:
            raise OSError(f"cannot listen on {args.host}:{port}: {err.strerror or err}") from None
        sock = bind(args.host, 0)
    host = args.host if ":" not in args.host else f"[{args.host}]"
    url = f"http://{'127.0.0.1' if args.host in ('0.0.0.0', '::') else host}:{sock.getsockname()[1]}/"
    allowed = (["127.0.0.1", "localhost", "[::1]", "::1"] if local else None)
    app = create_app(explorer, allowed_hosts=allowed)
    logging.basicConfig(level=logging.INFO, format="icr-regrasp explore: %(message)s")
    with_hand = f" with the hand {args.hand}" if args.hand else ""
    print(f"icr-regrasp explore: serving {args.shape} at {args.half_angle:g} deg{with_hand} on "
          f"{url}  (Ctrl-C stops)", flush=True)

    def opened():
        if not args.no_browser:
            webbrowser.open(url)

    serve(app, sock, log_level="warning", on_started=opened)
    return 0
