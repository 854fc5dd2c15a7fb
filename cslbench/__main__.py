"""``python -m cslbench`` is the ``cslbench`` command (e.g. under ``python -m cProfile -m cslbench``)."""

import sys

from .cli import main

sys.exit(main())
