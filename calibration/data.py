"""A calibration's inputs: the sweep rows of one powder, each scene at its fidelity level,
and its targets.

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


def describe_levels(levels):
    """The levels of a calibration in words: ``"fidelity 'quick'"`` when every scene has the
    same one, else each scene's, e.g. ``"repose: fidelity 'quick'; bulk-density: fidelity
    'half' (two levels: the 'quick' rows corrected by the 'half' ones)"``.

    ``levels`` maps each scene used to ``(fidelity, cheap)`` (``cheap`` None for one level).
    """

    def one(fine, cheap):
        if not cheap:
            return f"fidelity {fine!r}"
        return f"fidelity {fine!r} (two levels: the {cheap!r} rows corrected by the {fine!r} ones)"

    pairs = {tuple(v) for v in levels.values()}
    if len(pairs) == 1:
        return one(*pairs.pop())
    return "; ".join(f"{s}: {one(*levels[s])}" for s in SCENES if s in levels)


@dataclass
class CalibrationData:
    """The valid rows of one powder, each scene at its own fidelity level.

    Attributes:
        material: powder name.
        rows: every row read (all statuses, all fidelities).
        levels: scene -> ``(fidelity, cheap)`` for each scene with enough valid rows for a
            surrogate: ``fidelity`` is the level the scene's surrogate predicts at
            (``quick``, ``half``, ...), ``cheap`` a cheaper level whose many rows a
            two-level surrogate (:class:`pidim.TwoFidelity`) corrects with the few rows of
            ``fidelity``, or None for one level. The scenes may differ: half-size cups
            (minutes) corrected from quick ones beside quick heaps alone (a half heap takes
            hours). A scene whose measurements all failed is absent.
        sources: the files read.
    """

    material: str
    rows: pd.DataFrame
    levels: dict
    sources: list = field(default_factory=list)

    @property
    def scenes(self):
        """The scenes used: both, or one when the other's measurements failed (then only
        its target can be met, at a chosen mu_r)."""
        return tuple(s for s in SCENES if s in self.levels)

    def fidelity_of(self, scene):
        """The level ``scene`` is calibrated (and rerun) at. For a scene not used, the level
        its failed rows are reported at: the first of the used scenes' levels where it has
        rows, else the level with most of its rows."""
        if scene in self.levels:
            return self.levels[scene][0]
        used = [lv for s in self.scenes for lv in self.levels[s] if lv]
        have = self.rows.loc[self.rows["scene"] == scene, "fidelity"].value_counts()
        return next((lv for lv in used if lv in have.index), None) or (
            have.index[0] if len(have) else used[0]
        )

    def cheap_of(self, scene):
        """The cheap level of a two-level ``scene``, else None."""
        return self.levels.get(scene, (None, None))[1]

    def base_of(self, scene):
        """The level of ``scene`` with the most rows: the cheap one when there are two."""
        return self.cheap_of(scene) or self.fidelity_of(scene)

    def levels_of(self, scene):
        """The levels whose rows ``scene`` uses (one, or fine and cheap)."""
        return [lv for lv in (self.fidelity_of(scene), self.cheap_of(scene)) if lv]

    def describe_levels(self):
        """Each scene's level in words (:func:`describe_levels`)."""
        return describe_levels(self.levels)

    def valid(self, level):
        r = self.rows
        return r[(r["status"] == "ok") & (r["fidelity"] == level)]

    def at_levels(self):
        """Every row (all statuses) of each scene at its levels, a scene not used at the
        level of :meth:`fidelity_of`."""
        r = self.rows
        keep = np.zeros(len(r), bool)
        for s in SCENES:
            keep |= ((r["scene"] == s) & r["fidelity"].isin(self.levels_of(s))).to_numpy()
        return r[keep]

    @property
    def used(self):
        """Valid rows of each scene used, at its levels."""
        u = self.at_levels()
        return u[(u["status"] == "ok") & u["scene"].isin(self.scenes)]

    def scene(self, name, level=None):
        """Valid rows of one scene (``repose`` or ``bulk-density``) at ``level`` (default:
        the scene's levels)."""
        u = self.used if level is None else self.valid(level)
        return u[u["scene"] == name]

    def level_of(self, frame):
        """0 for rows of their scene's cheap level, 1 for its calibrated one (two-level
        surrogates)."""
        fine = frame["scene"].map({s: self.fidelity_of(s) for s in SCENES})
        return (frame["fidelity"] == fine).astype(float).to_numpy()

    @property
    def repose(self):
        """Valid repose rows of the levels used, with ``tan_alpha_s``."""
        return _with_tan(self.scene("repose"))

    @property
    def cup(self):
        return self.scene("bulk-density")

    def constants(self):
        """The powder's constants from the rows used (each must have a single value)."""
        u = self.used
        out = {}
        for col in CONSTANTS:
            values = np.unique(u[col].to_numpy(float))
            if len(values) != 1 or not np.isclose(values.min(), values.max(), rtol=1e-9):
                raise CalibrationError(
                    f"column {col} takes {len(values)} values in the rows of {self.material} "
                    f"used ({self.describe_levels()}); a calibration needs one powder at one "
                    f"{col}"
                )
            out[col] = float(values[0])
        return out

    def pair_level(self):
        """The level of :meth:`pairs`: the scenes' common base level; when their bases
        differ (heaps at quick alone beside cups at half, say), the level of either scene's
        surrogate at which both scenes have the most valid rows of the same points; None
        with one scene, or no such level."""
        if len(self.scenes) < 2:
            return None
        if self.base_of("repose") == self.base_of("bulk-density"):
            return self.base_of("repose")
        shared = dict.fromkeys(self.levels_of("repose") + self.levels_of("bulk-density"))
        n, level = max((len(self._pairs_at(lv)), lv) for lv in shared)
        return level if n else None

    def _pairs_at(self, level):
        rep = _with_tan(self.scene("repose", level))
        a = rep[["point", "mu_r", "w_jkr", "tan_alpha_s", "alpha_s_deg"]]
        b = self.scene("bulk-density", level)[
            ["point", "rho_s", "mu_s", "c_res", "e_sim", "rho", "a_ref"]
        ]
        return a.merge(b, on="point", how="inner")

    def pairs(self):
        """Repose and cup rows of the same design point and seed side by side: the table of
        (mu_r, w_jkr, tan_alpha_s, rho_s) on which the Π groups are evaluated. The collapses
        need both scenes at the same point and level, so the rows are those of
        :meth:`pair_level`: the scenes' common base level, or, when their bases differ, the
        level both have the most pairs at (empty with one scene or no such level)."""
        level = self.pair_level()
        out = self._pairs_at(level)
        return out if level is not None else out.iloc[:0]

    def box(self):
        """The (mu_r, w_jkr) box the valid base-level rows of the scenes used cover (each
        scene at its own base level)."""
        u = pd.concat([self.scene(s, self.base_of(s)) for s in self.scenes])
        return (
            (float(u["mu_r"].min()), float(u["mu_r"].max())),
            (float(u["w_jkr"].min()), float(u["w_jkr"].max())),
        )

    def missing(self):
        """Why a scene is not used, e.g. ``"0 valid of 36 repose rows at fidelity 'quick'
        (36 no_heap)"`` (at the level of :meth:`fidelity_of`), for each scene left out;
        empty when both are used."""
        out = {}
        for scene in SCENES:
            if scene in self.scenes:
                continue
            level = self.fidelity_of(scene)
            r = self.rows[(self.rows["scene"] == scene) & (self.rows["fidelity"] == level)]
            kinds = r["status"].value_counts()
            what = ", ".join(f"{n} {k}" for k, n in kinds.items()) or "none run"
            out[scene] = (
                f"{int((r['status'] == 'ok').sum())} valid of {len(r)} {scene} rows at "
                f"fidelity {level!r} ({what})"
            )
        return out

    def counts(self):
        """Rows per scene, level and status, each scene at its levels (a readable table)."""
        r = self.at_levels()
        return r.groupby(["scene", "fidelity", "status"]).size().rename("rows").reset_index()

    def models(self):
        """The contact sub-models the rows were run with (one each)."""
        out = {}
        for col in ("rolling", "cohesion"):
            values = sorted(set(self.used[col].astype(str)) - {""})
            out[col] = ", ".join(values) or "unknown"
        return out


def _with_tan(frame):
    """Repose rows with ``tan_alpha_s`` (those with a positive angle)."""
    out = frame.copy()
    out["tan_alpha_s"] = np.tan(np.radians(out["alpha_s_deg"]))
    return out[out["tan_alpha_s"] > 0]


def default_files(material):
    """The shipped datasets of a powder: ``datasets/generated/<material>-*.csv``."""
    return sorted(GENERATED.glob(f"{material.lower()}-*.csv"))


def load(material=None, data=None, fidelity=None):
    """Read the rows of a calibration.

    Args:
        material: powder name; with ``data`` None, its shipped datasets are read.
        data: a dataset file or a list of files (a user's own, in the sweep schema).
        fidelity: one level to calibrate every scene at, single-level. Default: each scene
            its own (:func:`_levels`): the level with the most valid rows of that scene
            (at least :data:`MIN_ROWS`), corrected by the finest level with at least
            :data:`MIN_FINE_ROWS` where there is one (two levels).

    When one scene has too few valid rows at every level (heaps that all failed their
    validity check, say), the calibration uses the other scene alone (``scenes``): its
    target can then be met at a chosen mu_r only.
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
    levels = {}
    for scene in SCENES:
        level = _levels(rows, scene, fidelity)
        if level is not None:
            levels[scene] = level
    if not levels:
        counts = rows[rows["status"] == "ok"].groupby(["fidelity", "scene"]).size().to_dict()
        if fidelity is not None:
            raise CalibrationError(
                f"fidelity {fidelity!r} has fewer than {MIN_ROWS} valid rows of either scene "
                f"(valid rows per level and scene: {counts}); a surrogate needs at least "
                f"{MIN_ROWS}: run more of the sweep"
            )
        raise CalibrationError(
            f"no fidelity level has {MIN_ROWS} valid rows of either scene yet "
            f"(valid rows per level and scene: {counts})"
        )
    return CalibrationData(material, rows, levels, [str(f) for f in files])


def _levels(rows, scene, fidelity=None):
    """``(fidelity, cheap)`` of one scene. The base is the level (or the one asked,
    single-level) with the most valid rows of ``scene``, at least :data:`MIN_ROWS`: the
    level whose design covers the inputs. When a finer level has at least
    :data:`MIN_FINE_ROWS`, the finest such level corrects it (two levels): six half cups
    beside thirty-six quick ones make a two-level cup, not a six-point surrogate of its
    own on the six points' narrower box. Levels are ordered by their median size ratio
    (ties in rows go to the finer). None when no level (or not the one asked) has enough."""
    ok = rows[(rows["status"] == "ok") & (rows["scene"] == scene)]
    full, fine = [], []
    for level, g in ok.groupby("fidelity"):
        ratio = float(g["size_ratio"].median())
        if len(g) >= MIN_ROWS:
            full.append((len(g), ratio, level))
        if len(g) >= MIN_FINE_ROWS:
            fine.append((ratio, level))
    if fidelity is not None:
        return (fidelity, None) if fidelity in [lv for *_, lv in full] else None
    if not full:
        return None
    _, base_ratio, base = max(full)
    finer = [f for f in fine if f[0] > base_ratio]
    return (max(finer)[1], base) if finer else (base, None)
