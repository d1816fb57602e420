"""pidim: Π groups from units, with exact exponents.

Dimensional analysis (Buckingham Π) on top of pint and sympy:

* :class:`Variable` -- a name, a pint unit or quantity, a description;
* :func:`dimensional_matrix` -- exact rational matrix, its rank and dimensions;
* :func:`pi_groups` -- ``n - rank`` groups with exact exponents, a documented
  deterministic choice of repeating variables, or the ones you give;
* :func:`repeating_sets` -- every valid repeating set;
* :func:`residual_dimension` / :func:`check_dimensionless` -- dimension check
  of any product of powers;
* :func:`check_complete` / :func:`change_basis` -- completeness and basis change;
* :class:`PiGroup` -- exponents, sympy expression, LaTeX, ``evaluate`` on data;
* :mod:`pidim.paper` -- the (dimensional) groups of Girnth et al. (2024);
* :mod:`pidim.surrogates` -- :class:`PowerLaw`, :class:`GPSurrogate` (log space,
  scikit-learn estimators), :class:`PiSurrogate` on data frames,
  :func:`collapse_quality`;
* :mod:`pidim.inverse` -- parameters from measurements with fitted surrogates:
  closed form (:func:`solve_power_law`), :func:`solve_inverse`, Monte Carlo
  intervals, coverage, :func:`identifiability`, :func:`confidence_region`;
* :mod:`pidim.multifidelity` -- :class:`TwoFidelity`, a cheap level's surrogate
  corrected by a few finer rows (Kennedy-O'Hagan in log space), and
  :func:`holdout_error`; :class:`SizeTrend`, the experiment's size as one more Π group
  through a log-linear trend learnt from points run at several sizes, and
  :func:`size_holdout`.

All units live in one pint registry, :data:`ureg`, which is also pint's
application registry.
"""

from . import paper  # noqa: F401  (pidim.paper, the paper's groups, as an attribute)
from .basis import change_basis, check_complete
from .check import as_group, check_dimensionless, exponents_of, parse_product, residual_dimension
from .data import to_si
from .errors import (
    BasisError,
    DimensionError,
    ExpressionError,
    PidimError,
    RepeatingSetError,
    VariableError,
)
from .groups import PiGroup, default_repeating, pi_groups, repeating_sets
from .matrix import DimensionalMatrix, dimensional_matrix
from .paper import consistent_groups, paper_groups, paper_report
from .units import CANONICAL_DIMENSIONS, Dimension, dimension_of, to_rational  # noqa: F401
from .units import ureg as _ureg
from .variables import Variable, as_variables, canonical_order, parse_variable_spec

#: The pint ``UnitRegistry`` shared by pidim (also pint's application registry).
ureg = _ureg

__version__ = "0.1.0"

# The surrogate and inverse layers need scikit-learn and scipy.optimize, which take
# seconds to import; they load on first use (PEP 562) so ``import pidim`` and the CLI
# stay fast.
_LAZY = {
    **dict.fromkeys(
        [
            "PowerLaw",
            "GPSurrogate",
            "PiSurrogate",
            "CollapseQuality",
            "collapse_quality",
            "predict_interval",
        ],
        "surrogates",
    ),
    **dict.fromkeys(
        [
            "Measurement",
            "InverseProblem",
            "InverseResult",
            "invert_power_law",
            "solve_power_law",
            "solve_inverse",
            "Identifiability",
            "identifiability",
            "ConfidenceRegion",
            "confidence_region",
            "plot_confidence_region",
        ],
        "inverse",
    ),
    **dict.fromkeys(
        ["SizeTrend", "SizeTrendAt", "TwoFidelity", "holdout_error", "size_holdout"],
        "multifidelity",
    ),
}


def __getattr__(name):
    import importlib

    if name in ("surrogates", "inverse", "multifidelity"):
        return importlib.import_module(f".{name}", __name__)
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY) | {"surrogates", "inverse", "multifidelity"})


__all__ = [
    "ureg",
    "Variable",
    "as_variables",
    "parse_variable_spec",
    "canonical_order",
    "Dimension",
    "dimension_of",
    "to_rational",
    "DimensionalMatrix",
    "dimensional_matrix",
    "PiGroup",
    "pi_groups",
    "default_repeating",
    "repeating_sets",
    "parse_product",
    "exponents_of",
    "residual_dimension",
    "check_dimensionless",
    "as_group",
    "check_complete",
    "change_basis",
    "to_si",
    "paper_groups",
    "consistent_groups",
    "paper_report",
    *_LAZY,  # the surrogates, the inverse and the two-level model, loaded on first use
    "PidimError",
    "VariableError",
    "DimensionError",
    "RepeatingSetError",
    "ExpressionError",
    "BasisError",
]
