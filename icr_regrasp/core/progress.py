"""Progress bars on stderr (tqdm), shown only where a person can see them."""

from __future__ import annotations

import sys

__all__ = ["progress_bar"]


def progress_bar(total, desc, *, unit="edge"):
    """A tqdm bar of ``total`` steps on stderr, or ``None`` when there is nothing to show
    (``total`` is 0, or stderr is not a terminal).

    Examples
    --------
    >>> progress_bar(0, "nothing") is None
    True
    """
    if total == 0 or not sys.stderr.isatty():
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False)
