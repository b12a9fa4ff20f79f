"""A sweep's results file: reading its rows back, the writer that appends them, the lock on it.

:func:`read_results` reads the complete rows of a sweep's CSV (either kind:
the graph sweep's :data:`~icr_regrasp.experiments.tasks.ROW_FIELDS` or the
hand-reach experiment's
:data:`~icr_regrasp.experiments.hand_reach.HAND_ROW_FIELDS`);
:class:`RowWriter` appends rows as they finish, flushed to disk;
:class:`OutputLock` keeps a second sweep from writing the same file;
:func:`result_key` and :func:`row_key` name a row by its (shape, angle[, hand]).
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import time
from pathlib import Path

import numpy as np

from ..core.errors import OutputLockedError, ShapeFileError
from ..core.formats import read_text_file
from .hand_reach import HAND_ROW_FIELDS
from .tasks import ROW_FIELDS

__all__ = ["read_results", "OutputLock", "RowWriter", "result_key", "row_key"]


def read_results(path, *, max_bytes=None, fields=None) -> list[dict]:
    """The complete rows of a sweep CSV, typed (ints, floats, ``None`` for empty).

    A row whose ``status`` is neither ``"ok"`` nor ``"failed"`` (cut short by
    a kill), or whose shape, half-angle or (for ``ok`` rows) counts do not
    parse, is left out (so a resumed sweep runs it again).  A CSV of the
    hand-reach experiment (a ``hand`` column) gives rows of
    :data:`~icr_regrasp.experiments.hand_reach.HAND_ROW_FIELDS`; ``fields``
    (:data:`~icr_regrasp.experiments.tasks.ROW_FIELDS` or
    :data:`~icr_regrasp.experiments.hand_reach.HAND_ROW_FIELDS`) insists on
    one kind.

    Raises
    ------
    ShapeFileError
        If the file is not a sweep's CSV (its header lacks the sweep columns),
        is of the other kind than ``fields``, is binary, or is malformed CSV.
    TooLargeError
        If the file is larger than the input size limit (64 MiB by default).
    """
    text = read_text_file(path, "sweep results file", max_bytes=max_bytes)
    label = str(path)
    if not text.strip():   # an empty file holds no rows
        return []
    if "\x00" in text:
        raise ShapeFileError(f"{label!r} is not a sweep's CSV (it holds binary data)")
    reader = csv.DictReader(io.StringIO(text, newline=""))
    try:
        header = reader.fieldnames or []
        missing = [f for f in _REQUIRED if f not in header]
        if missing:
            raise ShapeFileError(
                f"{label!r} is not a sweep's CSV: its first line lacks the column(s) "
                f"{', '.join(missing)} (refusing to overwrite it; choose another --out)")
        is_hand = "hand" in header
        if fields is not None and is_hand != (list(fields) == HAND_ROW_FIELDS):
            kind = "the hand-reach experiment's (hands)" if is_hand else "a graph sweep's (no hands)"
            raise ShapeFileError(
                f"{label!r} holds {kind} rows, not the rows of this sweep (refusing to overwrite "
                "it; choose another --out)")
        fields = HAND_ROW_FIELDS if is_hand else ROW_FIELDS
        rows = []
        old = csv.field_size_limit()
        csv.field_size_limit(max(old, len(text) + 1))
        try:
            raws = list(reader)
        finally:
            csv.field_size_limit(old)
    except csv.Error as err:
        raise ShapeFileError(f"{label!r} is not a readable sweep CSV: {err}") from err
    ok_numbers = _HAND_OK_NUMBERS if is_hand else _OK_NUMBERS
    for raw in raws:
        if raw.get("status") not in _STATUSES:
            continue
        row = dict.fromkeys(fields)
        for k, v in raw.items():
            if k is None or k not in row or not isinstance(v, str):
                continue
            row[k] = _typed(k, v)
        if not row["shape"] or row["half_angle_deg"] is None or not np.isfinite(row["half_angle_deg"]):
            continue
        if is_hand and not row["hand"]:
            continue
        if row["status"] == "ok" and any(row[k] is None for k in ok_numbers):
            continue
        rows.append(row)
    return rows


class OutputLock:
    """An exclusive lock on the results file ``path`` (the file ``path.lock``, flock'ed).

    The operating system releases it when the process ends, however it ends.
    The lock file is removed on release; a writer that locked a lock file
    removed meanwhile tries again, so two writers never both hold the lock.
    """

    def __init__(self, path):
        self.path = Path(str(path) + ".lock")
        self.fd = None
        try:
            import fcntl
        except ImportError:  # no flock (Windows): no lock
            return
        for _ in range(100):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            if not _flock(fcntl, fd, self.path):
                os.close(fd)
                raise OutputLockedError(
                    f"another sweep is writing {str(path)!r} (it holds {str(self.path)!r}); "
                    "wait for it to finish or choose another --out") from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                self.fd = fd
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()}\n".encode())
                return
            os.close(fd)  # the file was removed by the writer that just finished: again
        raise OutputLockedError(f"cannot lock {str(self.path)!r}")

    def release(self):
        """Remove the lock file and unlock (again: nothing)."""
        if self.fd is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.path)
            os.close(self.fd)
            self.fd = None


#: how long a lock whose owner has ended may stay held by its last workers (they end with it)
_STALE_WAIT = 10.0


def _flock(fcntl, fd, path) -> bool:
    """Lock ``fd``; a lock whose owner (the pid in the lock file) has ended is waited for a
    little (its pool workers end with it, then the operating system frees the lock).
    """
    deadline = None
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except OSError:
            if deadline is None:
                if _owner_alive(path):
                    return False
                deadline = time.monotonic() + _STALE_WAIT
            if time.monotonic() > deadline:
                return False
            time.sleep(0.05)


def _owner_alive(path) -> bool:
    """Whether the process named in the lock file still runs (True when it cannot be told)."""
    try:
        pid = int(Path(path).read_text(encoding="utf-8").split()[0])
    except (OSError, ValueError, IndexError):
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class RowWriter:
    """Appends rows to the CSV ``path``, flushed to disk after each row.

    The file is replaced at once (atomically) by the header of ``fields``
    (default :data:`~icr_regrasp.experiments.tasks.ROW_FIELDS`) and the rows
    ``keep``; every :meth:`write` appends one row.
    """

    def __init__(self, path, *, keep=(), fields=None):
        self.path = Path(path)
        self.fields = fields = list(ROW_FIELDS if fields is None else fields)
        tmp = self.path.with_name(self.path.name + ".tmp")
        try:
            with open(tmp, "w", newline="", encoding="utf-8") as fh:  # header + kept rows, atomically
                w = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
                w.writeheader()
                for r in keep:
                    w.writerow(_csv_row(r, fields))
            os.replace(tmp, self.path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        # the file stays open for the writer's lifetime (write appends, close closes it)
        self.fh = open(self.path, "a", newline="", encoding="utf-8")  # noqa: SIM115
        self.w = csv.DictWriter(self.fh, fieldnames=fields, extrasaction="ignore")

    def write(self, row):
        """Append ``row`` (floats written exactly, by ``repr``) and flush it to disk."""
        self.w.writerow(_csv_row(row, self.fields))
        self.fh.flush()
        os.fsync(self.fh.fileno())

    def close(self):
        """Close the file."""
        self.fh.close()


def result_key(name, angle, hand=None):
    """The key of a row: ``(shape, angle)`` (the angle to 9 decimals), ``+ (hand,)`` with a hand.

    Examples
    --------
    >>> result_key("square", 10), result_key("square", 10.0000000001, "free")
    (('square', 10.0), ('square', 10.0, 'free'))
    """
    key = (str(name), round(float(angle), 9))
    return key if hand is None else key + (str(hand),)


def row_key(row):
    """The :func:`result_key` of a row (of either kind).

    Examples
    --------
    >>> row_key({"shape": "square", "half_angle_deg": 10.0, "hand": "free"})
    ('square', 10.0, 'free')
    """
    return result_key(row["shape"], row["half_angle_deg"], row.get("hand") if "hand" in row else None)


_INT = {"n", "num_nodes", "num_edges", "num_components", "num_switches", "margin_infeasible",
        "queries", "seed", "admissible", "solvable", "switches_max", "robust_count"}
_FLOAT = {"perimeter", "half_angle_deg", "time_nodes", "time_edges", "margin_min",
          "margin_median", "margin_max", "time_margins", "link", "separation", "gap",
          "reach_mean", "switches_median", "switches_mean", "extra_median", "extra_mean",
          "robust_min", "robust_median",
          "robust_max", "time_graph", "time_fewest", "time_robust"}
_STATUSES = ("ok", "failed")

_REQUIRED = ("shape", "half_angle_deg", "status")
_OK_NUMBERS = ("n", "num_nodes", "num_edges", "num_components")
_HAND_OK_NUMBERS = ("n", "num_nodes", "num_edges", "queries", "admissible", "solvable")


def _typed(key, text):
    if text is None:
        return None
    if key in _INT or key in _FLOAT:
        if text == "":
            return None
        try:
            return int(text) if key in _INT else float(text)
        except ValueError:
            return None
    return text


def _csv_row(row, fields=ROW_FIELDS):
    return {k: ("" if row.get(k) is None else (repr(row[k]) if isinstance(row[k], float) else row[k]))
            for k in fields}
