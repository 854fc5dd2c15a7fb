"""``python -m cslbench.cli``."""

from . import main

raise SystemExit(main())
