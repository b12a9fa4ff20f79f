"""The declared cache keys of switching graphs: each layer declares the keys it owns.

Everything derived from a switching graph after it is built (node boundaries,
Voronoi diagrams, clearance networks, the planner's route data, switch margins)
is memoised on the graph, under a key declared here by the module that owns
the data — at import, with what the key holds — so that ``sg.cache(key)`` with an
undeclared key is an error, and so that a layer never lists another layer's keys.
"""

from __future__ import annotations

from .errors import InternalError

__all__ = ["CACHE_KEYS", "declare_cache"]

#: every declared key -> what it holds (filled at import by the owning modules)
CACHE_KEYS: dict = {}


def declare_cache(key: str, what: str) -> str:
    """Declare the cache key ``key`` of every switching graph; returns ``key``.

    Examples
    --------
    >>> declare_cache("example", "doctest: an example key")
    'example'
    >>> declare_cache("example", "something else")
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InternalError: cache key 'example' declared twice: ...
    >>> del CACHE_KEYS["example"]
    """
    old = CACHE_KEYS.get(key)
    if old is not None and old != what:
        raise InternalError(f"cache key {key!r} declared twice: {old!r} and {what!r}")
    CACHE_KEYS[key] = what
    return key
