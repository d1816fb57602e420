"""How far a calibration's fidelity level lies from more faithful scenes, where the engine's
fidelity studies (``datasets/studies/``, ``dem study fidelity``) measured it: stated beside
the result, not corrected (the size is corrected by :mod:`calibration.size` where the rows
give a size trend, and its item is then left out of the notes).

A calibration made on quick rows meets the targets with the quick scenes. The same w_jkr
in a full-size cup packs differently: the cup's wall layer (a shell about one particle
thick, of its own packing) is a larger share of a smaller cup. A stiffer E or a shorter step
moves the outputs too. The studies measure each knob at one (mu_r, w_jkr) point:

- **size**: the scale and coarse-graining rungs' trend in 1/size_ratio, read at the level's
  size ratio against its value at full size, k = 1 (:func:`dem.studies.report.size_trend`,
  :func:`~dem.studies.report.size_bias`). It is the fitted line's value, so it applies to a
  level of any size ratio; the study's own table compares each measured rung's mean, so at
  the quick size the two differ by the rung's scatter about the line (-11.4 ± 0.3 % here
  against -11.3 ± 0.6 % there);
- **E scale, time step, feed rate, settling speed**: when the level's knobs are the study's
  reference (the quick level), that rung's error against its ladder's most faithful rung
  (the stiffest E, the shortest step, the slowest feed (a multiple of the level's), the
  lowest settling speed that ran).

Biases are in per cent for rho_s and in degrees for alpha_s, each with its standard error
from the seed spread (none where a rung ran one seed).
"""

import math
from pathlib import Path

import numpy as np

from .data import GENERATED

#: the engine's fidelity studies
STUDIES = GENERATED.parent / "studies"

#: the knobs a level must share with a study's reference for its ladders' errors to apply
LEVEL_KNOBS = ("scale", "coarse_graining", "e_scale", "dt_fraction")

#: the ladders whose reference-rung error is reported
LADDER_KNOBS = ("e_scale", "dt_fraction", "feed_rate", "settle_speed")


def fidelity_biases(material: str, scene: str, level, folder=STUDIES) -> list[dict]:
    """One dict per (mu_r, w_jkr) point of ``material``'s study of ``scene``: the point,
    the study's file and ``items``, each (against, bias, se): how far a scene of the level
    whose rows are ``level`` lies from a more faithful one. Empty without a study."""
    from dem.dataset import read_dataset
    from dem.studies.fidelity import reference_settings, study_path

    path = Path(study_path(material, scene, folder))
    if not path.exists():
        return []
    frame = read_dataset(path, check=False)
    knobs = {k: float(level[k].median()) for k in (*LEVEL_KNOBS, "size_ratio")}
    out = []
    for (mu_r, w), rows in frame.groupby(["mu_r", "w_jkr"]):
        ref = reference_settings(scene, "quick", dict(mu_r=float(mu_r), w_jkr=float(w)))
        items = _size_item(rows, scene, ref, knobs["size_ratio"])
        if all(math.isclose(knobs[k], float(ref[k]), rel_tol=1e-9) for k in LEVEL_KNOBS):
            items += _ladder_items(rows, scene, ref)
        if items:
            out.append(dict(mu_r=float(mu_r), w_jkr=float(w), study=path.name, items=items))
    return out


def _size_item(rows, scene, ref, size_ratio) -> list[dict]:
    from dem.studies.report import size_bias, size_table, size_trend

    trend = size_trend(size_table(rows, scene, ref), rows)
    if trend is None:
        return []
    bias, se = size_bias(trend, size_ratio)
    factor = trend["estimate"] if scene == "repose" else 100.0  # degrees, or per cent
    against = (
        f"full size, k = 1 ({trend['estimate']:.4g} ± {trend['se']:.2g} at size ratio "
        f"{trend['target']:.3g}, from this level's {size_ratio:.3g}; linear in 1/size_ratio "
        f"over {trend['rungs']} sizes)"
    )
    return [dict(against=against, bias=bias * factor, se=se * factor)]


def _ladder_items(rows, scene, ref) -> list[dict]:
    from dem.studies.fidelity import RELATIVE
    from dem.studies.report import add_errors, rung_table

    table = rung_table(rows, scene, ref, [k for k in LADDER_KNOBS if k in rows.columns])
    if table.empty:
        return []
    table = add_errors(table, scene)
    items = []
    for _, r in table[table["reference"].astype(bool)].iterrows():
        if np.isfinite(r["error"]) and not math.isclose(r["best"], r["value"]):
            rung = f"x{r['best']:g}" if r["knob"] in RELATIVE else f"{r['best']:g}"
            items.append(dict(against=f"{r['knob']} {rung}", bias=r["error"], se=r["error_se"]))
    return items


def note(b: dict, scene: str) -> str:
    """The calibration report's line for one study point (naming the level when ``b`` has
    a ``level``)."""
    what, unit = ("rho_s", "%") if scene == "bulk-density" else ("alpha_s", "deg")
    whose = f"the {b['level']!r} level's" if b.get("level") else "this level's"
    parts = [
        f"{i['against']}: {i['bias']:+.1f} ± {i['se']:.1f} {unit}"
        if np.isfinite(i["se"])
        else f"{i['against']}: {i['bias']:+.1f} {unit} (one seed)"
        for i in b["items"]
    ]
    return (
        f"fidelity: at (mu_r {b['mu_r']:g}, w_jkr {b['w_jkr']:g}) {whose} {what} lies, "
        f"against " + "; against ".join(parts) + f" (datasets/studies/{b['study']}): the "
        "calibrated values belong to this level's scenes"
    )
