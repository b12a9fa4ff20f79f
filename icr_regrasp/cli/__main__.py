"""``python -m icr_regrasp.cli``: the same as ``icr-regrasp``."""

from . import run

run()
