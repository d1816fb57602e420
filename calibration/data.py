"""A calibration's inputs: the sweep rows of one powder at one fidelity, and its targets.

The rows come from the datasets of :mod:`dem.sweep` (schema: :data:`dem.dataset.SCHEMA`),
the shipped ones in ``datasets/generated/<material>-<fidelity>.csv`` or a user's own file.
Only rows whose measurement passed its validity checks (``status == "ok"``) are used. The
material's constants (mu_s, c_res, E_sim, rho, A_ref) are read from the rows themselves, so
a user's dataset of another powder works without code changes.
"""

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from dem.dataset import read_dataset

#: where the shipped sweep datasets live
GENERATED = Path(__file__).resolve().parent.parent / "datasets" / "generated"

#: fewest valid rows per scene a surrogate is fitted to
MIN_ROWS = 6

#: fewest valid rows per scene of a finer level that a two-level surrogate corrects with
MIN_FINE_ROWS = 3

#: the constants a calibration takes from the dataset, each single-valued
CONSTANTS = ("mu_s", "c_res", "e_sim", "rho", "a_ref", "nu")

#: the two scenes, and the target each one measures
SCENES = ("repose", "bulk-density")
TARGET_OF = {"repose": "alpha_s", "bulk-density": "rho_s"}


class CalibrationError(ValueError):
    """A calibration cannot be made from these inputs (the message says why)."""


@dataclass(frozen=True)
class Target:
    """The measured angle of repose [deg] and bulk density [kg/m^3], each with the
    half-width of its ``confidence`` interval (Table 4 gives 95 % intervals)."""

    alpha_s_deg: float
    alpha_s_pm: float
    rho_s: float
    rho_s_pm: float
    confidence: float = 0.95

    def __post_init__(self):
        checks = (
            ("alpha-s", self.alpha_s_deg, "0 < alpha-s < 90 [deg]", 0 < self.alpha_s_deg < 90),
            ("rho-s", self.rho_s, "rho-s > 0 [kg/m^3]", self.rho_s > 0),
            (
                "alpha-s-pm",
                self.alpha_s_pm,
                "0 <= alpha-s-pm < 90 [deg]",
                0 <= self.alpha_s_pm < 90,
            ),
            ("rho-s-pm", self.rho_s_pm, "rho-s-pm >= 0 [kg/m^3]", self.rho_s_pm >= 0),
        )
        for name, value, allowed, ok in checks:
            if not (math.isfinite(value) and ok):
                raise CalibrationError(f"--{name} = {value!r} is out of range: allowed {allowed}")

    @classmethod
    def of(cls, material):
        """Table 4's targets of a shipped powder."""
        from dem.powders import powder

        p = powder(material)
        return cls(
            p.angle_of_repose.value,
            p.angle_of_repose.u95,
            p.bulk_density.value,
            p.bulk_density.u95,
            p.angle_of_repose.p,
        )


@dataclass
class CalibrationData:
    """The valid rows of one powder at one fidelity.

    Attributes:
        material: powder name.
        fidelity: the level the calibration predicts at (``quick``, ``half``, ...).
        rows: every row read (all statuses, all fidelities).
        sources: the files read.
        cheap: a cheaper level whose many rows a two-level surrogate
            (:class:`pidim.TwoFidelity`) corrects with the few rows of ``fidelity``, or
            None for one level.
        scenes: the scenes with enough valid rows for a surrogate: both, or one when the
            other's measurements failed (then only its target can be met, at a chosen
            mu_r).
    """

    material: str
    fidelity: str
    rows: pd.DataFrame
    sources: list = field(default_factory=list)
    cheap: str = None
    scenes: tuple = SCENES

    def valid(self, level):
        r = self.rows
        return r[(r["status"] == "ok") & (r["fidelity"] == level)]

    @property
    def used(self):
        """Valid rows at the chosen fidelity (and at the cheap level, for two levels)."""
        levels = [self.fidelity] + ([self.cheap] if self.cheap else [])
        r = self.rows
        return r[(r["status"] == "ok") & r["fidelity"].isin(levels)]

    @property
    def base(self):
        """The level with the most rows: the cheap one when there are two."""
        return self.cheap or self.fidelity

    def scene(self, name, level=None):
        """Valid rows of one scene (``repose`` or ``bulk-density``) at ``level`` (default:
        every level used)."""
        u = self.used if level is None else self.valid(level)
        return u[u["scene"] == name]

    def level_of(self, frame):
        """0 for rows of the cheap level, 1 for the calibrated one (two-level surrogates)."""
        return (frame["fidelity"] == self.fidelity).astype(float).to_numpy()

    @property
    def repose(self):
        """Valid repose rows of every level used, with ``tan_alpha_s``."""
        out = self.scene("repose").copy()
        out["tan_alpha_s"] = np.tan(np.radians(out["alpha_s_deg"]))
        return out[out["tan_alpha_s"] > 0]

    @property
    def cup(self):
        return self.scene("bulk-density")

    def constants(self):
        """The powder's constants from the rows (each must have a single value)."""
        u = self.used
        out = {}
        for col in CONSTANTS:
            values = np.unique(u[col].to_numpy(float))
            if len(values) != 1 or not np.isclose(values.min(), values.max(), rtol=1e-9):
                raise CalibrationError(
                    f"column {col} takes {len(values)} values in the {self.fidelity} rows of "
                    f"{self.material}; a calibration needs one powder at one {col}"
                )
            out[col] = float(values[0])
        return out

    def pairs(self):
        """Repose and cup rows of the same design point and seed side by side, at the base
        level: the table of (mu_r, w_jkr, tan_alpha_s, rho_s) on which the Π groups are
        evaluated."""
        rep = self.repose[self.repose["fidelity"] == self.base]
        a = rep[["point", "mu_r", "w_jkr", "tan_alpha_s", "alpha_s_deg"]]
        b = self.scene("bulk-density", self.base)[
            ["point", "rho_s", "mu_s", "c_res", "e_sim", "rho", "a_ref"]
        ]
        return a.merge(b, on="point", how="inner")

    def box(self):
        """The (mu_r, w_jkr) box the valid base-level rows of the scenes used cover."""
        u = pd.concat([self.scene(s, self.base) for s in self.scenes])
        return (
            (float(u["mu_r"].min()), float(u["mu_r"].max())),
            (float(u["w_jkr"].min()), float(u["w_jkr"].max())),
        )

    def missing(self):
        """Why a scene is not used, e.g. ``"0 valid of 36 repose rows (36 no_heap)"``, for
        each scene left out; empty when both are used."""
        out = {}
        for scene in SCENES:
            if scene in self.scenes:
                continue
            r = self.rows[(self.rows["scene"] == scene) & (self.rows["fidelity"] == self.base)]
            kinds = r["status"].value_counts()
            what = ", ".join(f"{n} {k}" for k, n in kinds.items()) or "none run"
            out[scene] = (
                f"{int((r['status'] == 'ok').sum())} valid of {len(r)} {scene} rows at "
                f"fidelity {self.base!r} ({what})"
            )
        return out

    def counts(self):
        """Rows per scene and status (a readable table)."""
        r = self.rows[self.rows["fidelity"] == self.fidelity]
        return r.groupby(["scene", "status"]).size().rename("rows").reset_index()

    def models(self):
        """The contact sub-models the rows were run with (one each)."""
        out = {}
        for col in ("rolling", "cohesion"):
            values = sorted(set(self.used[col].astype(str)) - {""})
            out[col] = ", ".join(values) or "unknown"
        return out


def default_files(material):
    """The shipped datasets of a powder: ``datasets/generated/<material>-*.csv``."""
    return sorted(GENERATED.glob(f"{material.lower()}-*.csv"))


def load(material=None, data=None, fidelity=None):
    """Read the rows of a calibration.

    Args:
        material: powder name; with ``data`` None, its shipped datasets are read.
        data: a dataset file or a list of files (a user's own, in the sweep schema).
        fidelity: the level to calibrate at; default the finest level (largest size ratio)
            that has at least :data:`MIN_ROWS` valid rows in each scene.

    When no level has enough valid rows of both scenes but one has enough of one scene
    (heaps that all failed their validity check, say), the calibration uses that scene
    alone (``scenes``): its target can then be met at a chosen mu_r only.
    """
    files = [Path(f) for f in ([data] if isinstance(data, (str, Path)) else data or [])]
    if not files:
        if material is None:
            raise CalibrationError("name a material or give --data FILE")
        files = default_files(material)
        if not files:
            raise CalibrationError(
                f"no dataset for {material} in {GENERATED}; run "
                f"`python datasets/regenerate.py {material.lower()}-quick` "
                "or give --data FILE"
            )
    frames = [read_dataset(f) for f in files]
    rows = pd.concat(frames, ignore_index=True)
    materials = sorted(set(rows["material"]))
    if material is None:
        if len(materials) != 1:
            raise CalibrationError(
                f"the data hold several materials ({', '.join(materials)}); name one"
            )
        material = materials[0]
    rows = rows[rows["material"] == material]
    if rows.empty:
        raise CalibrationError(
            f"no rows of {material} in {', '.join(map(str, files))} "
            f"(materials there: {', '.join(materials)})"
        )
    rows = rows.drop_duplicates("key", keep="last").reset_index(drop=True)
    error = None
    for scenes in (SCENES, ("bulk-density",), ("repose",)):
        try:
            fidelity_, cheap = _levels(rows, scenes, fidelity)
        except CalibrationError as exc:
            error = error or exc  # the message of the two-scene attempt
            continue
        return CalibrationData(
            material, fidelity_, rows, [str(f) for f in files], cheap, tuple(scenes)
        )
    raise error


def _levels(rows, scenes=SCENES, fidelity=None):
    """``(fidelity, cheap)``: the finest level (or the one asked) with :data:`MIN_ROWS`
    valid rows of each of ``scenes``; or, when a finer level has at least
    :data:`MIN_FINE_ROWS` of each, that level corrected from the former (two levels)."""
    ok = rows[rows["status"] == "ok"]
    full, fine = [], []
    for level, g in ok.groupby("fidelity"):
        n = g.groupby("scene").size()
        least = min(n.get(s, 0) for s in scenes)
        ratio = float(g["size_ratio"].median())
        if least >= MIN_ROWS:
            full.append((ratio, level))
        if least >= MIN_FINE_ROWS:
            fine.append((ratio, level))
    counts = ok.groupby(["fidelity", "scene"]).size().to_dict()
    if fidelity is not None:
        if fidelity not in [lv for _, lv in full]:
            raise CalibrationError(
                f"fidelity {fidelity!r} has fewer than {MIN_ROWS} valid rows of each scene "
                f"(valid rows per level and scene: {counts}); a surrogate needs at least "
                f"{MIN_ROWS}: run more of the sweep"
            )
        return fidelity, None
    if not full:
        raise CalibrationError(
            f"no fidelity level has {MIN_ROWS} valid rows of each scene yet "
            f"(valid rows per level and scene: {counts})"
        )
    base = max(full)
    finer = [f for f in fine if f[0] > base[0]]
    return (max(finer)[1], base[1]) if finer else (base[1], None)
