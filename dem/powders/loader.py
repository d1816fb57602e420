"""Loading: the five tables read, cross-checked and joined into one :class:`Powder` per row
of Table 5, with the particle-wall coefficients of section 3.2 derived from Tables 2-3.

Locating the data: ``$PIDIM_DATASETS/powders`` when the environment variable ``PIDIM_DATASETS``
is set, otherwise ``<source tree>/datasets/powders`` (three levels above this file, which holds
for the editable install ``pip install -e .``).
"""

import os
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType

from ..materials import Material
from ..psd import LogNormalPSD
from .errors import PowderDataError
from .reader import Row, read_table
from .records import Measurement, Powder
from .schema import FILES, OPTIONAL, ORDERED

ENV_VAR = "PIDIM_DATASETS"

#: Section 3.2: friction measured on the rough Al2O3 substrate (Rz 17.4 um) is divided by 2.37
#: before it is used in DEM (0.45 / 0.19: the AlSi10Mg/Al2O3 pair measured both ways round).
AL2O3_SUBSTRATE_CORRECTION = 1.0 / 2.37
ROUGH_SUBSTRATE = "Al2O3"


def datasets_dir() -> Path:
    """The folder holding the powder CSVs (see the module docstring)."""
    env = os.environ.get(ENV_VAR)
    if env:
        p = Path(env).expanduser() / "powders"
        if not p.is_dir():
            raise PowderDataError(
                f"{ENV_VAR}={env!r} is set but {p} is not a folder; point {ENV_VAR} at the "
                f"repository's datasets/ folder (the one that holds powders/)"
            )
        return p
    p = Path(__file__).resolve().parents[2] / "datasets" / "powders"
    if not p.is_dir():
        raise PowderDataError(
            f"powder data not found at {p}: dem.powders reads the CSVs from the source tree's "
            f"datasets/powders/ (editable install). Set {ENV_VAR} to the folder that holds "
            f"powders/, or pass path= to load_powders()"
        )
    return p


def _by(rows: list[Row], fname: str, path: Path, *keys: str) -> dict:
    out = {}
    for r in rows:
        k = tuple(r[c] for c in keys) if len(keys) > 1 else r[keys[0]]
        if k in out:
            raise PowderDataError(
                f"{fname} line {r['_line']}: duplicate {keys} = {k!r} (file {path / fname})"
            )
        out[k] = r
    return out


def _load(folder: str | Path) -> dict[str, Powder]:
    folder = Path(folder)
    if not folder.is_dir():
        raise PowderDataError(f"powder data folder {folder} does not exist")
    t = {f: read_table(folder / f, FILES[f], OPTIONAL.get(f, ())) for f in FILES}
    t1 = _by(t["table1_psd.csv"], "table1_psd.csv", folder, "powder")
    t2 = _by(
        t["table2_sliding_friction.csv"],
        "table2_sliding_friction.csv",
        folder,
        "powder",
        "substrate",
    )
    t3 = _by(t["table3_restitution.csv"], "table3_restitution.csv", folder, "powder", "substrate")
    t4 = _by(t["table4_targets.csv"], "table4_targets.csv", folder, "powder")
    t5 = _by(t["table5_simulation.csv"], "table5_simulation.csv", folder, "powder")

    for fname, lo, hi, strict in ORDERED:
        for r in t[fname]:
            if not (r[lo] < r[hi] if strict else r[lo] <= r[hi]):
                raise PowderDataError(
                    f"{fname} line {r['_line']} ({r['powder']}): columns {lo!r} = {r[lo]:g} "
                    f"and {hi!r} = {r[hi]:g} (SI): allowed {lo} {'<' if strict else '<='} "
                    f"{hi} (file {folder / fname})"
                )

    names = list(t5)
    for fname, table in (("table1_psd.csv", t1), ("table4_targets.csv", t4)):
        missing = [n for n in names if n not in table]
        if missing:
            raise PowderDataError(
                f"{fname}: no row for powder(s) {missing} of "
                f"table5_simulation.csv (file {folder / fname})"
            )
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
                raise PowderDataError(
                    f"table2_sliding_friction.csv: no row for powder {n!r} "
                    f"on substrate {s!r} (leave the value empty if it was "
                    f"not measured) (file {folder})"
                )
            rz[s] = row2["substrate_Rz"]
            if row2["mu_s_real"] is None:
                fr[s] = wmu[s] = None
            else:
                fr[s] = Measurement(
                    row2["mu_s_real"],
                    row2["mu_s_real_U95"] or 0.0,
                    row2["k"] or float("nan"),
                    row2["p"] or float("nan"),
                    "",
                )
                wmu[s] = row2["mu_s_real"] * (
                    AL2O3_SUBSTRATE_CORRECTION if s == ROUGH_SUBSTRATE else 1.0
                )
            for a, b in ((n, s), (s, n)):
                if (a, b) not in t3:
                    raise PowderDataError(
                        f"table3_restitution.csv: no row for the {a} sphere "
                        f"on the {b} substrate (file {folder})"
                    )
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
            angle_of_repose=Measurement(
                r4["alpha_s_real"], r4["alpha_s_real_U95"], r4["alpha_s_real_k"], r4["p"], "deg"
            ),
            bulk_density=Measurement(
                r4["rho_s_real"], r4["rho_s_real_U95"], r4["rho_s_real_k"], r4["p"], "kg/m^3"
            ),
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
def _load_cached(folder: str) -> dict[str, Powder]:
    return _load(folder)


def load_powders(path: str | Path | None = None) -> dict[str, Powder]:
    """All powders as ``{name: Powder}``, read and checked from ``path`` (a folder holding the
    ``table*.csv`` files; default :func:`datasets_dir`)."""
    folder = Path(path) if path is not None else datasets_dir()
    return dict(_load(folder))


def powder(name: str, path: str | Path | None = None) -> Powder:
    """One :class:`Powder` by name (``"AlSi10Mg"``, ``"Al2O3"``, ``"PEEK"``), cached per
    folder."""
    folder = Path(path) if path is not None else datasets_dir()
    allp = _load_cached(str(folder.resolve()))
    try:
        return allp[name]
    except KeyError:
        raise PowderDataError(
            f"unknown powder {name!r}; known: {sorted(allp)} (from {folder})"
        ) from None
