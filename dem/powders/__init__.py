"""The paper's three powders (Girnth et al. 2024, Tables 1-5) as checked records.

The data are the CSVs in the repository's ``datasets/powders/`` folder, written by
``datasets/make_tables.py`` from its transcription of the paper. Each column header carries its
unit in brackets (``E_real [Pa]``, ``median_N [um]``, ``[-]`` for dimensionless); the loader
parses the unit with pint, converts to SI and checks ranges, so a file with a wrong unit, a
missing column or an out-of-range value is refused with the file, the column and the expected
unit or range named.

Example::

    from dem.powders import powder
    p = powder("AlSi10Mg")
    p.material.youngs_modulus, p.psd.median, p.mu_s, p.c_res   # 75e9, 33.95e-6, 0.2, 0.54
    inter = p.interaction(mu_r=0.05, w_jkr=1e-3)                # particle-particle

``mu_r`` and ``w_jkr`` are the calibration parameters: the records give the ranges the paper
scanned (Table 5) and leave the values to the caller (:meth:`Powder.interaction`).

Locating the data: ``$PIDIM_DATASETS/powders`` when the environment variable ``PIDIM_DATASETS``
is set, otherwise ``<source tree>/datasets/powders`` (which holds for the editable install
``pip install -e .``). ``python -m dem.powders`` prints the tables.

One job per module:

- :mod:`~dem.powders.schema`: the columns, units and ranges each table must hold;
- :mod:`~dem.powders.reader`: the unit-checked CSV reader (pint units, SI conversion, range
  check by :func:`dem.units.check_range`);
- :mod:`~dem.powders.records`: :class:`Measurement` and :class:`Powder`;
- :mod:`~dem.powders.loader`: locating, reading and joining the tables (:func:`load_powders`,
  :func:`powder`);
- :mod:`~dem.powders.report`: the plain-text side-by-side table (:func:`format_table`);
- :mod:`~dem.powders.cli`: ``python -m dem.powders``.
"""

from .cli import main
from .errors import PowderDataError
from .loader import (
    AL2O3_SUBSTRATE_CORRECTION,
    ENV_VAR,
    ROUGH_SUBSTRATE,
    datasets_dir,
    load_powders,
    powder,
)
from .records import Measurement, Powder
from .report import format_table
from .schema import FILES, OPTIONAL, ORDERED

__all__ = [
    "AL2O3_SUBSTRATE_CORRECTION",
    "ENV_VAR",
    "FILES",
    "OPTIONAL",
    "ORDERED",
    "ROUGH_SUBSTRATE",
    "Measurement",
    "Powder",
    "PowderDataError",
    "datasets_dir",
    "format_table",
    "load_powders",
    "main",
    "powder",
]
