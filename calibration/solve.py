"""Calibrate a powder: the (mu_r, w_jkr) that make the surrogates meet the measured angle of
repose and bulk density, with Monte Carlo intervals, coverage and identifiability.

The inverse is :func:`pidim.solve_inverse` on the two GPs of :mod:`calibration.fit`: the
targets are tan(alpha_s) and rho_s (Table 4, 95 % intervals, sd = pm / 1.96), the unknowns
are searched inside the box the valid rows cover, and a target the data do not reach is
reported as unreachable with the nearest reachable values, never extrapolated. With a
chosen mu_r (the paper's route, since mu_r is hard to identify), w_jkr alone is solved, by
the GPs and, in closed form, by the paper's power law fitted to these data.
"""

import json
import math
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from pidim import (
    InverseProblem,
    Measurement,
    confidence_region,
    identifiability,
    solve_inverse,
    solve_power_law,
)
from pidim.paper import paper_groups

from .data import TARGET_OF, CalibrationData, CalibrationError, Target, describe_levels, load
from .fit import collapses, fit_surrogates
from .size import at_size
from .size import describe as describe_size


@dataclass
class Calibration:
    """The outcome of :func:`calibrate` (values in SI; angles in degrees)."""

    material: str
    #: scene -> (fidelity, cheap): the level each scene used is calibrated at, and the
    #: cheap level its two-level surrogate corrects (None for one level)
    levels: dict
    target: Target
    status: str
    message: str
    mu_r: float
    w_jkr: float
    mu_r_interval: tuple
    w_jkr_interval: tuple
    alpha_s_pred: float
    alpha_s_pred_pm: float
    rho_s_pred: float
    rho_s_pred_pm: float
    identifiability: str
    condition_number: float
    fixed_mu_r: dict
    collapses: list
    surrogate_quality: dict
    rows: dict
    models: dict
    box: tuple
    wall_s: float
    sources: list
    #: Monte Carlo draws of the intervals, and how many of them no point in the box met
    draws: dict = field(default_factory=dict)
    #: remarks on the fit (hyperparameters at a bound), for the reader
    notes: list = field(default_factory=list)
    #: scene -> the fidelity studies' biases of that scene's level (:mod:`.fidelity_bias`)
    fidelity_bias: dict = field(default_factory=dict)
    #: scene -> how its prediction was moved to the size asked (:mod:`.size`): the size
    #: ratio, the slope and its errors, the holdout, the value at the rows' own size
    size: dict = field(default_factory=dict)
    plots: list = field(default_factory=list)
    verify: dict = None
    adaptive: dict = None
    #: the fitted surrogates, the inverse problem and its result (not serialised)
    internals: dict = field(default=None, repr=False, compare=False)

    def to_dict(self):
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "internals"}
        d["target"] = asdict(self.target)
        return d

    def verify_targets(self):
        """``((alpha_s, pm), (rho_s, pm))``: the targets at the size the verify runs ran
        at. Where the prediction was moved to another size, the target moves back by the
        size trend (the value at the runs' size that is the target at the asked one)."""
        t = self.target
        out = []
        for scene, value, pm in (
            ("repose", t.alpha_s_deg, t.alpha_s_pm),
            ("bulk-density", t.rho_s, t.rho_s_pm),
        ):
            i = self.size.get(scene, {})
            ratio = (self.verify or {}).get("size_ratio", {}).get(scene)
            if not i.get("moved") or ratio is None:
                out.append((value, pm))
                continue
            trend = getattr(self.internals["surrogates"], _SURROGATE[scene]).trend_
            f = math.exp(trend.shift(ratio)[0] - trend.shift(i["size_ratio"])[0])
            if scene == "repose":
                lo, mid, hi = (
                    math.degrees(math.atan(math.tan(math.radians(v)) * f))
                    for v in (value - pm, value, value + pm)
                )
                out.append((mid, (hi - lo) / 2))
            else:
                out.append((value * f, pm * f))
        return out

    def table(self):
        """The readable report."""
        t = self.target
        ci = f"{self.target.confidence:.0%}"
        lo, hi = self.mu_r_interval
        mu_iv = "(chosen)" if lo == hi else _iv(self.mu_r_interval)
        level = describe_levels(self.levels) + _size_header(self.size)
        lines = [
            f"Calibration of {self.material}: {level}, "
            f"rolling {self.models['rolling']}, cohesion {self.models['cohesion']} "
            f"(values belong to this engine and these sub-models)",
            f"  data: {self.rows['repose']} repose + {self.rows['bulk-density']} cup rows "
            f"valid (of {self.rows['total']}), mu_r in [{self.box[0][0]:.3g}, "
            f"{self.box[0][1]:.3g}], w_jkr in [{self.box[1][0]:.3g}, "
            f"{self.box[1][1]:.3g}] J/m^2",
            f"  status: {self.status}" + (f": {self.message}" if self.message else ""),
            "",
            f"  {'parameter':<22}{'estimate':>12}{f'{ci} interval (MC)':>30}",
            f"  {'mu_r [-]':<22}{self.mu_r:>12.4g}{mu_iv:>30}",
            f"  {'w_jkr [J/m^2]':<22}{self.w_jkr:>12.4g}{_iv(self.w_jkr_interval):>30}",
            *_draws_line(self.draws, self.status),
            "",
            f"  {'quantity':<22}{'target':>18}{'predicted':>18}{'inside':>9}",
            f"  {'alpha_s [deg]':<22}{_pm(t.alpha_s_deg, t.alpha_s_pm):>18}"
            f"{_pm(self.alpha_s_pred, self.alpha_s_pred_pm):>18}"
            f"{_yes(self.alpha_s_pred, t.alpha_s_deg, t.alpha_s_pm):>9}",
            f"  {'rho_s [kg/m^3]':<22}{_pm(t.rho_s, t.rho_s_pm, 4):>18}"
            f"{_pm(self.rho_s_pred, self.rho_s_pred_pm, 4):>18}"
            f"{_yes(self.rho_s_pred, t.rho_s, t.rho_s_pm):>9}",
            "",
            f"  identifiability: {self.identifiability}"
            + (
                ""
                if "condition number" in self.identifiability
                or not np.isfinite(self.condition_number)
                else f" (condition number {self.condition_number:.3g})"
            ),
        ]
        f = self.fixed_mu_r
        if f:
            lines.append(f"  at the chosen mu_r = {f['mu_r']:.4g}, w_jkr [J/m^2]:")
            for key, what in (
                ("gp", "both targets (GPs)"),
                ("rho_s", "rho_s alone (GP)"),
                ("alpha_s", "alpha_s alone (GP)"),
            ):
                if f"w_{key}" in f:
                    lines.append(
                        f"    from {what:<22}{f[f'w_{key}']:>11.4g}  "
                        f"{_iv(f[f'w_{key}_interval']):<24}{f[f'{key}_status']}"
                    )
            if "w_power_law" in f:
                lines.append(
                    f"    from {'the paper law, fitted':<22}{f['w_power_law']:>11.4g}  "
                    f"{'(closed form)':<24}{f['power_law_status']}"
                    + (
                        " (at the rows' size: the collapse is not moved)"
                        if any(i.get("moved") for i in self.size.values())
                        else ""
                    )
                )
        if self.collapses:
            lines += [
                "",
                f"  collapses, on the {self.collapses[0]['n']} points with both scenes at "
                f"fidelity {self.collapses[0]['level']!r}:",
                f"  {'collapse':<32}{'law':<52}{'R2(log)':>8}{'CV RMSE ln rho_s':>18}",
            ]
            for c in self.collapses:
                lines.append(
                    f"  {c['name']:<32}{c['law']:<52}{c['r2_log']:>8.3f}"
                    f"{c['cv_rmse_ln_rho_s']:>18.3f}"
                )
        lines += [
            "",
            "  surrogates (RMSE in log space): " + _quality(self.levels, self.surrogate_quality),
        ]
        if self.verify:
            v = self.verify
            (a, apm), (r, rpm) = self.verify_targets()
            moved = any(i.get("moved") for i in self.size.values())
            whose = (
                "the targets moved to the runs' size by the size trend"
                if moved
                else ("the target's")
            )
            lines += [
                "",
                f"  verify (DEM at the estimate, {_verify_levels(v)}): "
                f"alpha_s = {_sd(v, 'alpha_s_deg', '.4g')} deg ({_runs(v, 'repose')}), "
                f"rho_s = {_sd(v, 'rho_s', '.5g')} kg/m^3 ({_runs(v, 'cup')}); inside "
                f"{whose} +-"
                + (f" ({_pm(a, apm)} deg, {_pm(r, rpm, 4)} kg/m^3)" if moved else "")
                + f": alpha {_yes(v['alpha_s_deg'], a, apm)}, rho {_yes(v['rho_s'], r, rpm)} "
                f"({v['wall_s']:.0f} s of DEM)",
            ]
        for scene in ("repose", "bulk-density"):
            if scene in self.size:
                lines.append(f"  {describe_size(scene, self.size[scene])}")
        for n in self.notes:
            lines.append(f"  note: {n}")
        for p in self.plots:
            lines.append(f"  plot: {p}")
        lines.append(f"  ({self.wall_s:.1f} s" + (" before the DEM runs)" if self.verify else ")"))
        return "\n".join(lines)


#: the attribute of :class:`calibration.fit.Surrogates` that holds each scene's surrogate
_SURROGATE = {"repose": "alpha", "bulk-density": "rho"}


def _size_header(size):
    """What the header adds when a prediction was moved to another size."""
    moved = {s: i["size_ratio"] for s, i in size.items() if i.get("moved")}
    if not moved:
        return ""
    names = {"repose": "table", "bulk-density": "cup"}
    sizes = ", ".join(f"{names[s]} {r:.3g}" for s, r in moved.items())
    return f"; predicted at size ratio {sizes} (the size trend)"


def _quality(levels, q):
    """Each surrogate's error, with the kind of surrogate and its level: a GP's 5-fold CV,
    or a two-level surrogate's leave-one-out over the finer rows beside the cheap level's."""
    parts = []
    for scene, name, key in (("repose", "tan alpha_s", "alpha"), ("bulk-density", "rho_s", "rho")):
        if scene not in levels:
            parts.append(f"{name} n/a (no valid rows)")
            continue
        fine, cheap = levels[scene]
        err = _num(q[f"{key}_cv_rmse_log"])
        if cheap is None:
            parts.append(f"{name} {err} (GP at {fine!r}, 5-fold CV)")
        else:
            parts.append(
                f"{name} {err} (two levels, leave-one-out over the {fine!r} rows; the "
                f"{cheap!r} level alone: {_num(q[f'{key}_cheap_only'])})"
            )
    return ", ".join(parts)


def _verify_levels(v):
    """Where the verify runs ran: the one level of both scenes, or each scene's."""
    lv = v.get("levels", {})
    if len(set(lv.values())) == 1:
        return f"at fidelity {next(iter(lv.values()))!r}"
    return "each scene at its level: " + ", ".join(f"{s} {f!r}" for s, f in lv.items())


def _draws_line(draws, status):
    """The line under the intervals that says what the Monte Carlo stood on."""
    if not draws or not draws.get("n"):
        return []
    n, lost = draws["n"], draws["unreachable"]
    if not lost:
        return [
            f"  (intervals: {n} Monte Carlo draws over the targets' +- and the "
            f"surrogates' std, all met inside the data)"
        ]
    note = ""
    if status == "unreachable":
        note = " the estimate is the nearest reachable point, so it may lie outside them"
        if lost < n:  # the targets are met somewhere within their +- and the surrogates' std
            note += "; the DEM may still meet the targets there: --verify checks it"

    return [
        f"  (intervals: of the {n - lost} of {n} Monte Carlo draws met inside the data; "
        f"{lost} were unreachable and left out{';' + note if note else ''})"
    ]


def _gp_notes(sur):
    """Remarks on hyperparameters at a lower bound (a fit as wiggly as allowed)."""
    out = []
    for name, model in (("tan alpha_s", sur.alpha), ("rho_s", sur.rho)):
        bad = [b for b in getattr(model, "at_bounds_", []) if "length_scale" in b and "lower" in b]
        if bad:
            out.append(
                f"the {name} GP has {', '.join(bad)} (inputs ln mu_r, ln w_jkr): "
                "it bends as sharply as allowed, a sign of too few rows or of seed "
                "noise fitted as signal; trust its std less"
            )
    return out


def _sd(v, key, fmt):
    """A verified value, with ``+- sd`` when several seeds measured it."""
    sd = v.get(f"{key}_sd", float("nan"))
    return format(v[key], fmt) + (f" +- {sd:.2g} (sd)" if np.isfinite(sd) else "")


def _runs(v, name):
    """The status of a scene's verify runs, with their number when more than one."""
    n = v.get(f"{name}_runs", 1)
    return v[f"{name}_status"] + (f", {n} seeds" if n > 1 else "")


def _num(v, fmt=".3f"):
    return format(v, fmt) if np.isfinite(v) else "n/a"


def _iv(iv):
    if iv is None or not all(np.isfinite(iv)):
        return "n/a"
    return f"[{iv[0]:.4g}, {iv[1]:.4g}]"


def _pm(v, pm, digits=4):
    return f"{v:.{digits}g} +- {pm:.2g}" if np.isfinite(v) else "n/a"


def _yes(v, target, pm):
    if not np.isfinite(v):
        return "-"
    return "yes" if abs(v - target) <= pm else "no"


def _problem(sur, target, box, fixed_mu_r=None, only=None):
    """The inverse problem on the two GPs; one unknown (w) when mu_r is fixed, and one
    target (``only``: ``"alpha_s"`` or ``"rho_s"``) when asked."""
    measured = {
        "alpha_s": Measurement(target.alpha_s_deg, target.alpha_s_pm, target.confidence),
        "rho_s": Measurement(target.rho_s, target.rho_s_pm, target.confidence),
    }
    if only is not None:
        model = sur.alpha if only == "alpha_s" else sur.rho
        value = (
            (lambda v: math.tan(math.radians(v["alpha_s"])))
            if only == "alpha_s"
            else (lambda v: v["rho_s"])
        )
        return InverseProblem(
            [model],
            lambda p, v: ([np.array([fixed_mu_r, p[0]])], [value(v)]),
            {only: measured[only]},
            [box[1]],
            names=("w_jkr",),
            target_names=("tan_alpha_s" if only == "alpha_s" else "rho_s",),
            confidence=target.confidence,
        )

    def targets(values):
        return [math.tan(math.radians(values["alpha_s"])), values["rho_s"]]

    if fixed_mu_r is None:
        return InverseProblem(
            [sur.alpha, sur.rho],
            lambda p, v: ([p, p], targets(v)),
            measured,
            list(box),
            names=("mu_r", "w_jkr"),
            target_names=("tan_alpha_s", "rho_s"),
            confidence=target.confidence,
        )
    row = lambda p: np.array([fixed_mu_r, p[0]])  # noqa: E731
    return InverseProblem(
        [sur.alpha, sur.rho],
        lambda p, v: ([row(p), row(p)], targets(v)),
        measured,
        [box[1]],
        names=("w_jkr",),
        target_names=("tan_alpha_s", "rho_s"),
        confidence=target.confidence,
    )


def _predicted(sur, mu_r, w, confidence):
    """alpha_s [deg] and rho_s [kg/m^3] at (mu_r, w), with their +- from the GP's std (NaN
    for a scene without a surrogate)."""
    from scipy.stats import norm

    z = norm.ppf(0.5 + confidence / 2)
    x = np.array([[mu_r, w]])
    a = apm = r = rpm = float("nan")
    if sur.alpha is not None:
        t, st = sur.alpha.predict(x, return_std=True)
        a = math.degrees(math.atan(t[0]))
        lo, hi = (math.degrees(math.atan(t[0] * math.exp(s * z * st[0]))) for s in (-1, 1))
        apm = 0.5 * (hi - lo)
    if sur.rho is not None:
        rr, sr = sur.rho.predict(x, return_std=True)
        r, rpm = float(rr[0]), float(rr[0] * math.sinh(z * sr[0]))
    return a, apm, r, rpm


def _w_at(result, key):
    """w_jkr, its interval, status and message of a one-unknown result, keyed by ``key``."""
    iv = result.interval[0] if result.interval is not None else (np.nan, np.nan)
    return {
        f"w_{key}": float(result.estimate[0]),
        f"w_{key}_interval": tuple(map(float, iv)),
        f"{key}_status": result.status,
        f"{key}_message": result.message,
    }


def _paper_route(cd, coll, target, mu_r):
    """w_jkr at a chosen mu_r from the paper's law fitted to these data, in closed form."""
    law = next((c.model for c in coll if c.name == "paper groups, fitted"), None)
    if law is None:
        return float("nan"), "not enough paired rows"
    k = cd.constants()
    K = k["c_res"] * k["mu_s"] / mu_r
    g_rho, g_alpha = paper_groups()
    data = {
        "E": k["e_sim"],
        "rho": k["rho"],
        "A": k["a_ref"],
        "tan_alpha_s": Measurement(math.tan(math.radians(target.alpha_s_deg)), 0.0),
        "rho_s": Measurement(target.rho_s, target.rho_s_pm),
    }
    res = solve_power_law(law, [(g_alpha, K)], (g_rho, K), "w", data)
    return float(res.estimate[0]), res.status + (f" ({res.message})" if res.message else "")


def _fixed_mu_r(cd, sur, coll, target, box, mu_r, n_draws, random_state=0):
    """w_jkr at a chosen mu_r: from both targets, from each alone (GPs), and from the paper's
    law fitted to these data (closed form)."""
    p1 = _problem(sur, target, box, fixed_mu_r=mu_r)
    r1 = solve_inverse(p1, n_draws=n_draws, random_state=random_state)
    w_pl, pl_status = _paper_route(cd, coll, target, mu_r)
    fixed = dict(mu_r=mu_r, **_w_at(r1, "gp"), w_power_law=w_pl, power_law_status=pl_status)
    for only in ("rho_s", "alpha_s"):
        alone = _problem(sur, target, box, fixed_mu_r=mu_r, only=only)
        fixed.update(_w_at(solve_inverse(alone, n_draws=n_draws, random_state=random_state), only))
    return fixed


def _one_target(cd, sur, target, box, mu_r, n_draws, random_state=0):
    """The inverse when only one scene has valid rows: w_jkr from that scene's target at a
    chosen mu_r (the paper's route); ``(problem, result, fixed_mu_r record)``."""
    only = TARGET_OF[cd.scenes[0]]
    if mu_r is None:
        why = "; ".join(cd.missing().values())
        raise CalibrationError(
            f"{cd.material}: only the {cd.scenes[0]} rows can be used ({why}). One target "
            f"({only}) cannot fix both mu_r and w_jkr, which trade along a curve: give "
            f"--mu-r VALUE, in [{box[0][0]:.3g}, {box[0][1]:.3g}], to solve w_jkr from "
            f"{only} alone (the paper's route)"
        )
    problem = _problem(sur, target, box, fixed_mu_r=mu_r, only=only)
    res = solve_inverse(problem, n_draws=n_draws, random_state=random_state)
    return problem, res, dict(mu_r=mu_r, only=only, **_w_at(res, only))


def calibrate(
    material=None,
    data=None,
    target=None,
    mu_r=None,
    fidelity=None,
    n_draws=300,
    out_dir=None,
    plots=True,
    random_state=0,
    size_ratio=None,
):
    """Calibrate ``material`` on its shipped datasets (or on ``data``).

    Args:
        material: powder name (its Table 4 targets and shipped datasets).
        data: a dataset file or list of files in the sweep schema (a user's own).
        target: a :class:`calibration.data.Target` (default: Table 4 of ``material``).
        mu_r: also solve w_jkr alone at this rolling friction (the paper's route).
        fidelity: one fidelity level for every scene, single-level (default: each scene
            its own, the level with the most rows, corrected by the finest with a few;
            :func:`calibration.data.load`).
        n_draws: Monte Carlo draws of the intervals.
        out_dir: folder of the PNG plots (default ``calibration-<material>``).
        plots: write the plots.
        size_ratio: the scene size to predict at: ``"paper"`` (the paper's scenes, k = 1;
            the default without ``fidelity``), ``"level"`` (each scene's rows' own size,
            the default with ``fidelity``) or a number; a scene is moved there by the size
            trend (:mod:`calibration.size`) where its rows give one.
    """
    t0 = time.perf_counter()
    cd = load(material, data, fidelity)
    target = target or Target.of(cd.material)
    sur = fit_surrogates(cd, random_state)
    size = {}
    if size_ratio is None:
        size_ratio = "paper" if fidelity is None else "level"
    if size_ratio != "level":
        sur, size = at_size(cd, sur, size_ratio, random_state, studies=data is None)
    box = cd.box()
    if mu_r is not None and not box[0][0] <= mu_r <= box[0][1]:
        raise CalibrationError(
            f"--mu-r {mu_r:g} is outside the data's mu_r range [{box[0][0]:.3g}, {box[0][1]:.3g}]"
        )
    coll = collapses(cd)
    if len(cd.scenes) == 2:
        problem = _problem(sur, target, box)
        res = solve_inverse(problem, n_draws=n_draws, random_state=random_state)
        ident = identifiability(problem, res)
        verdict, cond = ident.verdict, float(ident.condition_number)
        estimate = tuple(map(float, res.estimate))
        interval = res.interval if res.interval is not None else np.full((2, 2), np.nan)
        fixed = (
            {}
            if mu_r is None
            else _fixed_mu_r(cd, sur, coll, target, box, mu_r, n_draws, random_state)
        )
    else:
        problem, res, fixed = _one_target(cd, sur, target, box, mu_r, n_draws, random_state)
        verdict = (
            f"w_jkr only, from {fixed['only']} at the chosen mu_r = {mu_r:.4g}: mu_r is not "
            f"identified by these data (no valid rows of the other scene)"
        )
        cond = float("nan")
        estimate = (float(mu_r), float(res.estimate[0]))
        iv = res.interval[0] if res.interval is not None else (np.nan, np.nan)
        interval = np.array([[mu_r, mu_r], iv], float)
    a, apm, r, rpm = _predicted(sur, *estimate, target.confidence)
    _at_rows_size(size, sur, estimate)
    cal = Calibration(
        material=cd.material,
        levels=dict(cd.levels),
        target=target,
        status=res.status,
        message=res.message,
        mu_r=estimate[0],
        w_jkr=estimate[1],
        mu_r_interval=tuple(map(float, interval[0])),
        w_jkr_interval=tuple(map(float, interval[1])),
        alpha_s_pred=a,
        alpha_s_pred_pm=apm,
        rho_s_pred=r,
        rho_s_pred_pm=rpm,
        identifiability=verdict,
        condition_number=cond,
        fixed_mu_r=fixed,
        collapses=[
            dict(
                name=c.name,
                law=c.law,
                r2_log=c.r2_log,
                cv_rmse_ln_rho_s=c.cv_rmse_ln_rho_s,
                n=c.n,
                level=cd.pair_level(),
            )
            for c in coll
        ],
        surrogate_quality=dict(
            alpha_cv_rmse_log=sur.alpha_cv_rmse_log,
            rho_cv_rmse_log=sur.rho_cv_rmse_log,
            alpha_cheap_only=sur.alpha_cheap_only,
            rho_cheap_only=sur.rho_cheap_only,
        ),
        rows={"repose": sur.n_alpha, "bulk-density": sur.n_rho, "total": len(cd.at_levels())},
        models=cd.models(),
        box=box,
        wall_s=0.0,
        sources=cd.sources,
        draws=dict(
            n=int(getattr(res, "n_draws", 0) or 0),
            unreachable=int(getattr(res, "n_unreachable_draws", 0) or 0),
        ),
        notes=[
            f"{scene} not used: {why}; only the other target is met"
            for scene, why in cd.missing().items()
        ]
        + _gp_notes(sur),
        size=size,
        internals=dict(data=cd, surrogates=sur, problem=problem, result=res),
    )
    _add_fidelity_bias(cal, cd)
    if plots:
        from .plots import write_plots

        out = Path(out_dir or f"calibration-{cd.material}")
        region = confidence_region(problem, res, n_grid=41) if len(cd.scenes) == 2 else None
        cal.plots = write_plots(out, cd, sur, coll, region, cal)
    cal.wall_s = time.perf_counter() - t0
    return cal


def _at_rows_size(size, sur, estimate):
    """Add to each moved scene's record its prediction at the estimate at its rows' own
    size (alpha_s in degrees, rho_s in kg/m^3), beside the moved one."""
    for scene, attr in _SURROGATE.items():
        i = size.get(scene)
        if not i or not i["moved"]:
            continue
        model = getattr(sur, attr)
        x = np.array([[*estimate, i["level_ratio"]]])
        v = float(model.trend_.predict(x)[0])
        i["at_rows_size"] = math.degrees(math.atan(v)) if scene == "repose" else v


def _add_fidelity_bias(cal, cd):
    """State how far each scene's level lies from more faithful scenes, where a fidelity
    study measured it (:mod:`.fidelity_bias`); nothing is corrected."""
    from .fidelity_bias import fidelity_biases, note

    for scene in cd.scenes:
        level = cd.fidelity_of(scene)
        rows = cd.rows[(cd.rows["scene"] == scene) & (cd.rows["fidelity"] == level)]
        if rows.empty:
            continue
        biases = [dict(b, level=level) for b in fidelity_biases(cd.material, scene, rows)]
        if cal.size.get(scene, {}).get("moved"):  # the size is corrected, not stated
            biases = [
                dict(b, items=[i for i in b["items"] if not i["against"].startswith("full size")])
                for b in biases
            ]
            biases = [b for b in biases if b["items"]]
        if biases:
            cal.fidelity_bias[scene] = biases
            cal.notes += [note(b, scene) for b in biases]


def to_json(cal):
    """The record as JSON text (NaN written as null)."""

    def clean(o):
        if isinstance(o, float) and not math.isfinite(o):
            return None
        if isinstance(o, dict):
            return {k: clean(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [clean(v) for v in o]
        if isinstance(o, (np.floating, np.integer)):
            return clean(o.item())
        return o

    return json.dumps(clean(cal.to_dict()), indent=2)


__all__ = ["Calibration", "CalibrationData", "calibrate", "to_json"]
