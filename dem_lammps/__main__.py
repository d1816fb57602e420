"""``python -m dem_lammps``: see :mod:`dem_lammps.cli`."""

import sys

from .cli import main

sys.exit(main())
