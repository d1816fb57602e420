"""Predict at the paper's size: the scene's size ratio as one more Π group.

A scene's rows are cheap because the scene is small: the quick cup is 9 particle diameters
across, the paper's 60. Its wall layer (a shell about one particle thick, of its own
packing) is then a larger share of the scene, and the outputs move with the size roughly as
1/size_ratio (the fidelity study, ``docs/fidelity.md``). :class:`pidim.SizeTrend` learns
that trend from every point the material ran at two or more sizes:

* the sweeps' higher-fidelity rows and their cheap twins (``<material>-half.csv`` beside
  ``<material>-quick-overlap.csv``);
* the fidelity study's scale and coarse-graining rungs
  (``datasets/studies/fidelity-<material>-<scene>.csv``), with the shipped data only.

Only rows that differ from the scene's base level in size alone are used: the same E scale,
time-step fraction, feed rate at equal Froude number, settling speed, sub-models and
powder constants. The slope of ``ln y`` in 1/size_ratio is a random-effects mean over the
points; :func:`pidim.size_holdout` checks how well it carries over from one point to
another. The scene's surrogate is then the trend's GP, moved to the size asked for.

A scene with no point run at two sizes keeps its level's own size, and the report says so.
"""

import numpy as np
import pandas as pd

from dem.dataset import MODEL_DEFAULTS, froude_feed, read_dataset
from dem.sweep import full_size_diameter
from pidim import GPSurrogate, PidimError, SizeTrend, size_holdout

from .data import CONSTANTS, CalibrationError, _with_tan

#: the knobs a row must share with the scene's base level to join the size trend (beside
#: the feed rate at equal Froude number and the powder's constants)
SAME_KNOBS = ("e_scale", "dt_fraction", "settle_speed", *MODEL_DEFAULTS)

#: the output each scene's surrogate models
OUTPUT = {"repose": "tan_alpha_s", "bulk-density": "rho_s"}


def paper_size_ratio(scene, rows):
    """The size ratio of the paper's scene (scale 1, k = 1) for these rows' particles."""
    return full_size_diameter(scene) / float(np.median(rows["d_ref"].astype(float)))


def _settle_speed(frame):
    """Each row's settling speed [m/s]; a row without the column has its level's."""
    from dem.sweep import FIDELITY, fidelity_settings

    given = frame["settle_speed"] if "settle_speed" in frame.columns else np.nan
    default = [
        fidelity_settings(lv, sc).get("settle_speed", np.nan) if lv in FIDELITY else np.nan
        for lv, sc in zip(frame["fidelity"], frame["scene"])
    ]
    return pd.Series(given, index=frame.index, dtype=float).fillna(
        pd.Series(default, index=frame.index, dtype=float)
    )


def _knob_text(frame):
    frame = frame.assign(settle_speed=_settle_speed(frame))
    out = pd.DataFrame(index=frame.index)
    out["froude_feed"] = froude_feed(frame).map(lambda v: f"{v:.4g}")
    for name in SAME_KNOBS + CONSTANTS:
        col = frame[name] if name in frame.columns else pd.Series(np.nan, index=frame.index)
        if name in MODEL_DEFAULTS:
            col = col.replace("", np.nan).fillna(MODEL_DEFAULTS[name])
        out[name] = col.map(lambda v: f"{v:.9g}" if isinstance(v, float) else str(v))
    return out.agg("|".join, axis=1)


def size_rows(cd, scene, study_rows=None):
    """The valid rows of ``scene`` that differ from its base level in size alone (every
    level of the material's datasets, and ``study_rows``), with ``w_jkr > 0`` (the GP
    works in ln w); a frozen settle (``freeze_speed`` > 0) is another model and is left
    out."""
    frames = [cd.rows] + ([study_rows] if study_rows is not None and len(study_rows) else [])
    rows = pd.concat(frames, ignore_index=True)
    rows = rows[(rows["scene"] == scene) & (rows["status"] == "ok") & (rows["w_jkr"] > 0)]
    if "freeze_speed" in rows.columns:
        rows = rows[rows["freeze_speed"].fillna(0.0).astype(float) == 0.0]
    rows = rows.drop_duplicates("key")
    if scene == "repose":
        rows = _with_tan(rows)
    base = cd.scene(scene, cd.base_of(scene))
    if rows.empty or base.empty:
        return rows.iloc[:0]
    return rows[_knob_text(rows).isin(set(_knob_text(base))).to_numpy()]


def study_rows(material, scenes):
    """The fidelity studies' rows of ``material`` (empty where none ran)."""
    from dem.studies.fidelity import study_path

    from .fidelity_bias import STUDIES

    frames = []
    for scene in scenes:
        path = study_path(material, scene, STUDIES)
        if path.exists():
            frames.append(read_dataset(path, check=False))
    return pd.concat(frames, ignore_index=True) if frames else None


def at_size(cd, sur, size_ratio="paper", random_state=0, studies=True):
    """Move each scene's surrogate of ``sur`` to ``size_ratio`` ("paper": the paper's
    scene, k = 1; or a number) where the rows give a size slope. Returns the surrogates
    (a scene moved gets a :class:`pidim.SizeTrendAt`) and, per scene used, what was done
    (``info``: the sizes, the slope and its errors, the holdout, or why the scene stayed at
    its level)."""
    extra = study_rows(cd.material, cd.scenes) if studies else None
    info = {}
    for scene, attr in (("repose", "alpha"), ("bulk-density", "rho")):
        if scene not in cd.scenes:
            continue
        rows = size_rows(cd, scene, extra)
        level, own = cd.fidelity_of(scene), cd.scene(scene)
        level_ratio = float(own["size_ratio"].median())
        target = paper_size_ratio(scene, own) if size_ratio == "paper" else float(size_ratio)
        if not np.isfinite(target) or target <= 0:
            raise CalibrationError(f"--size-ratio {size_ratio!r} is not a positive number")
        X = rows[["mu_r", "w_jkr", "size_ratio"]].to_numpy(float)
        y = rows[OUTPUT[scene]].to_numpy(float)
        model = SizeTrend(
            GPSurrogate(log_inputs=True, n_restarts_optimizer=2, random_state=random_state),
            random_state=random_state,
        )
        fitted = False
        if len(y):
            try:
                model.fit(X, y)
                fitted = True
            except PidimError:  # no point of these rows ran at two sizes
                pass
        if not fitted:
            info[scene] = dict(
                moved=False,
                size_ratio=level_ratio,
                asked=target,
                why=f"no point of {cd.material}'s {scene} rows ran at two sizes",
            )
            continue
        trend, flat, points = size_holdout(model, X, y)
        shift, shift_sd = model.shift(target)
        setattr(sur, attr, model.at(target))
        info[scene] = dict(
            moved=True,
            label=f"at size ratio {target:.3g}, {level} rows",
            size_ratio=target,
            level_ratio=level_ratio,
            reference=model.reference_,
            slope=model.slope_,
            slope_se=model.slope_se_,
            tau=model.tau_,
            pure_error=model.pure_error_,
            points=len(model.group_slopes_),
            rows=len(y),
            sizes=(float(X[:, -1].min()), float(X[:, -1].max())),
            shift=float(shift),
            shift_sd=float(shift_sd),
            holdout_rmse_log=_rms(trend),
            holdout_unshifted_rmse_log=_rms(flat),
            holdout_points=len(np.unique(points)),
            holdout_rows=len(trend),
        )
    return sur, info


def _rms(e):
    e = np.asarray(e, float)
    return float(np.sqrt(np.mean(e**2))) if len(e) else float("nan")


def _n(k, noun):
    return f"{k} {noun}" + ("" if k == 1 else "s")


def describe(scene, i):
    """The report's line for one scene's size."""
    if not i["moved"]:
        return (
            f"size: {scene} stays at its level's size ratio {i['size_ratio']:.3g} (asked "
            f"{i['asked']:.3g}): {i['why']}"
        )
    what = "rho_s" if scene == "bulk-density" else "tan alpha_s"
    tau = (
        "one point: its spread over the inputs is unknown"
        if np.isnan(i["tau"])
        else (f"spread over the points {i['tau']:.2g}")
    )
    hold = (
        f"; moving each point's other sizes from the rest's slope misses them by "
        f"{100 * i['holdout_rmse_log']:.1f} % rms (ignoring the size: "
        f"{100 * i['holdout_unshifted_rmse_log']:.1f} %) over {i['holdout_rows']} rows of "
        f"{_n(i['holdout_points'], 'point')}"
        if i["holdout_rows"]
        else "; no holdout (a single point gives the slope)"
    )
    unit = "deg" if scene == "repose" else "kg/m^3"
    here = (
        f"; at the estimate {i['at_rows_size']:.4g} {unit} at the rows' size"
        if "at_rows_size" in i
        else ""
    )
    lo, hi = i.get("sizes", (i["level_ratio"], i["level_ratio"]))
    span = f"the trend's rows span {lo:.3g} to {hi:.3g}" + (
        ", so it is extrapolated" if not lo <= i["size_ratio"] <= hi else ""
    )
    return (
        f"size: {scene} predicted at size ratio {i['size_ratio']:.3g} ({span}) from rows at "
        f"{i['level_ratio']:.3g}: ln {what} moves by {i['slope']:+.3g} ± {i['slope_se']:.2g} "
        f"per unit of 1/size_ratio ({_n(i['points'], 'point')}, {i['rows']} rows; {tau}), "
        f"{what} {100 * np.expm1(i['shift']):+.1f} ± {100 * i['shift_sd']:.1f} % from the "
        f"reference size {i['reference']:.3g}{here}{hold}"
    )
