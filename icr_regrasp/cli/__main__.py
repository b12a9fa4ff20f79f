"""``python -m icr_regrasp.cli``: the same as ``icr-regrasp``."""

import sys

from . import main

sys.exit(main())
