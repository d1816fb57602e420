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
is set, otherwise ``<source tree>/datasets/powders`` (two levels above this file, which holds for
the editable install ``pip install -e .``). ``python -m dem.powders`` prints the tables.
"""

import csv
import math
import os
import sys
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType

import pint

from .errors import DemInputError
from .materials import Interaction, Material, MaterialSet
from .psd import LogNormalPSD
from .timestep import rayleigh_time
from .units import ureg

ENV_VAR = "PIDIM_DATASETS"

#: Section 3.2: friction measured on the rough Al2O3 substrate (Rz 17.4 um) is divided by 2.37
#: before it is used in DEM (0.45 / 0.19: the AlSi10Mg/Al2O3 pair measured both ways round).
AL2O3_SUBSTRATE_CORRECTION = 1.0 / 2.37
ROUGH_SUBSTRATE = "Al2O3"


class PowderDataError(DemInputError):
    """A powder data file is missing, malformed, has a wrong unit or an out-of-range value."""


# --------------------------------------------------------------------------------------------
# schema: per file, column -> (expected unit, SI unit it is converted to, range check)
# range: (low, high, low_open, high_open); None = unbounded. "" cells are allowed only where
# listed in OPTIONAL.
# --------------------------------------------------------------------------------------------
_POS = (0.0, None, True, False)      # > 0
_NONNEG = (0.0, None, False, False)  # >= 0
_NU = (0.0, 0.5, True, True)         # 0 < nu < 0.5
_CRES = (0.0, 1.0, True, False)      # 0 < c_res <= 1
_GSD = (1.0, None, True, False)      # > 1
_PCT = (0.0, 1.0, True, False)       # confidence level 0 < p <= 1 (after conversion)
_ANGLE = (0.0, 90.0, True, True)

FILES = {
    "table1_psd.csv": {
        "powder": None,
        "median_m [um]": ("um", "m", _POS),
        "gsd_m [-]": ("-", "", _GSD),
        "median_N [um]": ("um", "m", _POS),
        "gsd_N [-]": ("-", "", _GSD),
    },
    "table2_sliding_friction.csv": {
        "powder": None,
        "substrate": None,
        "substrate_Rz [um]": ("um", "m", _POS),
        "mu_s_real [-]": ("-", "", _NONNEG),
        "mu_s_real_U95 [-]": ("-", "", _NONNEG),
        "k [-]": ("-", "", _POS),
        "p [percent]": ("percent", "", _PCT),
        "note": None,
    },
    "table3_restitution.csv": {
        "sphere": None,
        "powder": None,
        "sphere_diameter [mm]": ("mm", "m", _POS),
        "drop_height [mm]": ("mm", "m", _POS),
        "substrate": None,
        "c_res_real [-]": ("-", "", _CRES),
        "c_res_real_U95 [-]": ("-", "", _NONNEG),
        "k [-]": ("-", "", _POS),
        "p [percent]": ("percent", "", _PCT),
    },
    "table4_targets.csv": {
        "powder": None,
        "alpha_s_real [deg]": ("deg", "deg", _ANGLE),
        "alpha_s_real_U95 [deg]": ("deg", "deg", _NONNEG),
        "alpha_s_real_k [-]": ("-", "", _POS),
        "rho_s_real [g/cm^3]": ("g/cm^3", "kg/m^3", _POS),
        "rho_s_real_U95 [g/cm^3]": ("g/cm^3", "kg/m^3", _NONNEG),
        "rho_s_real_k [-]": ("-", "", _POS),
        "p [percent]": ("percent", "", _PCT),
    },
    "table5_simulation.csv": {
        "powder": None,
        "E_real [Pa]": ("Pa", "Pa", _POS),
        "E_sim_min [Pa]": ("Pa", "Pa", _POS),
        "E_sim_max [Pa]": ("Pa", "Pa", _POS),
        "nu [-]": ("-", "", _NU),
        "rho [kg/m^3]": ("kg/m^3", "kg/m^3", _POS),
        "w_jkr_min [J/m^2]": ("J/m^2", "J/m^2", _NONNEG),
        "w_jkr_max [J/m^2]": ("J/m^2", "J/m^2", _NONNEG),
        "A_refN [m^2]": ("m^2", "m^2", _POS),
        "median_N [um]": ("um", "m", _POS),
        "gsd_N [-]": ("-", "", _GSD),
        "c_low [um]": ("um", "m", _POS),
        "c_high [um]": ("um", "m", _POS),
        "mu_s_sim [-]": ("-", "", _NONNEG),
        "mu_s_sim_alt [-]": ("-", "", _NONNEG),
        "mu_r_min [-]": ("-", "", _NONNEG),
        "mu_r_max [-]": ("-", "", _NONNEG),
        "c_res_sim [-]": ("-", "", _CRES),
        "T_sim_min [s]": ("s", "s", _POS),
        "T_sim_max [s]": ("s", "s", _POS),
    },
}

# cells that may be empty (the paper left them blank)
OPTIONAL = {
    "table2_sliding_friction.csv": {"mu_s_real", "mu_s_real_U95", "k", "p", "note"},
    "table5_simulation.csv": {"mu_s_sim_alt"},
}

# (file, lower column, upper column): lower < upper (strictly) or <= where marked
ORDERED = [
    ("table5_simulation.csv", "c_low", "c_high", True),
    ("table5_simulation.csv", "E_sim_min", "E_sim_max", False),
    ("table5_simulation.csv", "w_jkr_min", "w_jkr_max", False),
    ("table5_simulation.csv", "mu_r_min", "mu_r_max", False),
    ("table5_simulation.csv", "T_sim_min", "T_sim_max", False),
]

_ANGLE_UNITS = {"degree", "radian", "arcminute", "arcsecond", "turn", "gradian"}


def _split_header(h):
    """``"E_real [Pa]"`` -> ``("E_real", "Pa")``; ``"powder"`` -> ``("powder", None)``."""
    h = h.strip()
    if h.endswith("]") and "[" in h:
        name, unit = h[:-1].split("[", 1)
        return name.strip(), unit.strip()
    return h, None


def _parse_unit(text):
    """pint unit for a header's bracket text; ``-``, ``1`` or empty mean dimensionless."""
    if text in ("-", "1", ""):
        return ureg.dimensionless
    return ureg.parse_units(text)


def _range_text(col, rng, unit):
    lo, hi, lo_open, hi_open = rng
    s = col
    if lo is not None:
        s = f"{lo:g} {'<' if lo_open else '<='} {s}"
    if hi is not None:
        s = f"{s} {'<' if hi_open else '<='} {hi:g}"
    return s + (f" [{unit}]" if unit not in ("", "-") else "")


def _in_range(v, rng):
    lo, hi, lo_open, hi_open = rng
    if not v == v:
        return False
    if lo is not None and not (v > lo if lo_open else v >= lo):
        return False
    if hi is not None and not (v < hi if hi_open else v <= hi):
        return False
    return True


def _read_table(path, schema, optional=()):
    """Rows of one CSV as dicts of bare column name -> SI float (or str / None)."""
    fname = path.name
    if not path.is_file():
        raise PowderDataError(f"{path}: powder data file not found")
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        try:
            header = next(reader)
        except StopIteration:
            raise PowderDataError(f"{path}: file is empty (expected a header row)") from None
        rows = [r for r in reader if any(c.strip() for c in r)]

    found = {}  # bare name -> (index, unit text)
    for i, h in enumerate(header):
        name, unit = _split_header(h)
        found[name] = (i, unit)
    conv = {}  # bare name -> (index, factor to SI, expected, is text)
    for col, spec in schema.items():
        name, exp_unit = _split_header(col)
        if spec is None:
            if name not in found:
                raise PowderDataError(f"{fname}: missing column {name!r} (file {path})")
            conv[name] = (found[name][0], None, None)
            continue
        expected, si, rng = spec
        if name not in found:
            raise PowderDataError(
                f"{fname}: missing column {name!r}; expected a header '{name} [{expected}]' "
                f"(file {path})")
        idx, unit_text = found[name]
        if unit_text is None:
            raise PowderDataError(
                f"{fname}: column {name!r} has no unit; expected '{name} [{expected}]' "
                f"(file {path})")
        try:
            unit = _parse_unit(unit_text)
        except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError,
                AttributeError, TypeError, ValueError) as exc:
            raise PowderDataError(
                f"{fname}: column {name!r}: cannot parse unit [{unit_text}] ({exc}); expected "
                f"[{expected}] (file {path})") from None
        exp = _parse_unit(expected)
        want_angle = expected == "deg"
        ok = unit.dimensionality == exp.dimensionality
        if ok and exp.dimensionality == ureg.dimensionless.dimensionality:
            # pint treats angles and percent as dimensionless: keep them apart by hand.
            ok = want_angle == (str(unit) in _ANGLE_UNITS)
        if not ok:
            raise PowderDataError(
                f"{fname}: column {name!r} has unit [{unit_text}] "
                f"({unit.dimensionality}); expected [{expected}] ({exp.dimensionality}) "
                f"(file {path})")
        factor = float(ureg.Quantity(1.0, unit).to(_parse_unit(si)).magnitude)
        conv[name] = (idx, factor, rng, si)

    opt = set(optional)
    out = []
    for ln, r in enumerate(rows, start=2):
        d = {}
        label = r[0] if r else "?"
        for name, spec in conv.items():
            idx = spec[0]
            cell = r[idx].strip() if idx < len(r) else ""
            if spec[1] is None:
                d[name] = cell or None
                if cell == "" and name not in opt:
                    raise PowderDataError(f"{fname} line {ln}: column {name!r} is empty "
                                          f"(file {path})")
                continue
            _, factor, rng, si = spec
            if cell == "":
                if name in opt:
                    d[name] = None
                    continue
                raise PowderDataError(f"{fname} line {ln} ({label}): column {name!r} is "
                                      f"empty; allowed {_range_text(name, rng, si)} "
                                      f"(file {path})")
            try:
                v = float(cell) * factor
            except ValueError:
                raise PowderDataError(f"{fname} line {ln} ({label}): column {name!r}: "
                                      f"{cell!r} is not a number (file {path})") from None
            if not _in_range(v, rng):
                raise PowderDataError(
                    f"{fname} line {ln} ({label}): column {name!r} = {cell} is out of range; "
                    f"allowed {_range_text(name, rng, si)} (file {path})")
            d[name] = v
        d["_line"] = ln
        out.append(d)
    return out


def datasets_dir():
    """The folder holding the powder CSVs (see the module docstring)."""
    env = os.environ.get(ENV_VAR)
    if env:
        p = Path(env).expanduser() / "powders"
        if not p.is_dir():
            raise PowderDataError(
                f"{ENV_VAR}={env!r} is set but {p} is not a folder; point {ENV_VAR} at the "
                f"repository's datasets/ folder (the one that holds powders/)")
        return p
    p = Path(__file__).resolve().parents[1] / "datasets" / "powders"
    if not p.is_dir():
        raise PowderDataError(
            f"powder data not found at {p}: dem.powders reads the CSVs from the source tree's "
            f"datasets/powders/ (editable install). Set {ENV_VAR} to the folder that holds "
            f"powders/, or pass path= to load_powders()")
    return p


# --------------------------------------------------------------------------------------------
# records
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Measurement:
    """A measured value with its expanded uncertainty: ``value +- u95`` (coverage factor ``k``,
    confidence level ``p``), in ``unit``."""

    value: float
    u95: float
    k: float
    p: float
    unit: str

    @property
    def low(self):
        return self.value - self.u95

    @property
    def high(self):
        return self.value + self.u95

    @property
    def standard_uncertainty(self):
        """u = U / k."""
        return self.u95 / self.k

    def __str__(self):
        return f"{self.value:g} +- {self.u95:g} {self.unit} (k={self.k:g}, p={self.p:.0%})"


@dataclass(frozen=True)
class Powder:
    """One powder of the paper, in SI units (angles of repose in degrees).

    Attributes
    ----------
    name : str
    material : dem.Material
        Solid properties at E_real (Table 5); :meth:`scaled_material` for E_sim.
    psd : dem.LogNormalPSD
        Number-based log-normal of diameters with the caps c_low, c_high (Tables 1, 5).
    median_mass, gsd_mass : float
        Mass-based log-normal median [m] and gsd of Table 1 (for reference).
    mu_s, c_res : float
        Particle-particle sliding friction and restitution used in the paper's DEM (Table 5).
    mu_s_values : tuple
        Every mu_s the paper simulated (AlSi10Mg: 0.2 and 0.4).
    mu_r_range, w_jkr_range, e_sim_range, t_sim_range : (float, float)
        Table 5 ranges (w_jkr in J/m^2, E in Pa, T in s).
    A_refN : float
        Table 5 reference particle surface [m^2].
    T_r : float
        Rayleigh time step at E_real [s]: the lower end of Table 5's T_sim range.
    angle_of_repose, bulk_density : Measurement
        Table 4 targets (degrees; kg/m^3).
    sliding_friction_real : mapping substrate -> Measurement or None
        Table 2 row of this powder (None where the paper has no value).
    restitution_real : mapping substrate -> Measurement
        Table 3: a sphere of this material dropped on each substrate.
    wall_mu_s, wall_c_res : mapping substrate -> float or None
        Particle-wall coefficients derived from Tables 2-3 (see :meth:`wall_interaction`).
    substrate_rz : mapping substrate -> float
        Substrate roughness Rz [m] (Table 2).
    wall_materials : mapping substrate -> dem.Material
        Solid properties of the substrate materials (the three powders' solids, Table 5).
    source : str
        Folder the record was read from.
    """

    name: str
    material: Material
    psd: LogNormalPSD
    median_mass: float
    gsd_mass: float
    mu_s: float
    mu_s_values: tuple
    c_res: float
    mu_r_range: tuple
    w_jkr_range: tuple
    e_sim_range: tuple
    t_sim_range: tuple
    A_refN: float
    T_r: float
    angle_of_repose: Measurement
    bulk_density: Measurement
    sliding_friction_real: MappingProxyType = field(repr=False)
    restitution_real: MappingProxyType = field(repr=False)
    wall_mu_s: MappingProxyType = field(repr=False)
    wall_c_res: MappingProxyType = field(repr=False)
    substrate_rz: MappingProxyType = field(repr=False)
    wall_materials: MappingProxyType = field(repr=False)
    source: str = field(default="", repr=False, compare=False)

    # -- solid ---------------------------------------------------------------------------
    @property
    def E_real(self):
        return self.material.youngs_modulus

    def scaled_material(self, e_scale):
        """The solid with E_sim = e_scale * E_real (0 < e_scale <= 1). The paper scanned
        1e-4 <= e_scale <= 1 and found realistic cones down to 1e-3."""
        return self.material.scaled(e_scale)

    def rayleigh_time(self, e_scale=1.0):
        """Rayleigh time [s] (eq. 22) at r_min = c_low / 2 and E_sim = e_scale * E_real."""
        return rayleigh_time(0.5 * self.psd.d_min, self.scaled_material(e_scale))

    # -- interactions --------------------------------------------------------------------
    def interaction(self, mu_r=0.0, w_jkr=0.0, *, mu_s=None, c_res=None, rolling_damping=0.3):
        """Particle-particle :class:`dem.Interaction` with Table 5's mu_s and c_res; mu_r and
        w_jkr [J/m^2] are the caller's (see ``mu_r_range``, ``w_jkr_range``)."""
        return Interaction(mu_s=self.mu_s if mu_s is None else mu_s, mu_r=mu_r,
                           c_res=self.c_res if c_res is None else c_res, w_jkr=w_jkr,
                           rolling_damping=rolling_damping)

    def wall_interaction(self, substrate, mu_r=0.0, w_jkr=0.0, *, mu_s=None, c_res=None,
                         rolling_damping=0.3):
        """Particle-wall :class:`dem.Interaction` against a wall of ``substrate`` material.

        mu_s: Table 2 (this powder on that substrate), divided by 2.37 on the rough Al2O3
        substrate as in section 3.2. c_res: mean of the two impact pairings of Table 3
        (this sphere on that substrate and that sphere on this substrate), as in section 3.2.
        A coefficient the paper did not measure (PEEK powder on Al2O3) must be given.
        """
        if substrate not in self.wall_c_res:
            raise DemInputError(f"{self.name}: unknown substrate {substrate!r}; known: "
                                f"{sorted(self.wall_c_res)}")
        if mu_s is None:
            mu_s = self.wall_mu_s[substrate]
            if mu_s is None:
                raise DemInputError(
                    f"{self.name} on a {substrate} wall: Table 2 has no sliding friction for "
                    f"this pair; pass mu_s= explicitly")
        return Interaction(mu_s=mu_s, mu_r=mu_r,
                           c_res=self.wall_c_res[substrate] if c_res is None else c_res,
                           w_jkr=w_jkr, rolling_damping=rolling_damping)

    def material_set(self, mu_r=0.0, w_jkr=0.0, walls=(), e_scale=1.0, wall_mu_r=None,
                     wall_w_jkr=None):
        """A :class:`dem.MaterialSet` for this powder and walls of the given substrates.

        The particle material is named ``self.name``, a wall material ``"wall:<substrate>"``.
        Wall contacts get ``wall_mu_r`` / ``wall_w_jkr`` (default: the particle values).
        """
        mats = [self.scaled_material(e_scale)]
        inter = {(self.name, self.name): self.interaction(mu_r, w_jkr)}
        for s in walls:
            if s not in self.wall_materials:
                raise DemInputError(f"{self.name}: unknown wall substrate {s!r}; known: "
                                    f"{sorted(self.wall_materials)}")
            wm = self.wall_materials[s].scaled(e_scale)
            wname = f"wall:{s}"
            mats.append(Material(wname, wm.youngs_modulus, wm.poisson_ratio, wm.density))
            inter[(self.name, wname)] = self.wall_interaction(
                s, mu_r if wall_mu_r is None else wall_mu_r,
                w_jkr if wall_w_jkr is None else wall_w_jkr)
        return MaterialSet(mats, inter)

    # -- reference particle --------------------------------------------------------------
    def reference_radius(self):
        """Number-weighted mean radius r_ref [m] of the capped PSD (eq. 28)."""
        return self.psd.reference_radius()

    def reference_surface(self):
        """Number-weighted mean surface E[pi d^2] [m^2] of the capped PSD (eq. 31)."""
        return self.psd.reference_surface()

    def reference_surface_report(self):
        """Table 5's A_refN beside the value computed from the capped number PSD.

        Returns a dict: ``table`` [m^2], ``computed`` (eq. 31, E[pi d^2]) [m^2],
        ``rel_diff`` = computed / table - 1, ``r_ref`` (eq. 28) [m], and for comparison
        ``surface_of_r_ref`` = 4 pi r_ref^2 [m^2] with its ``rel_diff_r_ref``. Neither is
        chosen for the caller.
        """
        a = self.reference_surface()
        r = self.reference_radius()
        a_r = 4.0 * math.pi * r * r
        return {"table": self.A_refN, "computed": a, "rel_diff": a / self.A_refN - 1.0,
                "r_ref": r, "surface_of_r_ref": a_r,
                "rel_diff_r_ref": a_r / self.A_refN - 1.0}


# --------------------------------------------------------------------------------------------
# loading
# --------------------------------------------------------------------------------------------
def _by(rows, fname, path, *keys):
    out = {}
    for r in rows:
        k = tuple(r[c] for c in keys) if len(keys) > 1 else r[keys[0]]
        if k in out:
            raise PowderDataError(f"{fname} line {r['_line']}: duplicate {keys} = {k!r} "
                                  f"(file {path / fname})")
        out[k] = r
    return out


def _load(folder):
    folder = Path(folder)
    if not folder.is_dir():
        raise PowderDataError(f"powder data folder {folder} does not exist")
    t = {f: _read_table(folder / f, FILES[f], OPTIONAL.get(f, ())) for f in FILES}
    t1 = _by(t["table1_psd.csv"], "table1_psd.csv", folder, "powder")
    t2 = _by(t["table2_sliding_friction.csv"], "table2_sliding_friction.csv", folder,
             "powder", "substrate")
    t3 = _by(t["table3_restitution.csv"], "table3_restitution.csv", folder,
             "powder", "substrate")
    t4 = _by(t["table4_targets.csv"], "table4_targets.csv", folder, "powder")
    t5 = _by(t["table5_simulation.csv"], "table5_simulation.csv", folder, "powder")

    for fname, lo, hi, strict in ORDERED:
        for r in t[fname]:
            if not (r[lo] < r[hi] if strict else r[lo] <= r[hi]):
                raise PowderDataError(
                    f"{fname} line {r['_line']} ({r['powder']}): columns {lo!r} = {r[lo]:g} "
                    f"and {hi!r} = {r[hi]:g} (SI): allowed {lo} {'<' if strict else '<='} "
                    f"{hi} (file {folder / fname})")

    names = list(t5)
    for fname, table in (("table1_psd.csv", t1), ("table4_targets.csv", t4)):
        missing = [n for n in names if n not in table]
        if missing:
            raise PowderDataError(f"{fname}: no row for powder(s) {missing} of "
                                  f"table5_simulation.csv (file {folder / fname})")
    substrates = list(dict.fromkeys(s for _, s in t3))  # table order
    solids = {n: Material(n, r["E_real"], r["nu"], r["rho"]) for n, r in t5.items()}

    out = {}
    for n in names:
        r5, r1, r4 = t5[n], t1[n], t4[n]
        psd = LogNormalPSD(r5["median_N"], r5["gsd_N"], r5["c_low"], r5["c_high"])
        fr, rs, wmu, wc, rz = {}, {}, {}, {}, {}
        for s in substrates:
            row2 = t2.get((n, s))
            if row2 is None:
                raise PowderDataError(f"table2_sliding_friction.csv: no row for powder {n!r} "
                                      f"on substrate {s!r} (leave the value empty if it was "
                                      f"not measured) (file {folder})")
            rz[s] = row2["substrate_Rz"]
            if row2["mu_s_real"] is None:
                fr[s] = wmu[s] = None
            else:
                fr[s] = Measurement(row2["mu_s_real"], row2["mu_s_real_U95"] or 0.0,
                                    row2["k"] or float("nan"), row2["p"] or float("nan"), "")
                wmu[s] = row2["mu_s_real"] * (AL2O3_SUBSTRATE_CORRECTION
                                              if s == ROUGH_SUBSTRATE else 1.0)
            for a, b in ((n, s), (s, n)):
                if (a, b) not in t3:
                    raise PowderDataError(f"table3_restitution.csv: no row for the {a} sphere "
                                          f"on the {b} substrate (file {folder})")
            r3 = t3[(n, s)]
            rs[s] = Measurement(r3["c_res_real"], r3["c_res_real_U95"], r3["k"], r3["p"], "")
            wc[s] = 0.5 * (t3[(n, s)]["c_res_real"] + t3[(s, n)]["c_res_real"])
        mu_vals = tuple(v for v in (r5["mu_s_sim"], r5["mu_s_sim_alt"]) if v is not None)
        out[n] = Powder(
            name=n,
            material=solids[n],
            psd=psd,
            median_mass=r1["median_m"],
            gsd_mass=r1["gsd_m"],
            mu_s=r5["mu_s_sim"],
            mu_s_values=mu_vals,
            c_res=r5["c_res_sim"],
            mu_r_range=(r5["mu_r_min"], r5["mu_r_max"]),
            w_jkr_range=(r5["w_jkr_min"], r5["w_jkr_max"]),
            e_sim_range=(r5["E_sim_min"], r5["E_sim_max"]),
            t_sim_range=(r5["T_sim_min"], r5["T_sim_max"]),
            A_refN=r5["A_refN"],
            T_r=r5["T_sim_min"],
            angle_of_repose=Measurement(r4["alpha_s_real"], r4["alpha_s_real_U95"],
                                        r4["alpha_s_real_k"], r4["p"], "deg"),
            bulk_density=Measurement(r4["rho_s_real"], r4["rho_s_real_U95"],
                                     r4["rho_s_real_k"], r4["p"], "kg/m^3"),
            sliding_friction_real=MappingProxyType(fr),
            restitution_real=MappingProxyType(rs),
            wall_mu_s=MappingProxyType(wmu),
            wall_c_res=MappingProxyType(wc),
            substrate_rz=MappingProxyType(rz),
            wall_materials=MappingProxyType({s: solids[s] for s in substrates if s in solids}),
            source=str(folder),
        )
    return out


@lru_cache(maxsize=8)
def _load_cached(folder):
    return _load(folder)


def load_powders(path=None):
    """All powders as ``{name: Powder}``, read and checked from ``path`` (a folder holding the
    ``table*.csv`` files; default :func:`datasets_dir`)."""
    folder = Path(path) if path is not None else datasets_dir()
    return dict(_load(folder))


def powder(name, path=None):
    """One :class:`Powder` by name (``"AlSi10Mg"``, ``"Al2O3"``, ``"PEEK"``)."""
    folder = Path(path) if path is not None else datasets_dir()
    allp = _load_cached(str(folder.resolve()))
    try:
        return allp[name]
    except KeyError:
        raise PowderDataError(f"unknown powder {name!r}; known: {sorted(allp)} "
                              f"(from {folder})") from None


# --------------------------------------------------------------------------------------------
# plain-text report
# --------------------------------------------------------------------------------------------
def _rng(t, fmt="{:g}"):
    return f"{fmt.format(t[0])} - {fmt.format(t[1])}"


def format_table(powders):
    """The powders side by side as plain text."""
    names = list(powders)
    ps = [powders[n] for n in names]
    subs = list(dict.fromkeys(s for p in ps for s in p.wall_c_res))
    rows = [
        ("Solid (Table 5)", None),
        ("E_real [GPa]", [f"{p.E_real / 1e9:g}" for p in ps]),
        ("E_sim range [Pa]", [_rng(p.e_sim_range, "{:.3g}") for p in ps]),
        ("nu [-]", [f"{p.material.poisson_ratio:g}" for p in ps]),
        ("rho [kg/m^3]", [f"{p.material.density:g}" for p in ps]),
        ("PSD, number-based log-normal of diameters (Tables 1, 5)", None),
        ("median_N [um]", [f"{p.psd.median * 1e6:g}" for p in ps]),
        ("gsd_N [-]", [f"{p.psd.gsd:g}" for p in ps]),
        ("caps c_low - c_high [um]", [f"{p.psd.d_min * 1e6:g} - {p.psd.d_max * 1e6:g}"
                                      for p in ps]),
        ("mass-based median_m [um] / gsd_m", [f"{p.median_mass * 1e6:g} / {p.gsd_mass:g}"
                                              for p in ps]),
        ("Particle-particle contact (Table 5)", None),
        ("mu_s,sim [-]", [" and ".join(f"{v:g}" for v in p.mu_s_values) for p in ps]),
        ("c_res,sim [-]", [f"{p.c_res:g}" for p in ps]),
        ("mu_r,sim range [-]", [_rng(p.mu_r_range) for p in ps]),
        ("w_jkr,sim range [J/m^2]", [_rng(p.w_jkr_range) for p in ps]),
        ("Particle-wall contact (Tables 2, 3; Al2O3 mu_s / 2.37, c_res pair mean)", None),
    ]
    for s in subs:
        rows.append((f"mu_s on {s} wall [-]",
                     ["n/a" if p.wall_mu_s[s] is None else f"{p.wall_mu_s[s]:.3g}" for p in ps]))
        rows.append((f"c_res on {s} wall [-]", [f"{p.wall_c_res[s]:.3g}" for p in ps]))
    rows += [
        ("Time step (Table 5 vs eq. 22 at r_min = c_low/2)", None),
        ("T_r table [s]", [f"{p.T_r:.3g}" for p in ps]),
        ("T_r eq. 22 [s]", [f"{p.rayleigh_time():.3g}" for p in ps]),
        ("Measured targets (Table 4, +- U95)", None),
        ("alpha_s,real [deg]", [f"{p.angle_of_repose.value:g} +- {p.angle_of_repose.u95:g} "
                                f"(k={p.angle_of_repose.k:g})" for p in ps]),
        ("rho_s,real [g/cm^3]", [f"{p.bulk_density.value / 1e3:g} +- "
                                 f"{p.bulk_density.u95 / 1e3:g} (k={p.bulk_density.k:g})"
                                 for p in ps]),
        ("Reference particle surface", None),
    ]
    reps = [p.reference_surface_report() for p in ps]
    rows += [
        ("A_refN Table 5 [m^2]", [f"{r['table']:.3g}" for r in reps]),
        ("A_ref eq. 31, E[pi d^2] [m^2]", [f"{r['computed']:.3g}" for r in reps]),
        ("  relative difference", [f"{r['rel_diff']:+.1%}" for r in reps]),
        ("r_ref eq. 28 [um]", [f"{r['r_ref'] * 1e6:.3g}" for r in reps]),
        ("4 pi r_ref^2 [m^2]", [f"{r['surface_of_r_ref']:.3g}" for r in reps]),
        ("  relative difference", [f"{r['rel_diff_r_ref']:+.1%}" for r in reps]),
    ]
    w0 = max(len(r[0]) for r in rows if r[1] is not None)
    wc = max([len(n) for n in names] + [len(c) for _, v in rows if v for c in v])
    lines = [" " * w0 + "  " + "  ".join(n.ljust(wc) for n in names)]
    for label, vals in rows:
        if vals is None:
            lines.append("")
            lines.append(label)
        else:
            lines.append(label.ljust(w0) + "  " + "  ".join(v.ljust(wc) for v in vals))
    lines.append("")
    lines.append("Note: the paper could not reach PEEK's rho_s,real = 0.29 g/cm^3 with mono-spheres "
                 "(lowest simulated 0.44 g/cm^3 at w_jkr = 4 mJ/m^2, mu_r = mu_s).")
    lines.append(f"source: {ps[0].source if ps else '?'}")
    return "\n".join(line.rstrip() for line in lines)


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(prog="python -m dem.powders",
                                 description="Print the paper's powder data (Tables 1-5).")
    ap.add_argument("--path", help="folder with the table*.csv files "
                                   f"(default: ${ENV_VAR}/powders or <repo>/datasets/powders)")
    args = ap.parse_args(argv)
    try:
        print(format_table(load_powders(args.path)))
    except DemInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
