"""The explore web server: a Starlette app over :class:`~icr_regrasp.explore.api.Explorer`.

Routes: ``GET /`` (the page), ``GET /static/...`` (its scripts and styles, all
shipped in the package), ``GET /api/info`` and ``POST /api/graph``,
``/api/grasp``, ``/api/plan``, ``/api/check``, ``/api/poses``, ``/api/example``
(JSON in, JSON out).  A refused request answers ``{"error": {"type": ..., "message": ...}}``
with a 4xx status (5xx for a bug) and writes one log line; no traceback ever
reaches the client.  The work runs in Starlette's thread pool.

Requests from other web pages are refused: a request whose ``Origin`` header is not
the server's own answers 403, and a POST must say ``Content-Type: application/json``
(else 415; a page of another site can send other types without asking first).  A
body that does not arrive within :data:`BODY_TIMEOUT` seconds answers 408, and a
client that goes away is logged as a disconnect, not as an error.  Work whose
client disconnects is abandoned: the request runs under
:func:`~icr_regrasp.core.cancel.cancellable`, and the library's long loops stop
at their next checkpoint.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import math
import socket
import threading
from pathlib import Path

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import ClientDisconnect
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

import icr_regrasp as ir

from ..core.cancel import cancellable
from .api import ExploreError, Explorer

__all__ = ["LOCAL_HOSTS", "STATIC", "ServerThread", "create_app", "free_port", "serve"]

STATIC = Path(__file__).resolve().parent / "static"
LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")
log = logging.getLogger("icr_regrasp.explore")

#: seconds a request's body may take to arrive
BODY_TIMEOUT = 10.0
#: seconds a connection may take to send its request line and headers (then it is closed)
HEADER_TIMEOUT = 10.0
#: the most connections served at once (more are answered 503 at once)
MAX_CONNECTIONS = 64

_STATUS = [(ir.TooLargeError, 413), (ir.NotForceClosure, 422), (ir.NoRegraspSequence, 409),
           (ir.IcrRegraspError, 422)]


def _finite(x):
    """``x`` with every NaN or infinite float replaced by ``None`` (JSON has neither)."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x


class _JSON(JSONResponse):
    def render(self, content) -> bytes:
        try:
            return json.dumps(content, allow_nan=False, separators=(",", ":")).encode("utf-8")
        except ValueError:      # a non-finite float somewhere: send null there
            return json.dumps(_finite(content), separators=(",", ":")).encode("utf-8")


def _one_line(text) -> str:
    return " ".join(str(text).split())[:2000]


def _error(request, status, kind, message) -> JSONResponse:
    message = _one_line(message)
    line = f"{request.method} {request.url.path} -> {status} {kind}: {message}"
    (log.error if status >= 500 else log.warning)(line)
    return _JSON({"error": {"type": kind, "message": message}}, status_code=status)


def _same_origin(request):
    """Refuse (403) a request sent by another origin, (415) a POST not of JSON."""
    origin = request.headers.get("origin")
    own = f"{request.url.scheme}://{request.headers.get('host', '')}"
    if origin is not None and origin != own:
        raise ExploreError(f"requests from {_one_line(origin)[:100]} are refused: only the "
                           f"page served at {own} may call this server", status=403,
                           kind="CrossOrigin")
    kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if request.method == "POST" and kind != "application/json":
        raise ExploreError(f"a POST must have Content-Type: application/json, got "
                           f"{kind[:60] or 'none'!r}", status=415, kind="UnsupportedMediaType")


async def _body(request, limit):
    """The decoded JSON object of a request, refusing bodies over ``limit`` bytes or
    slower than :data:`BODY_TIMEOUT`.
    """
    try:
        return await asyncio.wait_for(_read_body(request, limit), BODY_TIMEOUT)
    except asyncio.TimeoutError:
        raise ExploreError(f"the request body did not arrive within {BODY_TIMEOUT:g} s",
                           status=408, kind="Timeout") from None


async def _read_body(request, limit):
    size = request.headers.get("content-length")
    if size is not None and size.isdigit() and int(size) > limit:
        raise ExploreError(f"the request is {int(size)} bytes, more than the limit of {limit}",
                           status=413, kind="TooLarge")
    chunks, total = [], 0
    async for chunk in request.stream():
        total += len(chunk)
        if total > limit:
            raise ExploreError(f"the request is more than the limit of {limit} bytes",
                               status=413, kind="TooLarge")
        chunks.append(chunk)
    raw = b"".join(chunks)
    try:
        data = json.loads(raw.decode("utf-8")) if raw.strip() else {}
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ExploreError(f"the request body is not valid JSON: {err}", kind="BadJSON") from None
    except RecursionError:
        raise ExploreError("the request body is not valid JSON: nested too deeply",
                           kind="BadJSON") from None
    if not isinstance(data, dict):
        raise ExploreError("the request body must be a JSON object", kind="BadJSON")
    return data


async def _disconnected(request) -> None:
    """Return when the client has gone (the body is read: the next message is the disconnect)."""
    while (await request.receive())["type"] != "http.disconnect":
        pass


async def _watched(request, method, body):
    """``method(body)`` in the thread pool, abandoned at its next checkpoint
    (:mod:`icr_regrasp.core.cancel`) when the client disconnects first.
    """
    event = threading.Event()

    def work():
        with cancellable(event):
            return method(body)
    job = asyncio.ensure_future(run_in_threadpool(work))
    gone = asyncio.ensure_future(_disconnected(request))
    done, _ = await asyncio.wait({job, gone}, return_when=asyncio.FIRST_COMPLETED)
    if job in done:
        gone.cancel()
        return job.result()
    event.set()
    log.info("%s %s: the client disconnected; its work is abandoned", request.method,
             request.url.path)
    with contextlib.suppress(Exception):   # Cancelled, or whatever it ended with: nobody waits
        await job
    raise ClientDisconnect


def create_app(explorer: Explorer | None = None, *, allowed_hosts=None) -> Starlette:
    """The ASGI app.

    Parameters
    ----------
    explorer : Explorer, optional
        The state (default: a new :class:`Explorer` with its defaults).
    allowed_hosts : list of str, optional
        Accepted ``Host`` headers (default: any).  The command line passes the
        local names when it binds to localhost, which keeps other web sites
        from reaching the API through DNS rebinding.
    """
    ex = explorer or Explorer()
    limit = ex.max_upload_bytes + 64 * 1024   # room for the JSON around an upload

    def endpoint(method):
        async def handle(request):
            try:
                _same_origin(request)
                body = await _body(request, limit)
                out = await _watched(request, method, body)
                return _JSON(out)
            except ClientDisconnect:
                log.info("%s %s: the client disconnected", request.method, request.url.path)
                return Response(status_code=499)
            except ExploreError as err:
                return _error(request, err.status, err.kind, err)
            except ir.IcrRegraspError as err:
                status = next(s for cls, s in _STATUS if isinstance(err, cls))
                return _error(request, status, type(err).__name__, err)
            except Exception as err:  # noqa: BLE001 - a bug: say so in one line, keep serving
                return _error(request, 500, "InternalError",
                              f"internal error ({type(err).__name__}: {err})")
        return handle

    async def info(request):
        return _JSON(ex.info())

    async def index(request):
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-cache"})

    async def not_found(request, exc):
        if request.url.path.startswith("/api/"):
            return _error(request, 404, "NotFound", f"no API route {request.url.path[:100]}")
        return Response("not found", status_code=404, media_type="text/plain")

    async def bad_method(request, exc):
        return _error(request, 405, "MethodNotAllowed",
                      f"{request.method} is not allowed on {request.url.path[:100]}")

    routes = [Route("/", index), Route("/api/info", info),
              *(Route(f"/api/{name}", endpoint(getattr(ex, name)), methods=["POST"])
                for name in ("graph", "grasp", "plan", "check", "poses", "example")),
              Mount("/static", app=StaticFiles(directory=STATIC), name="static")]
    middleware = ([Middleware(TrustedHostMiddleware, allowed_hosts=list(allowed_hosts))]
                  if allowed_hosts else [])
    app = Starlette(routes=routes, middleware=middleware,
                    exception_handlers={404: not_found, 405: bad_method})
    app.state.explorer = ex
    return app


def free_port(host="127.0.0.1") -> int:
    """A TCP port that is free on ``host`` right now."""
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def bind(host, port) -> socket.socket:
    """A listening socket on ``host:port`` (port 0: any free port)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    s = socket.socket(family, socket.SOCK_STREAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        s.bind((host, port))
    except OSError:
        s.close()
        raise
    s.listen(128)
    return s


def _config(app, host, log_level):
    import uvicorn

    return uvicorn.Config(app, host=host, log_level=log_level, access_log=False,
                          lifespan="off", timeout_graceful_shutdown=2, http=_header_timeout_h11(),
                          limit_concurrency=MAX_CONNECTIONS, timeout_keep_alive=5)


def _header_timeout_h11():
    """uvicorn's h11 protocol with a header timeout: a connection that has not sent a whole
    request head within :data:`HEADER_TIMEOUT` seconds is closed (uvicorn has no such
    setting; a slow client would otherwise hold its connection for as long as it likes).
    """
    from uvicorn.protocols.http.h11_impl import H11Protocol

    class HeaderTimeoutH11(H11Protocol):
        def connection_made(self, transport):
            super().connection_made(transport)
            self._head_timer = self.loop.call_later(HEADER_TIMEOUT, self._head_timeout)

        def _head_timeout(self):
            if self.cycle is None and not self.transport.is_closing():
                self.transport.close()          # no request head in time

        def connection_lost(self, exc):
            self._head_timer.cancel()
            super().connection_lost(exc)

    return HeaderTimeoutH11


def serve(app, sock, *, log_level="info", on_started=None) -> None:
    """Run ``app`` on the bound socket ``sock`` until interrupted (uvicorn)."""
    import uvicorn

    server = uvicorn.Server(_config(app, sock.getsockname()[0], log_level))
    if on_started is not None:
        def wait():
            while not server.started and not server.should_exit:
                threading.Event().wait(0.05)
            if server.started:
                on_started()
        threading.Thread(target=wait, daemon=True).start()
    server.run(sockets=[sock])


class ServerThread:
    """The app served by uvicorn in a background thread (for tests and scripts).

    Examples
    --------
    >>> with ServerThread(create_app()) as srv:          # doctest: +SKIP
    ...     print(srv.url)
    http://127.0.0.1:54321/
    """

    def __init__(self, app, host="127.0.0.1", port=0, log_level="warning"):
        import uvicorn

        self.sock = bind(host, port)
        self.host, self.port = host, self.sock.getsockname()[1]
        self.url = f"http://{host}:{self.port}/"
        self.server = uvicorn.Server(_config(app, host, log_level))
        self.server.install_signal_handlers = lambda: None   # not the main thread
        self.thread = threading.Thread(target=self.server.run, kwargs={"sockets": [self.sock]},
                                       daemon=True)

    def __enter__(self):
        self.thread.start()
        for _ in range(200):
            if self.server.started:
                break
            threading.Event().wait(0.025)
        else:
            raise RuntimeError("the explore server did not start")
        return self

    def __exit__(self, *exc):
        self.server.should_exit = True
        self.thread.join(timeout=10)
        self.sock.close()
