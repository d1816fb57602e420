"""How far a calibration's fidelity level lies from the paper's full-size scenes (k = 1):
read from the engine's fidelity studies in ``datasets/studies/`` and stated, not corrected.

A calibration made on quick rows meets the targets with the quick scenes; the same w_jkr in
a full-size cup packs differently, because the cup's wall layer (a shell about one particle
thick, of its own packing) is a larger share of a smaller cup. The fidelity study's scale and
coarse-graining ladders measure that trend in 1/size_ratio
(:func:`dem.studies.report.size_trend`), at the (mu_r, w_jkr) points it ran. This module
reads it there and says how far the calibration's level lies from the reference.
"""

from pathlib import Path

from .data import GENERATED

#: the engine's fidelity studies (``dem study fidelity``)
STUDIES = GENERATED.parent / "studies"

#: the scene whose size trend each target's bias comes from, and its unit
SCENE_UNIT = {"bulk-density": "%", "repose": "deg"}


def size_biases(material: str, scene: str, size_ratio: float, folder=STUDIES) -> list[dict]:
    """One dict per (mu_r, w_jkr) point of ``material``'s fidelity study of ``scene`` that
    has a size trend: the point, the bias of a scene of ``size_ratio`` against the
    extrapolated full-size, k = 1 value (per cent for rho_s, degrees for alpha_s), its se,
    the reference's value and the study's file. Empty when no study has a size trend."""
    from dem.dataset import read_dataset
    from dem.studies.fidelity import reference_settings, study_path
    from dem.studies.report import size_bias, size_table, size_trend

    path = Path(study_path(material, scene, folder))
    if not path.exists():
        return []
    frame = read_dataset(path, check=False)
    out = []
    for (mu_r, w), rows in frame.groupby(["mu_r", "w_jkr"]):
        ref = reference_settings(scene, "quick", dict(mu_r=float(mu_r), w_jkr=float(w)))
        trend = size_trend(size_table(rows, scene, ref), rows)
        if trend is None:
            continue
        bias, se = size_bias(trend, size_ratio)
        if scene == "repose":  # degrees: the fraction times the reference angle
            bias, se = bias * trend["estimate"], se * trend["estimate"]
        else:
            bias, se = 100.0 * bias, 100.0 * se
        out.append(
            dict(
                mu_r=float(mu_r),
                w_jkr=float(w),
                bias=float(bias),
                se=float(se),
                unit=SCENE_UNIT[scene],
                reference=trend["estimate"],
                reference_se=trend["se"],
                size_ratio=float(size_ratio),
                reference_ratio=trend["target"],
                rungs=trend["rungs"],
                study=path.name,
            )
        )
    return out


def note(b: dict, scene: str) -> str:
    """The calibration report's line for one bias."""
    what = "rho_s" if scene == "bulk-density" else "alpha_s"
    return (
        f"fidelity: at (mu_r {b['mu_r']:g}, w_jkr {b['w_jkr']:g}) this level's {what} (size "
        f"ratio {b['size_ratio']:.3g}) lies {b['bias']:+.1f} ± {b['se']:.1f} {b['unit']} from "
        f"the full-size, k = 1 value ({b['reference']:.4g} ± {b['reference_se']:.2g} at size "
        f"ratio {b['reference_ratio']:.3g}, extrapolated over {b['rungs']} sizes; "
        f"datasets/studies/{b['study']}): the calibrated w_jkr belongs to this level's scene "
        "size, not the paper's"
    )
