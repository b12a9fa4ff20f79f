"""Cooperative cancellation: long work that stops when whoever asked for it has gone.

Work started on behalf of a caller that may leave (the explorer's server
answers a browser that may close the page) runs inside :func:`cancellable`
with a :class:`threading.Event`; the long loops of the library call
:func:`checkpoint` between their blocks (building the pieces, the hand's
reach, the margins' chunks, the robust search), which raises
:class:`~icr_regrasp.core.errors.Cancelled` once the event is set.  Outside
:func:`cancellable` a checkpoint costs one context-variable lookup and never
raises.  The token is a :mod:`contextvars` variable, so it belongs to the
thread (or task) that runs the work and is not seen by other requests.
"""

from __future__ import annotations

import contextvars
import threading
from contextlib import contextmanager

from .errors import Cancelled

__all__ = ["cancellable", "checkpoint", "cancel_requested"]

_TOKEN: contextvars.ContextVar = contextvars.ContextVar("icr_regrasp_cancel", default=None)


@contextmanager
def cancellable(event: threading.Event):
    """Run the body so that :func:`checkpoint` raises once ``event`` is set.

    Examples
    --------
    >>> ev = threading.Event()
    >>> with cancellable(ev):
    ...     checkpoint()            # not set: goes on
    ...     ev.set()
    ...     try:
    ...         checkpoint()
    ...     except Cancelled as err:
    ...         print(err)
    the work was cancelled: its caller has gone
    >>> checkpoint()                # outside: never raises
    """
    tok = _TOKEN.set(event)
    try:
        yield event
    finally:
        _TOKEN.reset(tok)


def cancel_requested() -> bool:
    """Whether the work running here has been asked to stop."""
    ev = _TOKEN.get()
    return ev is not None and ev.is_set()


def checkpoint() -> None:
    """Raise :class:`~icr_regrasp.core.errors.Cancelled` when the work running here has been
    asked to stop (see the module documentation); else do nothing.
    """
    ev = _TOKEN.get()
    if ev is not None and ev.is_set():
        raise Cancelled("the work was cancelled: its caller has gone")
