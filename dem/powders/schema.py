"""What each shipped powder table must hold: per file, column -> unit, SI unit, allowed range.

A header names its unit in brackets (``E_real [Pa]``, ``[-]`` for dimensionless). A column
spec is ``None`` for a text column, else ``(unit the header must carry, SI unit it is
converted to, Range)``; a unit of the same dimension is converted (``[mm]`` for ``[um]``).
The ranges are checked by :func:`dem.units.check_range` after conversion, so they are in the SI
unit.
"""

from typing import NamedTuple


class Range(NamedTuple):
    """``low (<|<=) value (<|<=) high`` in the column's SI unit; ``None`` = unbounded. The
    fields are the arguments of :func:`dem.units.check_range`, in its order."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False


ColumnSpec = tuple[str, str, Range] | None

POS = Range(0, None, True)  # > 0
NONNEG = Range(0, None)  # >= 0
NU = Range(0, 0.5, True, True)  # 0 < nu < 0.5
CRES = Range(0, 1, True)  # 0 < c_res <= 1
GSD = Range(1, None, True)  # a geometric standard deviation > 1
PCT = Range(0, 1, True)  # confidence level 0 < p <= 1 (after conversion)
ANGLE = Range(0, 90, True, True)  # degrees

FILES: dict[str, dict[str, ColumnSpec]] = {
    "table1_psd.csv": {
        "powder": None,
        "median_m [um]": ("um", "m", POS),
        "gsd_m [-]": ("-", "", GSD),
        "median_N [um]": ("um", "m", POS),
        "gsd_N [-]": ("-", "", GSD),
    },
    "table2_sliding_friction.csv": {
        "powder": None,
        "substrate": None,
        "substrate_Rz [um]": ("um", "m", POS),
        "mu_s_real [-]": ("-", "", NONNEG),
        "mu_s_real_U95 [-]": ("-", "", NONNEG),
        "k [-]": ("-", "", POS),
        "p [percent]": ("percent", "", PCT),
        "note": None,
    },
    "table3_restitution.csv": {
        "sphere": None,
        "powder": None,
        "sphere_diameter [mm]": ("mm", "m", POS),
        "drop_height [mm]": ("mm", "m", POS),
        "substrate": None,
        "c_res_real [-]": ("-", "", CRES),
        "c_res_real_U95 [-]": ("-", "", NONNEG),
        "k [-]": ("-", "", POS),
        "p [percent]": ("percent", "", PCT),
    },
    "table4_targets.csv": {
        "powder": None,
        "alpha_s_real [deg]": ("deg", "deg", ANGLE),
        "alpha_s_real_U95 [deg]": ("deg", "deg", NONNEG),
        "alpha_s_real_k [-]": ("-", "", POS),
        "rho_s_real [g/cm^3]": ("g/cm^3", "kg/m^3", POS),
        "rho_s_real_U95 [g/cm^3]": ("g/cm^3", "kg/m^3", NONNEG),
        "rho_s_real_k [-]": ("-", "", POS),
        "p [percent]": ("percent", "", PCT),
    },
    "table5_simulation.csv": {
        "powder": None,
        "E_real [Pa]": ("Pa", "Pa", POS),
        "E_sim_min [Pa]": ("Pa", "Pa", POS),
        "E_sim_max [Pa]": ("Pa", "Pa", POS),
        "nu [-]": ("-", "", NU),
        "rho [kg/m^3]": ("kg/m^3", "kg/m^3", POS),
        "w_jkr_min [J/m^2]": ("J/m^2", "J/m^2", NONNEG),
        "w_jkr_max [J/m^2]": ("J/m^2", "J/m^2", NONNEG),
        "A_refN [m^2]": ("m^2", "m^2", POS),
        "median_N [um]": ("um", "m", POS),
        "gsd_N [-]": ("-", "", GSD),
        "c_low [um]": ("um", "m", POS),
        "c_high [um]": ("um", "m", POS),
        "mu_s_sim [-]": ("-", "", NONNEG),
        "mu_s_sim_alt [-]": ("-", "", NONNEG),
        "mu_r_min [-]": ("-", "", NONNEG),
        "mu_r_max [-]": ("-", "", NONNEG),
        "c_res_sim [-]": ("-", "", CRES),
        "T_sim_min [s]": ("s", "s", POS),
        "T_sim_max [s]": ("s", "s", POS),
    },
}

#: Cells that may be empty (the paper left them blank), by file.
OPTIONAL: dict[str, set[str]] = {
    "table2_sliding_friction.csv": {"mu_s_real", "mu_s_real_U95", "k", "p", "note"},
    "table5_simulation.csv": {"mu_s_sim_alt"},
}

#: ``(file, lower column, upper column, strict)``: lower < upper where strict, else <=.
ORDERED: list[tuple[str, str, str, bool]] = [
    ("table5_simulation.csv", "c_low", "c_high", True),
    ("table5_simulation.csv", "E_sim_min", "E_sim_max", False),
    ("table5_simulation.csv", "w_jkr_min", "w_jkr_max", False),
    ("table5_simulation.csv", "mu_r_min", "mu_r_max", False),
    ("table5_simulation.csv", "T_sim_min", "T_sim_max", False),
]
