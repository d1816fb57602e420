"""DEM runs of a calibration: ``--verify`` (both scenes at the calibrated point) and
``--adaptive`` (the GP chooses each next run).

Both run each scene at its own calibrated level (the finer one of a two-level scene,
:meth:`calibration.data.CalibrationData.fidelity_of`; the base level where the size trend
moved the scene's prediction, :func:`run_level`): the settings of that fidelity level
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


def run_level(cal, scene):
    """The level ``scene``'s DEM runs at: its base level (the cheap one of a two-level
    scene) when the size trend moved its prediction, since the trend then carries the runs'
    size to the one asked and the base level is the cheapest; else its calibrated level."""
    cd = cal.internals["data"]
    moved = (cal.size or {}).get(scene, {}).get("moved")
    return cd.base_of(scene) if moved else cd.fidelity_of(scene)


def run_settings(cd, scene, level=None):
    """The settings of ``scene`` at ``level`` (default: its calibrated level), knobs taken
    from its rows there."""
    level = level or cd.fidelity_of(scene)
    rows = cd.rows[(cd.rows["scene"] == scene) & (cd.rows["fidelity"] == level)]
    if level not in FIDELITY:
        raise CalibrationError(
            f"fidelity {level!r} of the {scene} rows is not one of dem's "
            f"levels ({', '.join(FIDELITY)}): cannot rerun it"
        )
    settings = fidelity_settings(level, scene)
    for col, name in KNOBS.items():
        values = sorted(set(rows[col].dropna().tolist()) - {""})
        if len(values) == 1:
            settings[name] = values[0]
    return settings


def specs_at(cd, mu_r, w_jkr, seed=0, scenes=("repose", "bulk-density"), levels=None):
    """The runs of ``scenes`` (default both) at (mu_r, w_jkr), each at its level in
    ``levels`` (scene -> fidelity; default each scene's calibrated level)."""
    levels = {s: (levels or {}).get(s) or cd.fidelity_of(s) for s in scenes}
    from dem.powders import load_powders

    if cd.material not in load_powders():
        raise CalibrationError(
            f"{cd.material} is not a shipped powder: --verify and --adaptive "
            "need the powder's full record (PSD, solid) in datasets/powders"
        )
    specs = []
    for scene in scenes:
        s = run_settings(cd, scene, levels[scene])
        s.update(mu_r=float(f"{mu_r:.6g}"), w_jkr=float(f"{w_jkr:.6g}"), seed=seed)
        specs.append(RunSpec(scene, cd.material, s, levels[scene]))
    return specs


def verify(cal, out, workers=None, serial=False, progress=True, seeds=1):
    """Run both scenes at ``cal``'s estimate, each at its calibrated level, with ``seeds``
    seeds (0, 1, ...) for each scene the calibration used and one for a scene without valid
    rows (to show whether it still fails); returns the achieved values (the mean over the
    valid runs, and their sd where there are two or more), statuses and each scene's level
    (``levels``)."""
    cd = cal.internals["data"]
    levels = {s: run_level(cal, s) for s in ("repose", "bulk-density")}
    specs = []
    for seed in range(max(int(seeds), 1)):
        scenes = [s for s in ("repose", "bulk-density") if seed == 0 or s in cd.scenes]
        specs += specs_at(cd, cal.mu_r, cal.w_jkr, seed=seed, scenes=scenes, levels=levels)
    sweep = Sweep(specs, Path(out) / "verify.csv")
    t0 = time.perf_counter()
    sweep.run(workers=workers, serial=serial, progress=progress)
    t = sweep.table()
    t = t[t["key"].isin(sweep.keys)]
    out = dict(mu_r=cal.mu_r, w_jkr=cal.w_jkr, wall_s=0.0, dataset=str(sweep.out))
    out["levels"] = levels
    out["size_ratio"] = {
        s: float(t.loc[t["scene"] == s, "size_ratio"].median())
        for s in ("repose", "bulk-density")
        if (t["scene"] == s).any()
    }
    for scene, col, name in (
        ("repose", "alpha_s_deg", "repose"),
        ("bulk-density", "rho_s", "cup"),
    ):
        rows = t[t["scene"] == scene]
        ok = rows[rows["status"] == "ok"][col].to_numpy(float)
        statuses = sorted(set(rows["status"]))
        out[col] = float(ok.mean()) if len(ok) else float(rows[col].iloc[0])
        out[f"{col}_sd"] = float(ok.std(ddof=1)) if len(ok) > 1 else float("nan")
        out[f"{name}_runs"] = len(rows)
        out[f"{name}_status"] = statuses[0] if len(statuses) == 1 else ", ".join(statuses)
    out["wall_s"] = time.perf_counter() - t0
    return out


def next_point(cal):
    """The next design point: among the Monte Carlo estimates of (mu_r, w_jkr) (where the
    calibrated parameters may lie), the one where the surrogates are least sure (largest
    sum of the log-space stds, each over its target's log-space sd; of the one surrogate
    there is when only one scene's rows are valid, the estimates then at the chosen mu_r)."""
    sur, res = cal.internals["surrogates"], cal.internals["result"]
    cand = np.vstack(
        [res.estimate[None, :]]
        + ([res.samples] if res.samples is not None and len(res.samples) else [])
    )
    if cand.shape[1] == 1:  # w_jkr alone, at the chosen mu_r
        cand = np.column_stack([np.full(len(cand), cal.mu_r), cand[:, 0]])
    t = cal.target
    score = np.zeros(len(cand))
    for model, sd in (
        (
            sur.alpha,
            math.radians(t.alpha_s_pm / 1.96) / math.sin(2 * math.radians(t.alpha_s_deg)) * 2,
        ),
        (sur.rho, t.rho_s_pm / 1.96 / t.rho_s),
    ):
        if model is not None:
            score += model.predict(cand, return_std=True)[1] / sd
    k = int(np.argmax(score))
    return float(cand[k, 0]), float(cand[k, 1]), float(score[k])


def converged(cal, fraction=0.5):
    """The predictions at the estimate lie inside the targets' +-, and their own 95 % +- is
    below ``fraction`` of the targets' (of the targets predicted: a scene without valid rows
    has none)."""
    t = cal.target
    checks = [
        (cal.alpha_s_pred, cal.alpha_s_pred_pm, t.alpha_s_deg, t.alpha_s_pm),
        (cal.rho_s_pred, cal.rho_s_pred_pm, t.rho_s, t.rho_s_pm),
    ]
    checks = [c for c in checks if np.isfinite(c[0])]
    return (
        cal.status == "ok"
        and bool(checks)
        and all(abs(v - tv) <= tpm and vpm <= fraction * tpm for v, vpm, tv, tpm in checks)
    )


def adaptive_path(cd, levels=None):
    """The default file of the adaptive rows: ``datasets/generated/<material>-<level>-
    adaptive.csv`` (material in lower case), ``<level>`` the level the scenes run at
    (``levels``: scene -> fidelity; default their calibrated levels), or their levels
    joined by ``-`` in scene order (repose first) when they differ, e.g.
    ``alsi10mg-quick-half-adaptive.csv`` for quick heaps beside half cups."""
    from .data import GENERATED

    levels = levels or {}
    names = list(dict.fromkeys(levels.get(s) or cd.fidelity_of(s) for s in cd.scenes))
    return GENERATED / f"{cd.material.lower()}-{'-'.join(names)}-adaptive.csv"


def adaptive(
    calibrate_fn, cd, budget, workers=None, serial=False, progress=True, fraction=0.5, out=None
):
    """Alternate calibration and DEM runs until :func:`converged` or ``budget`` runs (one
    per scene and point) are spent. When only one scene's rows are valid (a calibration at
    a chosen mu_r), only that scene is run.

    Each scene runs at its calibrated level. The new rows go to ``out`` (default
    :func:`adaptive_path`, which later calibrations of the shipped data read with the rest).
    ``calibrate_fn(extra)`` returns a fresh :class:`calibration.solve.Calibration` on the
    data plus the files in ``extra``. Returns ``(calibration, log)``; the calibration's
    ``adaptive`` record gives the runs used and whether it converged."""
    if out is None:  # named after the levels the runs go to (a first fit says which)
        first = calibrate_fn([])
        out = adaptive_path(cd, {s: run_level(first, s) for s in cd.scenes})
    out = Path(out)

    def extra():
        return [out] if out.exists() else []

    log, used = [], 0
    cal = calibrate_fn(extra())
    per_point = len(cd.scenes)
    while not converged(cal, fraction) and used + per_point <= budget:
        mu_r, w, score = next_point(cal)
        # a new seed each step, so that a point chosen twice is a replicate, not a skip
        levels = {s: run_level(cal, s) for s in cd.scenes}
        specs = specs_at(
            cal.internals["data"], mu_r, w, seed=len(log), scenes=cd.scenes, levels=levels
        )
        sweep = Sweep(specs, out)
        sweep.run(workers=workers, serial=serial, progress=progress)
        used += per_point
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
