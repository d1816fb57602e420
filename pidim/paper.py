"""The Π groups of Girnth et al. (2024), eq. 33-39, exactly as published.

The paper calibrates a DEM powder model through two groups built from the
simulation Young's modulus ``E`` [Pa], the JKR surface energy ``w`` [J/m^2],
the particle solid density ``rho`` [kg/m^3], a reference particle surface
``A`` [m^2], the bulk density ``rho_s`` [kg/m^3] and the angle of repose
(through ``tan_alpha_s``), with a friction correction
``K = c_res * mu_s / mu_r``:

* ``Pi_rho_s   = E^(-5/2) (w rho) (A rho)^(-1/2) rho_s``         (eq. 33)
* ``Pi_alpha_s = E^(5/4) (w rho)^(-1/2) (A rho)^(-1/4) tan_alpha_s`` (eq. 34)
* ``Pi_rho_sK = Pi_rho_s^K``, ``Pi_alpha_sK = Pi_alpha_s^K``       (eq. 36-37)
* fit ``Pi_rho_sK = C1 Pi_alpha_sK^C2``, C1 = 5.0561, C2 = -1.291   (eq. 39)

**These groups are dimensional.**  With SI dimensions ``Pi_rho_s`` has
``[length]^-3 [time]^3`` and ``Pi_alpha_s`` has ``[length]^1/2 [time]^-3/2``
(the paper's dimension table treats ``A rho`` as kg m, but it is kg/m).  Their
values, and hence the fit constants, hold only for inputs in SI units.  The
functions here evaluate them in SI as printed so that the published fit can be
applied; :func:`consistent_groups` gives a genuinely dimensionless set built
from the same variables.
"""

from __future__ import annotations

import numpy as np

from .data import to_si
from .groups import PiGroup
from .matrix import DimensionalMatrix
from .table import format_table, groups_table
from .variables import Variable

__all__ = [
    "C1",
    "C2",
    "paper_variables",
    "paper_groups",
    "pi_rho_s",
    "pi_alpha_s",
    "k_factor",
    "pi_rho_s_k",
    "pi_alpha_s_k",
    "fit_pi_rho_s_k",
    "consistent_groups",
    "paper_report",
]

#: Fit constant C1 of eq. 39 (for SI values of the dimensional groups).
C1 = 5.0561
#: Fit exponent C2 of eq. 39.
C2 = -1.291

_VARIABLES = (
    ("E", "Pa", "Young's modulus in the simulation, E_sim"),
    ("w", "J/m^2", "JKR surface energy, w_JKR"),
    ("rho", "kg/m^3", "particle solid density"),
    ("A", "m^2", "reference particle surface, A_ref"),
    ("rho_s", "kg/m^3", "bulk density"),
    ("tan_alpha_s", "dimensionless", "tangent of the angle of repose"),
    ("mu_s", "dimensionless", "sliding friction coefficient"),
    ("mu_r", "dimensionless", "rolling friction coefficient"),
    ("c_res", "dimensionless", "coefficient of restitution"),
)
_G = ("g", "m/s^2", "gravitational acceleration (not in the paper)")

_PAPER_EXPONENTS = {
    "Pi_rho_s": {"E": "-5/2", "w": 1, "rho": "1/2", "A": "-1/2", "rho_s": 1},
    "Pi_alpha_s": {"E": "5/4", "w": "-1/2", "rho": "-3/4", "A": "-1/4", "tan_alpha_s": 1},
}
_PAPER_PRINTED = {
    "Pi_rho_s": "E^-5/2 (w rho) (A rho)^-1/2 rho_s",
    "Pi_alpha_s": "E^5/4 (w rho)^-1/2 (A rho)^-1/4 tan_alpha_s",
}


def paper_variables(include_g: bool = False) -> tuple[Variable, ...]:
    """The paper's variables (SI units), optionally with gravity ``g`` [m/s^2]."""
    specs = _VARIABLES + ((_G,) if include_g else ())
    return tuple(Variable(*s) for s in specs)


def paper_groups() -> list[PiGroup]:
    """``Pi_rho_s`` (eq. 33) and ``Pi_alpha_s`` (eq. 34) as :class:`~pidim.PiGroup`.

    They are *dimensional*: ``residual`` is ``[length]^-3 [time]^3`` and
    ``[length]^1/2 [time]^-3/2`` respectively.
    """
    pool = paper_variables()
    return [PiGroup(e, pool, name=n) for n, e in _PAPER_EXPONENTS.items()]


def _si(value, name):
    var = next(Variable(*s) for s in _VARIABLES if s[0] == name)
    return to_si(value, var)


def pi_rho_s(E, w, rho, A, rho_s):
    """Eq. 33, ``E^(-5/2) (w rho) (A rho)^(-1/2) rho_s``, in SI (dimensional!).

    Args:
        E: Young's modulus [Pa].
        w: surface energy [J/m^2].
        rho: particle solid density [kg/m^3].
        A: reference particle surface [m^2].
        rho_s: bulk density [kg/m^3].

    Each argument is a float/array in SI units or a pint quantity (converted
    to SI).  Returns a numpy array; its unit would be s^3/m^3.
    """
    E, w, rho, A, rho_s = (
        _si(x, n) for x, n in zip((E, w, rho, A, rho_s), ("E", "w", "rho", "A", "rho_s"))
    )
    return E**-2.5 * (w * rho) * (A * rho) ** -0.5 * rho_s


def pi_alpha_s(E, w, rho, A, tan_alpha_s):
    """Eq. 34, ``E^(5/4) (w rho)^(-1/2) (A rho)^(-1/4) tan_alpha_s``, in SI (dimensional!).

    Args:
        E: Young's modulus [Pa].
        w: surface energy [J/m^2].
        rho: particle solid density [kg/m^3].
        A: reference particle surface [m^2].
        tan_alpha_s: tangent of the angle of repose [-].

    Returns a numpy array; its unit would be m^(1/2)/s^(3/2).
    """
    E, w, rho, A, t = (
        _si(x, n)
        for x, n in zip((E, w, rho, A, tan_alpha_s), ("E", "w", "rho", "A", "tan_alpha_s"))
    )
    return E**1.25 * (w * rho) ** -0.5 * (A * rho) ** -0.25 * t


def k_factor(c_res, mu_s, mu_r):
    """Eq. 38, ``K = c_res * mu_s / mu_r`` (dimensionless inputs)."""
    return _si(c_res, "c_res") * _si(mu_s, "mu_s") / _si(mu_r, "mu_r")


def pi_rho_s_k(E, w, rho, A, rho_s, c_res, mu_s, mu_r):
    """Eq. 36, ``Pi_rho_sK = Pi_rho_s ** K``, in SI (dimensional!)."""
    return pi_rho_s(E, w, rho, A, rho_s) ** k_factor(c_res, mu_s, mu_r)


def pi_alpha_s_k(E, w, rho, A, tan_alpha_s, c_res, mu_s, mu_r):
    """Eq. 37, ``Pi_alpha_sK = Pi_alpha_s ** K``, in SI (dimensional!)."""
    return pi_alpha_s(E, w, rho, A, tan_alpha_s) ** k_factor(c_res, mu_s, mu_r)


def fit_pi_rho_s_k(pi_alpha_s_k_value, c1: float = C1, c2: float = C2):
    """Eq. 39, ``Pi_rho_sK = C1 * Pi_alpha_sK ** C2`` with the published constants.

    Valid only for SI values of the (dimensional) groups.
    """
    return c1 * np.asarray(pi_alpha_s_k_value, dtype=float) ** c2


_CONSISTENT = {
    "Pi_rho": {"rho_s": 1, "rho": -1},
    "Pi_E": {"E": 1, "A": "1/2", "w": -1},
    "Pi_alpha": {"tan_alpha_s": 1},
    "Pi_g": {"w": 1, "rho": -1, "g": -1, "A": -1},
}


def consistent_groups(include_g: bool = True) -> list[PiGroup]:
    """A complete dimensionless set from E, w, rho, A, rho_s, tan_alpha_s (and g).

    ``Pi_rho = rho_s/rho``, ``Pi_E = E A^(1/2)/w``, ``Pi_alpha = tan_alpha_s``
    and, with ``include_g``, the Bond-type ``Pi_g = w/(rho g A)``:
    ``n - rank`` = 6 - 3 = 3 groups without ``g``, 7 - 3 = 4 with it.  The
    friction parameters ``mu_s``, ``mu_r``, ``c_res`` (and ``K``) are
    dimensionless and form groups of their own.
    """
    pool = paper_variables(include_g=True)
    names = [n for n in _CONSISTENT if include_g or n != "Pi_g"]
    return [PiGroup(_CONSISTENT[n], pool, name=n) for n in names]


def paper_report() -> str:
    """The paper's Π analysis as a readable text table (what ``pidim paper`` prints)."""
    variables = paper_variables(include_g=True)
    var_rows = [[v.name, v.unit_string, str(v.dimension), v.description] for v in variables]
    paper = paper_groups()
    residual = {g.name: str(g.residual) for g in paper}
    paper_rows = [
        ["Pi_rho_s", _PAPER_PRINTED["Pi_rho_s"], "33", residual["Pi_rho_s"]],
        ["Pi_alpha_s", _PAPER_PRINTED["Pi_alpha_s"], "34", residual["Pi_alpha_s"]],
        ["K", "c_res mu_s / mu_r", "38", "dimensionless"],
        ["Pi_rho_sK", "Pi_rho_s^K", "36", f"({residual['Pi_rho_s']})^K"],
        ["Pi_alpha_sK", "Pi_alpha_s^K", "37", f"({residual['Pi_alpha_s']})^K"],
    ]
    core = [v for v in variables if v.name in ("E", "w", "rho", "A", "rho_s", "tan_alpha_s", "g")]
    dm = DimensionalMatrix(core)
    lines = [
        "Girnth et al. (2024), eq. 33-39: Π analysis checked in SI units",
        "",
        "Variables",
        format_table(["name", "unit", "dimension", "description"], var_rows),
        "",
        "Paper convention, evaluated as printed: NOT dimensionless in SI",
        format_table(["group", "definition", "eq.", "residual dimension"], paper_rows),
        f"  fit (eq. 39): Pi_rho_sK = {C1} * Pi_alpha_sK^{C2}  (valid for SI values only)",
        "",
        "Consistent dimensionless set from E, w, rho, A, rho_s, tan_alpha_s, g: "
        f"n - rank = {len(core)} - {dm.rank} = {dm.n_groups} groups",
        groups_table(consistent_groups(include_g=True), residual=True),
        "  mu_s, mu_r, c_res (and K) are dimensionless: each is a group of its own.",
    ]
    return "\n".join(lines)
