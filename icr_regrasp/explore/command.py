"""``icr-regrasp explore``: build the first graph, bind the port, serve the page.

The options are defined by :func:`icr_regrasp.explore.add_parser`.
"""

from __future__ import annotations

import logging
import sys
import webbrowser

from . import DEFAULT_PORT
from .api import Explorer
from .server import LOCAL_HOSTS, bind, create_app, serve

__all__ = ["run"]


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
