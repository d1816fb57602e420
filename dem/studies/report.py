"""The fidelity study's report: per-rung statistics over seeds, the error of each rung
against the most faithful rung of its ladder that ran, the Pareto front of error against
wall time, the recommendation table and the plot.

Errors are in degrees for the angle of repose and in per cent for the bulk density; each
carries the standard error of the difference of the two means (from the seed spread), so no
one reads noise as a trend.
"""

from __future__ import annotations

import math

import numpy as np

from .fidelity import BEST, LADDERS, OFF, RELATIVE, reference_value

#: the scene's measured output, its unit, and whether its error is relative (per cent)
OUTPUT = {"repose": ("alpha_s_deg", "deg", False), "bulk-density": ("rho_s", "%", True)}

#: the tolerances of the recommendation table: (1 deg or 1 %), (2 deg or 2 %)
TOLERANCES = (1.0, 2.0)


def _knob_values(frame, ref: dict) -> dict:
    """knob -> the row's value of it (feed_rate as a multiple of the reference's rate)."""
    out = {}
    for knob in LADDERS:
        if knob not in frame.columns:
            continue
        values = frame[knob].astype(float)
        if knob in OFF:  # rows written before the column existed ran with it off
            values = values.fillna(OFF[knob])
        out[knob] = values / ref[knob] if knob in RELATIVE else values
    return out


def _same(a, b) -> bool:
    return bool(np.isclose(a, b, rtol=1e-9, atol=0.0))


def _at_point(frame, ref: dict):
    """The rows at the study's (mu_r, w_jkr) point."""
    point = np.ones(len(frame), dtype=bool)
    for name in ("mu_r", "w_jkr"):
        if name in ref and name in frame.columns:
            point &= np.isclose(frame[name].to_numpy(float), ref[name], rtol=1e-9, atol=0.0)
    return frame[point]


def _others_at_reference(values: dict, ref: dict, knobs, n: int) -> np.ndarray:
    """Which of the ``n`` rows have every knob but ``knobs`` at the reference."""
    at_ref = np.ones(n, dtype=bool)
    for k, v in values.items():
        if k not in knobs:
            at_ref &= np.isclose(v.to_numpy(), reference_value(k, ref), rtol=1e-9)
    return at_ref


def rung_table(frame, scene: str, ref: dict, knobs=None):
    """One row per (knob, rung) of the ladders: n ok seeds, mean and sd of the output, mean
    wall time [s] and particle-steps, and the failed runs' reasons. Only the runs at the
    reference's (mu_r, w_jkr) count; a run belongs to the ladder of knob K when every other
    knob is at the reference (the reference run belongs to every ladder)."""
    import pandas as pd

    col = OUTPUT[scene][0]
    frame = _at_point(frame, ref)
    values = _knob_values(frame, ref)
    rows = []
    for knob in knobs or [k for k in LADDERS if k in values]:
        at_ref = _others_at_reference(values, ref, (knob,), len(frame))
        sub = frame[at_ref]
        for value in sorted(set(values[knob][at_ref])):
            rows.append(
                _rung_row(sub[np.isclose(values[knob][at_ref], value)], knob, value, col, ref)
            )
    return pd.DataFrame(rows)


def _rung_row(runs, knob, value, col, ref):
    ok = runs[runs["status"] == "ok"]
    y = ok[col].astype(float).to_numpy()
    is_ref = _same(value, reference_value(knob, ref))
    failed = runs[runs["status"] != "ok"]
    ratio = runs["size_ratio"].astype(float).mean() if "size_ratio" in runs else math.nan
    reasons = sorted(
        set(f"{s}: {str(r)[:80]}" for s, r in zip(failed["status"], failed["status_reason"]))
    )
    return dict(
        knob=knob,
        value=float(value),
        reference=is_ref,
        n=len(y),
        runs=len(runs),
        mean=float(np.mean(y)) if len(y) else math.nan,
        sd=float(np.std(y, ddof=1)) if len(y) > 1 else math.nan,
        wall_s=float(ok["wall_s"].mean()) if len(ok) else math.nan,
        particle_steps=float(ok["particle_steps"].mean()) if len(ok) else math.nan,
        size_ratio=float(ratio),
        failed="; ".join(reasons),
    )


def add_errors(table, scene: str):
    """Add ``best`` (the ladder's most faithful rung that ran), ``error`` (mean - best's
    mean, in deg or % of best's mean), ``error_se`` (its standard error from the seed
    spreads; NaN with fewer than two seeds on either side; for the best rung itself, the
    standard error of its mean) and ``abs_error``."""
    relative = OUTPUT[scene][2]
    table = table.copy()
    for col in ("best", "error", "error_se", "abs_error"):
        table[col] = math.nan
    for knob, sub in table.groupby("knob"):
        ran = sub[sub["n"] > 0]
        if ran.empty:
            continue
        best = ran.loc[(ran["value"] * BEST[knob]).idxmax()]
        scale = 100.0 / best["mean"] if relative else 1.0
        for i, r in sub.iterrows():
            err = (r["mean"] - best["mean"]) * scale
            own = 0.0 if i == best.name else r["sd"] ** 2 / max(r["n"], 1)
            se = math.sqrt(own + best["sd"] ** 2 / best["n"]) * abs(scale)
            table.loc[i, ["best", "error", "error_se", "abs_error"]] = (
                best["value"],
                err,
                se,
                abs(err),
            )
    return table


#: the cost columns a report may rank by: mean wall time [s] (what a user waits; noisy on
#: a shared machine) or mean particle-steps (the work, independent of the load)
COSTS = ("wall_s", "particle_steps")


def pareto(table, cost: str = "wall_s"):
    """The rungs on the Pareto front of (mean cost, |error|): no other rung is both
    cheaper and closer. Returns a boolean array aligned with ``table``."""
    t = table[cost].to_numpy(float)
    e = table["abs_error"].to_numpy(float)
    front = np.zeros(len(table), dtype=bool)
    for i in range(len(table)):
        if not (np.isfinite(t[i]) and np.isfinite(e[i])):
            continue
        better = (t <= t[i]) & (e <= e[i]) & ((t < t[i]) | (e < e[i]))
        front[i] = not np.any(better & np.isfinite(t) & np.isfinite(e))
    return front


def recommend(table, tolerances=TOLERANCES, cost: str = "wall_s"):
    """The cheapest rung (lowest mean ``cost``) within each tolerance of its ladder's
    best rung: a list of dicts (tolerance, knob, value, error, error_se, wall_s,
    particle_steps), None fields where no rung qualifies. One knob differs from the
    reference per rung; the table does not combine knobs."""
    out = []
    for tol in tolerances:
        ok = table[table["abs_error"] <= tol].sort_values(cost)
        if ok.empty:
            out.append(dict(tolerance=tol, knob=None, value=None))
            continue
        r = ok.iloc[0]
        keys = ("knob", "value", "error", "error_se", "wall_s", "particle_steps")
        out.append({"tolerance": tol, **{k: r[k] for k in keys}})
    return out


def plot(table, scene: str, path, cost: str = "wall_s", title: str | None = None) -> None:
    """|Error| against mean ``cost``, one marker style per knob, the Pareto front joined."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    unit = OUTPUT[scene][1]
    fig, ax = plt.subplots(figsize=(6, 4))
    for knob, sub in table[np.isfinite(table["abs_error"])].groupby("knob"):
        ax.errorbar(
            sub[cost], sub["abs_error"], yerr=sub["error_se"], fmt="o", label=knob, capsize=2
        )
        for _, r in sub.iterrows():
            ax.annotate(f"{r['value']:g}", (r[cost], r["abs_error"]), fontsize=7)
    front = table[pareto(table, cost)].sort_values(cost)
    ax.plot(front[cost], front["abs_error"], "k--", lw=1, label="Pareto front")
    ax.set_xscale("log")
    ax.set_xlabel("wall time per run [s]" if cost == "wall_s" else "particle-steps per run")
    ax.set_ylabel(f"|error| against the ladder's best rung [{unit}]")
    ax.set_title(title or scene, fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def markdown(table, scene: str) -> str:
    """The rung table as Markdown (mean ± sd over n seeds, error ± se, wall time)."""
    unit = OUTPUT[scene][1]
    lines = [
        f"| knob | rung | seeds ok/run | mean ± sd | error [{unit}] ± se | wall [s] "
        "| particle-steps |",
        "|---|---|---|---|---|---|---|",
    ]
    for _, r in table.iterrows():
        ref = " (ref)" if r["reference"] else ""
        lines.append(
            f"| {r['knob']} | {r['value']:g}{ref} | {r['n']}/{r['runs']} "
            f"| {_pm(r['mean'], r['sd'])} | {_pm(r['error'], r['error_se'], '+.2f')} "
            f"| {r['wall_s']:.0f} | {r['particle_steps']:.3g} |"
        )
    return "\n".join(lines)


def _pm(x, s, fmt=".4g") -> str:
    if not np.isfinite(x):
        return "—"
    return f"{x:{fmt}}" + (f" ± {s:.2g}" if np.isfinite(s) else "")


#: the ladders that change the scene's size ratio (scene diameter / coarse-grained d_ref)
SIZE_KNOBS = ("scale", "coarse_graining")


def size_table(frame, scene: str, ref: dict):
    """One row per (scale, coarse_graining) pair that ran with every other knob at the
    reference, the two ladders' rungs and any other pair alike (e.g. a half-size k = 1
    cup): n ok seeds, mean and sd of the output, cost, and its ``size_ratio``."""
    import pandas as pd

    col = OUTPUT[scene][0]
    frame = _at_point(frame, ref)
    if frame.empty or "size_ratio" not in frame.columns:
        return pd.DataFrame()
    sub = frame[_others_at_reference(_knob_values(frame, ref), ref, SIZE_KNOBS, len(frame))]
    rows = []
    for (scale, k), runs in sub.groupby(["scale", "coarse_graining"]):
        row = _rung_row(runs, "scale", scale, col, ref)
        is_ref = _same(scale, ref["scale"]) and _same(k, ref["coarse_graining"])
        rows.append(dict(row, knob="size", value=row["size_ratio"], scale=scale,
                         coarse_graining=k, reference=is_ref))  # fmt: skip
    t = pd.DataFrame(rows)
    return t[t["n"] > 0].sort_values("size_ratio", ignore_index=True) if len(t) else t


def size_trend(sizes, frame):
    """The issue's reference (full size, k = 1) where it does not fit: the means of the
    :func:`size_table` rows fitted linearly against 1 / size_ratio (a wall layer of its own
    packing, ~ d/D of the volume; weighted by the seed spread where every row has one) and
    read at the full-size, k = 1 size ratio.

    Scale and coarse graining both enter because both change the one group size_ratio =
    D / (k d_ref). The target ratio is the paper's scene (:func:`dem.sweep.full_size_diameter`)
    over the rows' ``d_ref``: the quick heap's table is not the paper's at any scale, so
    ``size_ratio * k / scale`` would miss it. Returns a dict
    (estimate, se, rungs, target, chi2 per degree of freedom, NaN without seed spreads),
    or None with fewer than three distinct ratios."""
    sub = sizes
    if len(sub) == 0 or sub["size_ratio"].nunique() < 3:
        return None
    x = 1.0 / sub["size_ratio"].to_numpy(float)
    y = sub["mean"].to_numpy(float)
    se = sub["sd"].to_numpy(float) / np.sqrt(sub["n"].to_numpy(float))
    weighted = bool(np.all(np.isfinite(se) & (se > 0)))
    w = 1.0 / se if weighted else None
    coef, cov = np.polyfit(x, y, 1, w=w, cov="unscaled" if weighted else True)
    chi2 = float(np.sum(((np.polyval(coef, x) - y) / se) ** 2)) / (len(sub) - 2)
    from ..sweep import full_size_diameter

    scenes = sorted(set(frame["scene"]))
    if len(scenes) != 1:
        raise ValueError(f"size_trend takes the rows of one scene, got {scenes}")
    target = full_size_diameter(scenes[0]) / float(np.median(frame["d_ref"].astype(float)))
    g = np.array([1.0 / target, 1.0])
    return dict(
        estimate=float(g @ coef),
        se=float(np.sqrt(g @ cov @ g)),
        rungs=len(sub),
        target=target,
        chi2=chi2 if weighted else math.nan,
        slope=float(coef[0]),
        slope_se=float(np.sqrt(cov[0, 0])),
    )


def size_bias(trend: dict, size_ratio: float) -> tuple[float, float]:
    """(bias, se) of a scene of ``size_ratio`` against the trend's reference, relative
    (a fraction): the fitted line's difference between the two ratios over the reference's
    value, its se from the slope's alone (the intercept cancels)."""
    d = 1.0 / size_ratio - 1.0 / trend["target"]
    return trend["slope"] * d / trend["estimate"], abs(d) * trend["slope_se"] / trend["estimate"]


def against_reference(sizes, scene: str, trend: dict):
    """The :func:`size_table` rows' errors against the extrapolated reference ``trend``
    (deg or %), with standard errors from the row's seed spread and the extrapolation's."""
    relative = OUTPUT[scene][2]
    sub = sizes.copy()
    scale = 100.0 / trend["estimate"] if relative else 1.0
    sub["error"] = (sub["mean"] - trend["estimate"]) * scale
    own = (sub["sd"] ** 2 / sub["n"]).fillna(0.0)
    sub["error_se"] = np.sqrt(own + trend["se"] ** 2) * abs(scale)
    sub["abs_error"] = sub["error"].abs()
    return sub
