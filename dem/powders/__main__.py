"""``python -m dem.powders``: see :mod:`dem.powders.cli`."""

import sys

from .cli import main

sys.exit(main())
