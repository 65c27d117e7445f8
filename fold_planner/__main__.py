"""``python -m fold_planner``: see :mod:`fold_planner.cli`."""

import sys

from fold_planner.cli import main

sys.exit(main())
