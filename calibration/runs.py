"""DEM runs of a calibration: ``--verify`` (both scenes at the calibrated point) and
``--adaptive`` (the GP chooses each next run).

Both run the scenes at the dataset's own fidelity: the settings of its fidelity level
(:func:`dem.sweep.fidelity_settings`) with the knobs read from its rows (scale, coarse
graining, E scale, time-step fraction, feed rate, sub-models), so a verified number is
comparable with the rows it was calibrated on. The runs go through the sweep runner
(:class:`dem.sweep.Sweep`): keyed, resumable, appended atomically to a dataset.
"""

import math
import time
from pathlib import Path

import numpy as np

from dem.sweep import FIDELITY, RunSpec, Sweep, fidelity_settings

from .data import CalibrationError

#: the knobs a verification copies from the dataset's rows (column -> scene setting)
KNOBS = {
    "scale": "scale",
    "coarse_graining": "coarse_graining",
    "e_scale": "e_scale",
    "dt_fraction": "dt_fraction",
    "feed_rate": "feed_rate",
    "cohesion": "cohesion",
    "rolling": "rolling",
}


def run_settings(cd, scene):
    """The scene settings of the dataset's fidelity, knobs taken from its rows."""
    rows = cd.scene(scene, cd.fidelity)
    if cd.fidelity not in FIDELITY:
        raise CalibrationError(
            f"fidelity {cd.fidelity!r} of the data is not one of dem's "
            f"levels ({', '.join(FIDELITY)}): cannot rerun it"
        )
    settings = fidelity_settings(cd.fidelity, scene)
    for col, name in KNOBS.items():
        values = sorted(set(rows[col].dropna().tolist()) - {""})
        if len(values) == 1:
            settings[name] = values[0]
    return settings


def specs_at(cd, mu_r, w_jkr, seed=0):
    """The two runs (repose, bulk density) at (mu_r, w_jkr)."""
    from dem.powders import load_powders

    if cd.material not in load_powders():
        raise CalibrationError(
            f"{cd.material} is not a shipped powder: --verify and --adaptive "
            "need the powder's full record (PSD, solid) in datasets/powders"
        )
    specs = []
    for scene in ("repose", "bulk-density"):
        s = run_settings(cd, scene)
        s.update(mu_r=float(f"{mu_r:.6g}"), w_jkr=float(f"{w_jkr:.6g}"), seed=seed)
        specs.append(RunSpec(scene, cd.material, s, cd.fidelity))
    return specs


def verify(cal, out, workers=None, serial=False, progress=True):
    """Run both scenes at ``cal``'s estimate; returns the achieved values and statuses."""
    cd = cal.internals["data"]
    sweep = Sweep(specs_at(cd, cal.mu_r, cal.w_jkr), Path(out) / "verify.csv")
    t0 = time.perf_counter()
    sweep.run(workers=workers, serial=serial, progress=progress)
    t = sweep.table()
    t = t[t["key"].isin(sweep.keys)]
    rep = t[t["scene"] == "repose"].iloc[0]
    cup = t[t["scene"] == "bulk-density"].iloc[0]
    return dict(
        mu_r=cal.mu_r,
        w_jkr=cal.w_jkr,
        alpha_s_deg=float(rep["alpha_s_deg"]),
        repose_status=str(rep["status"]),
        rho_s=float(cup["rho_s"]),
        cup_status=str(cup["status"]),
        wall_s=time.perf_counter() - t0,
        dataset=str(sweep.out),
    )


def next_point(cal):
    """The next design point: among the Monte Carlo estimates of (mu_r, w_jkr) (where the
    calibrated parameters may lie), the one where the surrogates are least sure (largest
    sum of the two log-space stds, each over its target's log-space sd)."""
    sur, res = cal.internals["surrogates"], cal.internals["result"]
    cand = np.vstack(
        [res.estimate[None, :]]
        + ([res.samples] if res.samples is not None and len(res.samples) else [])
    )
    t = cal.target
    s_alpha = math.radians(t.alpha_s_pm / 1.96) / math.sin(2 * math.radians(t.alpha_s_deg)) * 2
    s_rho = t.rho_s_pm / 1.96 / t.rho_s
    _, sa = sur.alpha.predict(cand, return_std=True)
    _, sr = sur.rho.predict(cand, return_std=True)
    score = sa / s_alpha + sr / s_rho
    k = int(np.argmax(score))
    return float(cand[k, 0]), float(cand[k, 1]), float(score[k])


def converged(cal, fraction=0.5):
    """The predictions at the estimate lie inside the targets' +-, and their own 95 % +- is
    below ``fraction`` of the targets'."""
    t = cal.target
    return (
        cal.status == "ok"
        and abs(cal.alpha_s_pred - t.alpha_s_deg) <= t.alpha_s_pm
        and abs(cal.rho_s_pred - t.rho_s) <= t.rho_s_pm
        and cal.alpha_s_pred_pm <= fraction * t.alpha_s_pm
        and cal.rho_s_pred_pm <= fraction * t.rho_s_pm
    )


def adaptive(
    calibrate_fn, cd, budget, workers=None, serial=False, progress=True, fraction=0.5, out=None
):
    """Alternate calibration and DEM runs until :func:`converged` or ``budget`` runs (two
    per point) are spent.

    The new rows go to ``out`` (default ``datasets/generated/<material>-<fidelity>-
    adaptive.csv``, which later calibrations of the shipped data read with the rest).
    ``calibrate_fn(extra)`` returns a fresh :class:`calibration.solve.Calibration` on the
    data plus the files in ``extra``. Returns ``(calibration, log)``; the calibration's
    ``adaptive`` record gives the runs used and whether it converged."""
    from .data import GENERATED, CalibrationError

    if len(cd.scenes) < 2:
        raise CalibrationError(
            "--adaptive chooses runs where the surrogates of both scenes are least sure, and "
            f"these data have one: {'; '.join(cd.missing().values())}"
        )
    out = Path(out) if out else GENERATED / f"{cd.material.lower()}-{cd.fidelity}-adaptive.csv"

    def extra():
        return [out] if out.exists() else []

    log, used = [], 0
    cal = calibrate_fn(extra())
    while not converged(cal, fraction) and used + 2 <= budget:
        mu_r, w, score = next_point(cal)
        sweep = Sweep(specs_at(cal.internals["data"], mu_r, w), out)
        sweep.run(workers=workers, serial=serial, progress=progress)
        used += 2
        cal = calibrate_fn(extra())
        log.append(
            dict(
                mu_r=mu_r,
                w_jkr=w,
                score=score,
                runs=used,
                estimate_mu_r=cal.mu_r,
                estimate_w_jkr=cal.w_jkr,
                alpha_s_pred=cal.alpha_s_pred,
                rho_s_pred=cal.rho_s_pred,
            )
        )
    cal.adaptive = dict(
        runs=used,
        budget=budget,
        converged=converged(cal, fraction),
        fraction=fraction,
        dataset=str(out),
        steps=log,
    )
    return cal, log
