#!/usr/bin/env python
"""Regenerate or check the powder tables in ``datasets/powders/``.

Source: Girnth et al. (2024), "dimensionless DEM" paper
(Progress in Additive Manufacturing, CC BY 4.0; see ``docs/physics.md``),
Tables 1-5. The figures below were typed in from the paper; every CSV in ``powders/`` is
written from them by this script and nothing else.

Usage::

    python datasets/make_tables.py           # (re)write datasets/powders/*.csv
    python datasets/make_tables.py --check   # exit 1 if the CSVs on disk differ from the
                                             # transcription or a consistency check fails

Numbers are kept as the strings printed in the paper (no float round trip), so a CSV cell is
exactly the printed figure; the loader (``dem/powders/``) parses units and ranges.

Conventions (see ``datasets/README.md``):

* all sizes are particle *diameters*; ``gsd`` (the paper's sigma) is a geometric standard
  deviation and dimensionless, although the paper prints it in um (Table 1) or m (Table 5);
* ``U95`` is the expanded uncertainty printed after the +-, ``k`` the coverage factor and
  ``p`` the confidence level;
* ``[-]`` marks a dimensionless column.

The script depends only on the standard library, so it runs without the package installed.
"""

import argparse
import csv
import io
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
OUT = HERE / "powders"

POWDERS = ("AlSi10Mg", "Al2O3", "PEEK")

# ---------------------------------------------------------------------------------------
# Table 1: size distributions (mass- and number-specific log-normal, particle diameters)
# ---------------------------------------------------------------------------------------
TABLE1_HEADER = ["powder", "median_m [um]", "gsd_m [-]", "median_N [um]", "gsd_N [-]"]
TABLE1 = [
    ["AlSi10Mg", "35.33", "1.26", "33.95", "1.23"],
    ["Al2O3", "46.79", "1.28", "42.75", "1.24"],
    ["PEEK", "50", "1.22", "47.71", "1.20"],
]

# ---------------------------------------------------------------------------------------
# Table 2: sliding friction mu_s,real, powder (coated sliding body) on substrate plate,
# inclination test; substrate roughness Rz by LSM. k = 2.78, p = 95 % throughout.
# PEEK powder on the Al2O3 substrate is blank in the paper.
# ---------------------------------------------------------------------------------------
TABLE2_HEADER = [
    "powder",
    "substrate",
    "substrate_Rz [um]",
    "mu_s_real [-]",
    "mu_s_real_U95 [-]",
    "k [-]",
    "p [percent]",
    "note",
]
RZ = {"AlSi10Mg": "3.4", "Al2O3": "17.4", "PEEK": "4.1"}
_MU = {  # (powder, substrate): (value, U95)
    ("AlSi10Mg", "AlSi10Mg"): ("0.20", "0.0179"),
    ("AlSi10Mg", "Al2O3"): ("0.45", "0.1493"),
    ("AlSi10Mg", "PEEK"): ("0.26", "0.0025"),
    ("Al2O3", "AlSi10Mg"): ("0.19", "0.0078"),
    ("Al2O3", "Al2O3"): ("0.33", "0.0040"),
    ("Al2O3", "PEEK"): ("0.17", "0.0080"),
    ("PEEK", "AlSi10Mg"): ("0.26", "0.0050"),
    ("PEEK", "PEEK"): ("0.52", "0.0300"),
}
TABLE2 = []
for _p in POWDERS:
    for _s in POWDERS:
        if (_p, _s) in _MU:
            _v, _u = _MU[(_p, _s)]
            TABLE2.append([_p, _s, RZ[_s], _v, _u, "2.78", "95", ""])
        else:
            TABLE2.append([_p, _s, RZ[_s], "", "", "", "", "not reported in the paper"])

# ---------------------------------------------------------------------------------------
# Table 3: restitution c_res,real, sphere dropped from 100 mm onto a substrate plate.
# The paper's sphere of "comparable material" for AlSi10Mg is an Al sphere.
# k = 2.78, p = 95 % throughout.
# ---------------------------------------------------------------------------------------
TABLE3_HEADER = [
    "sphere",
    "powder",
    "sphere_diameter [mm]",
    "drop_height [mm]",
    "substrate",
    "c_res_real [-]",
    "c_res_real_U95 [-]",
    "k [-]",
    "p [percent]",
]
_SPHERE = {"AlSi10Mg": ("Al", "3.18"), "Al2O3": ("Al2O3", "3.00"), "PEEK": ("PEEK", "3.00")}
_CRES = {  # (sphere's powder, substrate): (value, U95)
    ("AlSi10Mg", "AlSi10Mg"): ("0.54", "0.006"),
    ("AlSi10Mg", "Al2O3"): ("0.42", "0.010"),
    ("AlSi10Mg", "PEEK"): ("0.80", "0.024"),
    ("Al2O3", "AlSi10Mg"): ("0.54", "0.009"),
    ("Al2O3", "Al2O3"): ("0.84", "0.024"),
    ("Al2O3", "PEEK"): ("0.78", "0.028"),
    ("PEEK", "AlSi10Mg"): ("0.97", "0.015"),
    ("PEEK", "Al2O3"): ("0.91", "0.006"),
    ("PEEK", "PEEK"): ("0.84", "0.022"),
}
TABLE3 = [
    [_SPHERE[_p][0], _p, _SPHERE[_p][1], "100", _s, *_CRES[(_p, _s)], "2.78", "95"]
    for _p in POWDERS
    for _s in POWDERS
]

# ---------------------------------------------------------------------------------------
# Table 4: measured angle of repose (k = 2.26) and bulk density (k = 2.78), p = 95 %.
# ---------------------------------------------------------------------------------------
TABLE4_HEADER = [
    "powder",
    "alpha_s_real [deg]",
    "alpha_s_real_U95 [deg]",
    "alpha_s_real_k [-]",
    "rho_s_real [g/cm^3]",
    "rho_s_real_U95 [g/cm^3]",
    "rho_s_real_k [-]",
    "p [percent]",
]
TABLE4 = [
    ["AlSi10Mg", "60.73", "4.62", "2.26", "1.33", "0.012", "2.78", "95"],
    ["Al2O3", "61.96", "6.12", "2.26", "1.95", "0.016", "2.78", "95"],
    ["PEEK", "70.09", "5.62", "2.26", "0.29", "0.0035", "2.78", "95"],
]

# ---------------------------------------------------------------------------------------
# Table 5: DEM simulation parameters. E_sim spans 0.01-100 % of E_real, so E_real is the
# upper end of the printed range. T_sim spans T_r(E_real) .. T_r(1e-4 E_real).
# AlSi10Mg was simulated with mu_s = 0.2 and 0.4 (the second value in mu_s_sim_alt).
# gsd_N is printed with unit m (x1e-6) in Table 5; it is dimensionless.
# ---------------------------------------------------------------------------------------
TABLE5_HEADER = [
    "powder",
    "E_real [Pa]",
    "E_sim_min [Pa]",
    "E_sim_max [Pa]",
    "nu [-]",
    "rho [kg/m^3]",
    "w_jkr_min [J/m^2]",
    "w_jkr_max [J/m^2]",
    "A_refN [m^2]",
    "median_N [um]",
    "gsd_N [-]",
    "c_low [um]",
    "c_high [um]",
    "mu_s_sim [-]",
    "mu_s_sim_alt [-]",
    "mu_r_min [-]",
    "mu_r_max [-]",
    "c_res_sim [-]",
    "T_sim_min [s]",
    "T_sim_max [s]",
]
TABLE5 = [
    [
        "AlSi10Mg",
        "75e9",
        "75e5",
        "75e9",
        "0.33",
        "2670",
        "5e-4",
        "3.5e-3",
        "3.27e-9",
        "33.95",
        "1.23",
        "20",
        "60",
        "0.2",
        "0.4",
        "0.02",
        "0.12",
        "0.54",
        "1.04e-8",
        "1.04e-6",
    ],
    [
        "Al2O3",
        "390e9",
        "39e6",
        "39e10",
        "0.225",
        "3970",
        "5e-4",
        "2e-2",
        "6.14e-9",
        "42.75",
        "1.24",
        "25",
        "80",
        "0.14",
        "",
        "0.014",
        "0.14",
        "0.84",
        "6.79e-9",
        "6.79e-7",
    ],
    [
        "PEEK",
        "3.7e9",
        "37e4",
        "37e8",
        "0.36",
        "1300",
        "5e-4",
        "4e-3",
        "7.46e-9",
        "47.71",
        "1.20",
        "30",
        "80",
        "0.52",
        "",
        "0.26",
        "0.52",
        "0.84",
        "4.93e-8",
        "4.93e-6",
    ],
]

TABLES = {
    "table1_psd.csv": (TABLE1_HEADER, TABLE1),
    "table2_sliding_friction.csv": (TABLE2_HEADER, TABLE2),
    "table3_restitution.csv": (TABLE3_HEADER, TABLE3),
    "table4_targets.csv": (TABLE4_HEADER, TABLE4),
    "table5_simulation.csv": (TABLE5_HEADER, TABLE5),
}

# Section 3.2: friction measured on the rough Al2O3 substrate is divided by 2.37
# (0.45 / 0.19, the AlSi10Mg/Al2O3 pair measured both ways round) before use in DEM.
AL2O3_SUBSTRATE_CORRECTION = 1.0 / 2.37


def render(header, rows):
    """CSV text of one table (LF line ends, minimal quoting)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def consistency_errors():
    """Cross-table checks of the transcription; a list of messages (empty when all hold)."""
    err = []
    t1 = {r[0]: r for r in TABLE1}
    t5 = {r[0]: dict(zip(TABLE5_HEADER, r)) for r in TABLE5}
    mu = {(r[0], r[1]): r[3] for r in TABLE2}
    cr = {(r[1], r[4]): r[5] for r in TABLE3}
    for name in POWDERS:
        row = t5[name]
        f = {k: float(v) for k, v in row.items() if k != "powder" and v != ""}
        # Tables 1 and 5 give the same number-based PSD.
        if (t1[name][3], t1[name][4]) != (row["median_N [um]"], row["gsd_N [-]"]):
            err.append(f"{name}: Table 1 and Table 5 number-based PSD differ")
        # E_sim range = 1e-4 .. 1 E_real.
        if not math.isclose(
            f["E_sim_max [Pa]"], f["E_real [Pa]"], rel_tol=1e-12
        ) or not math.isclose(f["E_sim_min [Pa]"], 1e-4 * f["E_real [Pa]"], rel_tol=1e-12):
            err.append(f"{name}: E_sim range is not 0.01-100 % of E_real")
        # T_sim range = T_r(E_real) .. T_r(1e-4 E_real), eq. 22 with r_min = c_low / 2.
        g = f["E_real [Pa]"] / (2.0 * (1.0 + f["nu [-]"]))
        r_min = 0.5 * f["c_low [um]"] * 1e-6
        t_r = math.pi * r_min * math.sqrt(f["rho [kg/m^3]"] / g) / (0.163 * f["nu [-]"] + 0.8766)
        if not math.isclose(t_r, f["T_sim_min [s]"], rel_tol=0.01):
            err.append(
                f"{name}: eq. 22 gives T_r = {t_r:.3e} s, Table 5 T_sim_min "
                f"{f['T_sim_min [s]']:.3e} s"
            )
        if not math.isclose(f["T_sim_max [s]"], 100.0 * f["T_sim_min [s]"], rel_tol=1e-9):
            err.append(f"{name}: T_sim_max is not T_r at E_sim = 1e-4 E_real")
        # mu_s,sim = Table 2 diagonal, corrected on the Al2O3 substrate.
        m = float(mu[(name, name)])
        if name == "Al2O3":
            m *= AL2O3_SUBSTRATE_CORRECTION
        if not math.isclose(round(m, 2), f["mu_s_sim [-]"], abs_tol=1e-9):
            err.append(f"{name}: mu_s_sim {f['mu_s_sim [-]']} is not Table 2 ({m:.3f})")
        # c_res,sim = Table 3 diagonal (same material sphere and substrate).
        if float(cr[(name, name)]) != f["c_res_sim [-]"]:
            err.append(
                f"{name}: c_res_sim {f['c_res_sim [-]']} is not Table 3 ({cr[(name, name)]})"
            )
    for header, rows in TABLES.values():
        for r in rows:
            if len(r) != len(header):
                err.append(f"row {r[:2]} has {len(r)} cells, header {len(header)}")
    return err


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--check",
        action="store_true",
        help="compare the CSVs on disk with the transcription; write nothing",
    )
    ap.add_argument("--out", type=Path, default=OUT, help="output folder (default: %(default)s)")
    args = ap.parse_args(argv)

    problems = consistency_errors()
    for p in problems:
        print(f"consistency: {p}", file=sys.stderr)
    if args.check:
        for fname, (header, rows) in TABLES.items():
            path = args.out / fname
            want = render(header, rows)
            if not path.is_file():
                problems.append(f"{path}: missing")
            elif path.read_text(encoding="utf-8") != want:
                problems.append(
                    f"{path}: differs from the transcription in make_tables.py "
                    f"(rerun `python datasets/make_tables.py`)"
                )
        extra = sorted(p.name for p in args.out.glob("*.csv") if p.name not in TABLES)
        problems += [f"{args.out / e}: not written by make_tables.py" for e in extra]
        for p in problems:
            print(p, file=sys.stderr)
        if not problems:
            print(f"ok: {len(TABLES)} tables in {args.out} match the transcription")
        return 1 if problems else 0
    if problems:
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    for fname, (header, rows) in TABLES.items():
        (args.out / fname).write_text(render(header, rows), encoding="utf-8")
        print(f"wrote {args.out / fname}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
