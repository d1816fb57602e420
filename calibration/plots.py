"""The pictures of a calibration (PNG, matplotlib's Agg backend).

* ``pi_diagram.png``: the paired rows in the paper's groups, Pi_rho_sK against
  Pi_alpha_sK (log-log, the analogue of the paper's Fig. 12), with the law fitted here and
  the published one; beside it the dimensionless collapse, measured against predicted
  rho_s/rho.
* ``rho_s_vs_w.png``: rho_s against w_jkr at constant mu_r (the analogue of the paper's
  Fig. 8): the GP's lines at a few mu_r with their 95 % bands, the rows coloured by mu_r,
  the target band; and the same for the angle of repose.
* ``confidence_region.png``: the joint 95 % region of (mu_r, w_jkr) with the estimate and
  the rows the surrogates were fitted to.
"""

from pathlib import Path

import numpy as np

from pidim import plot_confidence_region
from pidim.paper import C1, C2

from .fit import dimensionless_columns, paper_columns


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def pi_diagram(path, cd, coll):
    plt = _plt()
    pairs = cd.pairs()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), dpi=120)
    ax = axes[0]
    if len(pairs):
        xa, yr, K, _ = paper_columns(pairs)
        sc = ax.scatter(xa, yr, c=pairs["mu_r"], cmap="viridis", s=18, label="rows (both scenes)")
        fig.colorbar(sc, ax=ax, label="mu_r")
        grid = np.geomspace(xa.min(), xa.max(), 50)
        fitted = next((c for c in coll if c.name == "paper groups, fitted"), None)
        if fitted is not None:
            ax.plot(
                grid, fitted.model.c1_ * grid**fitted.model.c2_, "k-", label=f"fitted: {fitted.law}"
            )
        ax.plot(grid, C1 * grid**C2, "r--", label=f"published: C1 = {C1}, C2 = {C2}")
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.set_xlabel("Pi_alpha_sK (SI)")
    ax.set_ylabel("Pi_rho_sK (SI)")
    level = cd.pair_level()
    ax.set_title(f"{cd.material}, paper's groups (dimensional)" + (f", {level}" if level else ""))
    ax.legend(fontsize=7)
    ax = axes[1]
    dl = next((c for c in coll if c.name == "dimensionless set"), None)
    if dl is not None:
        X, y = dimensionless_columns(pairs)
        pred = dl.model.predict(X)
        ax.scatter(pred, y, c=pairs["mu_r"], cmap="viridis", s=18)
        lim = [min(pred.min(), y.min()) * 0.95, max(pred.max(), y.max()) * 1.05]
        ax.plot(lim, lim, "k-", lw=1)
        ax.set_title(dl.law, fontsize=8)
    ax.set_xlabel("predicted rho_s / rho")
    ax.set_ylabel("measured rho_s / rho")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _not_ok(cd, scene):
    """The rows of ``scene`` at its calibrated level whose measurement failed its validity
    check (a column, a mesa, a blocked feeder), with their status."""
    r = cd.rows
    return r[
        (r["scene"] == scene) & (r["status"] != "ok") & (r["fidelity"] == cd.fidelity_of(scene))
    ]


def _level_name(cd, scene):
    """A scene's level for a title: ``quick``, or ``half, corrected from quick``."""
    fine, cheap = cd.fidelity_of(scene), cd.cheap_of(scene)
    return f"{fine}, corrected from {cheap}" if cheap else fine


def lines_vs_w(path, cd, sur, cal):
    """rho_s(w) and alpha_s(w) at constant mu_r (the paper's Fig. 8). A GP's line is drawn
    only over the w range of its valid rows; the rows that failed their validity check are
    drawn as crosses at what they measured (a column's 'angle' is no angle of repose)."""
    plt = _plt()
    (m0, m1), _ = cd.box()
    mus = np.unique(np.round(np.quantile(np.r_[m0, m1], [0.1, 0.5, 0.9]), 4))
    # the estimate's mu_r replaces a quantile line within 10 % of it (two lines that close
    # look like one)
    mus = np.unique(np.r_[mus[np.abs(mus / cal.mu_r - 1) > 0.1], round(cal.mu_r, 4)])
    cmap = plt.get_cmap("viridis")
    panels = [
        (
            "bulk-density",
            sur.rho,
            cd.cup,
            "rho_s",
            lambda v: v,
            "rho_s [kg/m^3]",
            cal.target.rho_s,
            cal.target.rho_s_pm,
        ),
        (
            "repose",
            sur.alpha,
            cd.repose,
            "alpha_s_deg",
            lambda v: np.degrees(np.arctan(v)),
            "alpha_s [deg]",
            cal.target.alpha_s_deg,
            cal.target.alpha_s_pm,
        ),
    ]
    panels = [p for p in panels if p[1] is not None]  # a scene without valid rows: no panel
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4.2), dpi=120)
    axes = np.atleast_1d(axes)
    titles = {
        "bulk-density": "bulk density against w_jkr",
        "repose": "angle of repose against w_jkr",
    }
    for ax, (scene, model, frame, col, to_y, label, tval, tpm) in zip(axes, panels):
        moved = cal.size.get(scene, {})
        where = f"line {moved['label']}" if moved.get("moved") else _level_name(cd, scene)
        ax.set_title(f"{cd.material} ({where}): {titles[scene]}", fontsize=9)
        w = np.geomspace(frame["w_jkr"].min(), frame["w_jkr"].max(), 60)
        for mu in mus:
            c = cmap((mu - m0) / max(m1 - m0, 1e-12))
            X = np.column_stack([np.full_like(w, mu), w])
            mean, std = model.predict(X, return_std=True)
            ax.plot(w, to_y(mean), color=c, label=f"surrogate, mu_r = {mu:g}")
            ax.fill_between(
                w,
                to_y(mean * np.exp(-1.96 * std)),
                to_y(mean * np.exp(1.96 * std)),
                color=c,
                alpha=0.15,
            )
        fine = cd.level_of(frame) == 1
        for rows, marker, what in (
            (frame[fine], "o", f"DEM rows (valid, {cd.fidelity_of(scene)})"),
            (frame[~fine], "^", f"{cd.cheap_of(scene)} rows (valid; the line corrects them)"),
        ):
            if len(rows):
                ax.scatter(
                    rows["w_jkr"],
                    rows[col],
                    c=rows["mu_r"],
                    cmap="viridis",
                    vmin=m0,
                    vmax=m1,
                    s=16,
                    marker=marker,
                    edgecolors="k",
                    linewidths=0.3,
                    alpha=1.0 if marker == "o" else 0.5,
                    label=what,
                )
        bad = _not_ok(cd, scene)
        bad = bad[np.isfinite(bad[col].to_numpy(float))]
        if len(bad):
            kinds = ", ".join(sorted(set(bad["status"])))
            ax.scatter(
                bad["w_jkr"],
                bad[col],
                marker="x",
                c=bad["mu_r"],
                cmap="viridis",
                vmin=m0,
                vmax=m1,
                s=22,
                label=f"not valid ({kinds}): not fitted",
            )
        ax.axhspan(tval - tpm, tval + tpm, color="r", alpha=0.12, label="target (95 %)")
        ax.axvline(cal.w_jkr, color="r", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_xlabel("w_jkr [J/m^2]")
        ax.set_ylabel(label)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def region_plot(path, cd, region, status="ok"):
    """The joint region with the estimate, the outline of what the data cover (the inverse
    never leaves it) and the rows of both scenes, valid or not."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.8, 4.6), dpi=120)
    plot_confidence_region(ax, region, color="C3")
    if not region.inside.all() and region.inside.any():
        ax.contour(
            region.x,
            region.y,
            region.inside.astype(float),
            levels=[0.5],
            colors=["0.5"],
            linestyles="--",
            linewidths=0.8,
        )
        ax.plot([], [], "--", color="0.5", lw=0.8, label="edge of the data's coverage")
    ax.scatter(cd.cup["mu_r"], cd.cup["w_jkr"], s=10, marker="s", color="0.6", label="cup rows")
    ax.scatter(cd.repose["mu_r"], cd.repose["w_jkr"], s=14, color="C0", label="heaps (valid)")
    bad = _not_ok(cd, "repose")
    if len(bad):
        ax.scatter(
            bad["mu_r"],
            bad["w_jkr"],
            s=18,
            marker="x",
            color="C1",
            label=f"repose not valid ({', '.join(sorted(set(bad['status'])))})",
        )
    ax.set_xlabel("mu_r [-]")
    ax.set_ylabel("w_jkr [J/m^2]")
    title = f"{cd.material}: {region.confidence:.0%} confidence region"
    if status != "ok":
        title += f"\n(target {status}: the estimate is the nearest reachable point)"
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def write_plots(out, cd, sur, coll, region, cal):
    """Write the PNGs into ``out`` (no pi diagram without paired rows, no confidence region
    when ``region`` is None, a one-target calibration); returns their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    if coll:  # rows of both scenes at the same points
        paths.append(out / "pi_diagram.png")
        pi_diagram(paths[-1], cd, coll)
    paths.append(out / "rho_s_vs_w.png")
    lines_vs_w(paths[-1], cd, sur, cal)
    if region is not None:
        paths.append(out / "confidence_region.png")
        region_plot(paths[-1], cd, region, cal.status)
    return [str(p) for p in paths]
