"""The same scene under each modelling choice, and on LAMMPS (issue 12): ``dem study
models``.

The reference is our engine with the sub-models LAMMPS also has (:data:`LIKE_FOR_LIKE`:
JKR broken at the force minimum with the Thornton load, viscoelastic damping, EPSD
rolling). Each variant (:data:`VARIANTS`) changes one thing from it: the engine that
advances the dynamics (LAMMPS, its ``sds`` rolling standing for EPSD), or one of our
sub-models back to our default (Tsuji damping, CDT rolling, JKR held down to delta_c), or
the torsion EPSD leaves free (Marshall twisting, on either engine, and on ours with the
far stiffer spring LAMMPS builds for it, ``twisting-lammps-spring``). So
each row of the report is the effect of one modelling difference, with its seed spread, and
``ours-default`` is what a plain ``dem run`` gives. Walls differ between the engines in
LAMMPS alone (curvature, the history at a rim): their effect is inside ``lammps``.

Every run goes through :class:`dem.sweep.Sweep`: keyed by its inputs, resumable, one row
per run in ``datasets/studies/models-<material>-<scene>.csv``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from ..dataset import MODEL_DEFAULTS
from ..errors import DemInputError

#: the sub-models both engines have
LIKE_FOR_LIKE = dict(cohesion="jkr-fmin-thornton", damping="viscoelastic", rolling="epsd")

#: each variant: what it changes from the like-for-like reference on our engine
VARIANTS = {
    "reference": {},
    "lammps": dict(backend="lammps"),
    "damping-tsuji": dict(damping="tsuji"),
    "rolling-cdt": dict(rolling="cdt"),
    "break-delta-c": dict(cohesion="jkr-thornton"),
    "ours-default": dict(cohesion="jkr-thornton", damping="tsuji", rolling="cdt"),
    "twisting": dict(twisting="marshall"),
    "lammps-twisting": dict(backend="lammps", twisting="marshall"),
    "twisting-lammps-spring": dict(twisting="marshall-lammps"),
    # LAMMPS's rolling and twist springs in our engine: against lammps-twisting, whose deck
    # is the same, the engines differ in the integrator and the walls alone
    "sds-lammps-spring": dict(rolling="sds", twisting="marshall-lammps"),
}

#: variants that change the cohesion model, meaningless without cohesion
COHESIVE_ONLY = ("break-delta-c",)

#: issue 12's three points (mu_r, w_jkr [J/m^2]): no cohesion, near AlSi10Mg's targets,
#: Table 5's mid values
POINTS = ((0.15, 0.0), (0.15, 2.5e-4), (0.07, 2e-3))


def variant_settings(name: str) -> dict:
    """The model settings of a variant (the reference's, changed by the variant)."""
    if name not in VARIANTS:
        raise DemInputError(f"--variant {name!r} is unknown; allowed: {sorted(VARIANTS)}")
    return {**MODEL_DEFAULTS, **LIKE_FOR_LIKE, **VARIANTS[name]}


def parse_point(text: str) -> tuple[float, float]:
    """``"0.15,2.5e-4"`` -> ``(0.15, 2.5e-4)`` (mu_r, w_jkr [J/m^2])."""
    try:
        mu_r, w = (float(v) for v in str(text).split(","))
    except ValueError:
        raise DemInputError(f"--point {text!r}: expected MU_R,W_JKR, e.g. 0.15,2.5e-4") from None
    if not (0 <= mu_r and 0 <= w and math.isfinite(mu_r + w)):
        raise DemInputError(f"--point {text!r}: mu_r and w_jkr must be finite and >= 0")
    return mu_r, w


def plan(
    material, scene, points=POINTS, seeds=(0, 1, 2), variants=VARIANTS, base="quick", extra=None
):
    """The runs of the study as ``(variant, (mu_r, w_jkr), seed, RunSpec)``, seed round by
    seed round (a study stopped early has every cell once before it repeats one), the
    points in the order given."""
    from ..sweep import RunSpec, fidelity_settings

    runs = []
    for seed in dict.fromkeys(int(s) for s in seeds):
        for mu_r, w in points:
            for name in variants:
                if w == 0 and name in COHESIVE_ONLY:
                    continue
                settings = {**fidelity_settings(base, scene), **(extra or {})}
                settings.update(variant_settings(name), mu_r=mu_r, w_jkr=w, seed=seed)
                runs.append((name, (mu_r, w), seed, RunSpec(scene, material, settings, base)))
    return runs


def study_path(material: str, scene: str, folder: str | Path = "datasets/studies") -> Path:
    """``datasets/studies/models-<material>-<scene>.csv``."""
    return Path(folder) / f"models-{material}-{scene}.csv"


def variant_of(row) -> str | None:
    """The variant a dataset row ran (None: none of :data:`VARIANTS`)."""
    have = {k: row.get(k) for k in MODEL_DEFAULTS}
    have = {k: (v if isinstance(v, str) and v else MODEL_DEFAULTS[k]) for k, v in have.items()}
    for name in VARIANTS:
        if variant_settings(name) == have:
            return name
    return None


def table(frame, scene: str):
    """One row per fidelity level (``quick``, ``half``, ...), point and variant: runs, valid
    runs, the mean and sd of the output (alpha_s [deg] or rho_s [kg/m^3]), its difference
    from the reference at that level and point (± the standard error of the difference of
    two means), the same difference paired by seed (the mean of the per-seed differences ±
    its standard error, over the seeds valid in both: a seed feeds the same particles to
    every variant, so pairing takes the feed's share of the spread out), the failure
    reasons, the mean wall time and particle-steps per second."""
    import pandas as pd

    col = "alpha_s_deg" if scene == "repose" else "rho_s"
    f = frame[frame["scene"] == scene].copy()
    f["variant"] = [variant_of(r) for r in f.to_dict("records")]
    f = f[f["variant"].notna()]
    if "fidelity" not in f:
        f["fidelity"] = ""
    f["fidelity"] = f["fidelity"].fillna("").astype(str)
    out = []
    for (level, mu_r, w), g in f.groupby(["fidelity", "mu_r", "w_jkr"], sort=False):
        cells = {}
        for name in VARIANTS:
            runs = g[g["variant"] == name]
            if runs.empty:
                continue
            ok = runs[runs["status"] == "ok"].set_index("seed")[col]
            bad = runs[runs["status"] != "ok"]
            reasons = sorted({_why(r) for r in bad.to_dict("records")})
            cells[name] = dict(
                fidelity=level, mu_r=mu_r, w_jkr=w, variant=name, runs=len(runs), ok=len(ok),
                mean=ok.mean() if len(ok) else math.nan,
                sd=ok.std() if len(ok) > 1 else math.nan,
                wall_s=runs["wall_s"].mean(),
                speed=(runs["particle_steps"] / runs["wall_s"]).mean(),
                failed=", ".join(reasons), values=ok,
            )  # fmt: skip
        ref = cells.get("reference")
        for c in cells.values():
            c["diff"], c["diff_se"] = _difference(c, ref, scene)
            c["paired"], c["paired_se"], c["pairs"] = _paired(c, ref, scene)
            out.append(c)
    return pd.DataFrame(out).drop(columns="values", errors="ignore")


def _why(row) -> str:
    """A run's status, with the start of its reason when it failed."""
    reason = row.get("status_reason")
    if row["status"] != "failed" or not isinstance(reason, str):
        return str(row["status"])
    # "DemInputError: bulk-density: phase 'settle' not finished ...; raise ..." -> the cause
    cause = reason.split(";")[0].split(": ")[-1]
    return f"failed ({cause[:80]})"


def _difference(cell, ref, scene):
    """The cell's mean minus the reference's, in degrees or in % of the reference, with the
    standard error of the difference (NaN where either side has no valid run; the error NaN
    where either has one)."""
    if ref is None or not cell["ok"] or not ref["ok"] or cell is ref:
        return math.nan, math.nan
    diff = cell["mean"] - ref["mean"]
    if min(cell["ok"], ref["ok"]) < 2:  # one run on a side: no spread to quote
        se = math.nan
    else:
        se = math.sqrt(sum(c["sd"] ** 2 / c["ok"] for c in (cell, ref)))
    if scene == "bulk-density":
        diff, se = 100 * diff / ref["mean"], 100 * se / ref["mean"]
    return diff, se


def _paired(cell, ref, scene):
    """The mean of the per-seed differences cell - reference over the seeds valid in both,
    in degrees or in % of the reference's mean, its standard error (NaN below 2 pairs) and
    the number of pairs (NaN, NaN, 0 without a pair)."""
    if ref is None or cell is ref:
        return math.nan, math.nan, 0
    d = (cell["values"] - ref["values"]).dropna()
    if d.empty:
        return math.nan, math.nan, 0
    diff = float(d.mean())
    se = float(d.std() / math.sqrt(len(d))) if len(d) > 1 else math.nan
    if scene == "bulk-density":
        diff, se = 100 * diff / ref["mean"], 100 * se / ref["mean"]
    return diff, se, len(d)


def markdown(tab, scene: str) -> str:
    """The table as markdown, one block per point."""
    unit = "deg" if scene == "repose" else "%"
    value = "alpha_s [deg]" if scene == "repose" else "rho_s [kg/m^3]"
    lines = [
        f"| level | mu_r | w_jkr [J/m^2] | variant | ok/runs | {value} "
        f"| minus reference [{unit}] | paired by seed [{unit}] (pairs) "
        "| wall [s] | particle-steps/s | not ok |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in tab.itertuples():
        mean = _pm(r.mean, r.sd, ".4g")
        diff, paired = _pm(r.diff, r.diff_se, "+.2f"), _pm(r.paired, r.paired_se, "+.2f")
        paired += f" ({r.pairs})" if r.pairs else ""
        lines.append(
            f"| {r.fidelity} | {r.mu_r:g} | {r.w_jkr:g} | {r.variant} | {r.ok}/{r.runs} "
            f"| {mean} | {diff} | {paired} | {r.wall_s:.0f} | {r.speed:.3g} | {r.failed} |"
        )
    return "\n".join(lines)


def _pm(value, err, fmt) -> str:
    """``"v ± e"`` (``"v"`` without an error, ``""`` without a value)."""
    if math.isnan(value):
        return ""
    return f"{value:{fmt}}" + ("" if math.isnan(err) else f" ± {err:.2g}")


def plot(tab, scene: str, path) -> None:
    """One panel per point: each variant's mean ± sd (its runs' spread), the reference's
    band shaded, and the variants without a valid run named at the bottom."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    label = "alpha_s [deg]" if scene == "repose" else "rho_s [kg/m^3]"
    points = list(dict.fromkeys(zip(tab["fidelity"], tab["mu_r"], tab["w_jkr"])))
    fig, axes = plt.subplots(1, len(points), figsize=(3.6 * len(points), 3.6), squeeze=False)
    for ax, (level, mu_r, w) in zip(axes[0], points):
        at = (tab["fidelity"] == level) & (tab["mu_r"] == mu_r) & (tab["w_jkr"] == w)
        cells = tab[at].reset_index(drop=True)
        ref = cells[cells["variant"] == "reference"]
        if len(ref) and ref["ok"].iloc[0]:
            m, sd = ref["mean"].iloc[0], ref["sd"].fillna(0).iloc[0]
            ax.axhspan(m - sd, m + sd, color="0.85", zorder=0)
        ok = cells[cells["ok"] > 0]
        ax.errorbar(ok.index, ok["mean"], yerr=ok["sd"].fillna(0), fmt="o", capsize=3)
        for i, r in cells[cells["ok"] == 0].iterrows():
            where = dict(xycoords=("data", "axes fraction"), ha="center", va="bottom")
            ax.annotate(f"none valid: {r['failed']}", (i, 0.02), rotation=90, fontsize=6, **where)
        ax.set_xticks(cells.index, cells["variant"], rotation=45, ha="right", fontsize=7)
        ax.set_xlim(-0.5, len(cells) - 0.5)
        ax.set_title(f"{level}: mu_r {mu_r:g}, w_jkr {w:g} J/m^2", fontsize=8)
        ax.set_ylabel(label)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def add_models_parser(group):
    p = group.add_parser(
        "models",
        help="one scene under each modelling difference, and on LAMMPS",
        description="Run one scene at each point and seed under the like-for-like "
        "reference (our engine with the sub-models LAMMPS has) and under each variant that "
        "changes one thing from it (LAMMPS as the engine, or one of our sub-models back to "
        "our default); one CSV row per run (resumable), then the table of each variant's "
        "output and its difference from the reference.",
        epilog="variants: "
        + "; ".join(f"{k}: {v or 'like for like'}" for k, v in VARIANTS.items())
        + f". Reference: {LIKE_FOR_LIKE}.",
    )
    from .cli import add_common_arguments

    add_common_arguments(p, "models")
    p.add_argument(
        "--point", action="append", default=None, metavar="MU_R,W_JKR",
        help="a point (repeat; default: " + "; ".join(f"{m:g},{w:g}" for m, w in POINTS) + ")",
    )  # fmt: skip
    p.add_argument(
        "--variant", action="append", default=None, help="a variant (repeat; default: all)"
    )
    p.set_defaults(func=_models)
    return p


def _models(args):
    from ..cli import _settings
    from ..dataset import read_dataset
    from ..scenes import SCENES
    from ..sweep import Sweep
    from .cli import seeds_of

    seeds = seeds_of(args)
    points = [parse_point(t) for t in args.point] if args.point else POINTS
    variants = args.variant or list(VARIANTS)
    for name in variants:
        variant_settings(name)
    extra = _settings(SCENES[args.scene][1], args.set)
    runs = plan(args.material, args.scene, points, seeds, variants, args.base, extra)
    out = Path(args.out) if args.out else study_path(args.material, args.scene)
    sweep = Sweep([spec for *_, spec in runs], out)
    if args.dry_run:
        for name, (mu_r, w), seed, _ in runs:
            print(f"mu_r {mu_r:<6g} w_jkr {w:<8g} {name:<14} seed {seed}")
        print(f"{len(sweep.runs)} distinct runs, {len(sweep.pending())} pending -> {out}")
        return 0
    if not args.report_only:
        t0 = time.perf_counter()
        s = sweep.run(serial=True, progress=not args.no_progress)
        print(f"study: {s} in {time.perf_counter() - t0:.0f} s -> {out}")
    if not out.exists():
        print(f"{out}: no rows yet")
        return 0
    tab = table(read_dataset(out, check=False), args.scene)
    print(markdown(tab, args.scene))
    if len(tab):
        png = out.with_suffix(".png")
        plot(tab, args.scene, png)
        print(f"plot: {png}")
    return 0
