"""The picture of a sweep dataset (``dem dataset FILES --plot OUT.png``): where its runs lie
and what they gave, against the powder's targets.

One panel per scene: the design points in (w_jkr, mu_r), w_jkr on a log axis. A valid run
is a dot coloured by its output (alpha_s [deg] or rho_s [kg/m^3]), its edge black where it
ran at a higher fidelity level than the table's cheapest; a run that is not ``ok`` is a
grey marker, one shape per status (:data:`MARKERS`), named in the legend. Where a target
is given and at least six valid runs of the cheapest level span it, its level line (the
target's value, interpolated over those runs in (log w_jkr, mu_r)) is drawn dashed. With
two fidelity levels a third panel shows the bias between them at the points both ran
(:func:`dem.dataset.level_bias`): degrees for the heap, % for the cup, against w_jkr.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .dataset import level_bias

#: the output column, its label and the powder's target of each scene
OUTPUTS = {
    "repose": ("alpha_s_deg", "alpha_s [deg]", "angle_of_repose"),
    "bulk-density": ("rho_s", "rho_s [kg/m^3]", "bulk_density"),
}


#: the marker of each status that is not ``ok``
MARKERS = {"column": "^", "irregular": "+", "mesa": "s", "no_heap": "v", "failed": "X"}


def _target(powder, scene):
    """The target value of ``scene`` (alpha_s [deg] or rho_s [kg/m^3]), or None."""
    return None if powder is None else float(getattr(powder, OUTPUTS[scene][2]).value)


def _log_w(ax):
    """A log w_jkr axis labelled at its decades only (minor labels crowd a short range)."""
    from matplotlib.ticker import NullFormatter

    ax.set_xscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("w_jkr [J/m^2]")


def _scene_panel(ax, rows, scene, target, cheapest):
    col, label, _ = OUTPUTS[scene]
    ok = rows[rows["status"] == "ok"]
    bad = rows[rows["status"] != "ok"]
    for status, group in bad.groupby("status"):
        marker = MARKERS.get(status, "x")
        ax.scatter(group["w_jkr"], group["mu_r"], marker=marker, color="0.55", s=22, label=status)
    if len(ok):
        fine = ok["fidelity"] != cheapest
        dots = ax.scatter(
            ok["w_jkr"],
            ok["mu_r"],
            c=ok[col],
            cmap="viridis",
            s=36,
            edgecolors=np.where(fine, "black", "none"),
            linewidths=1.2,
        )
        ax.figure.colorbar(dots, ax=ax, label=label)
        base = ok[~fine]
        lo, hi = (base[col].min(), base[col].max()) if len(base) else (np.nan, np.nan)
        if target is not None and len(base) >= 6 and lo < target < hi:
            from matplotlib.tri import Triangulation

            w, mu = base["w_jkr"].to_numpy(), base["mu_r"].to_numpy()
            # triangles of the log-w plane, drawn on the log axis
            tri = Triangulation(w, mu, Triangulation(np.log10(w), mu).triangles)
            ax.tricontour(tri, base[col], levels=[target], colors="crimson", linestyles="dashed")
            ax.plot([], [], "--", color="crimson", label=f"target {target:g}")
    _log_w(ax)
    ax.set_ylabel("mu_r [-]")
    title = f"{scene}: {len(ok)} valid of {len(rows)}"
    if target is not None and not (len(ok) and ok[col].min() < target < ok[col].max()):
        title += f"; target {target:g} outside the valid runs"
    ax.set_title(title, fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="best")


def plot_datasets(frame, powders, out) -> Path:
    """Draw the coverage of ``frame`` (the rows of one or more dataset files of one material)
    to ``out`` (PNG); ``powders`` maps a material name to its :class:`dem.powders.Powder`
    (for the targets). Returns the path written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    material = sorted(set(frame["material"]))[0]
    rows = frame[frame["material"] == material]
    order = rows.groupby("fidelity")["size_ratio"].median().sort_values()
    cheapest = order.index[0]
    scenes = [s for s in OUTPUTS if (rows["scene"] == s).any()]
    bias = level_bias(rows) if len(order) > 1 else None
    panels = len(scenes) + (1 if bias is not None and len(bias) else 0)
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 4.2), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        target = _target(powders.get(material), scene)
        _scene_panel(ax, rows[rows["scene"] == scene], scene, target, cheapest)
    if panels > len(scenes):
        ax = axes[0][-1]
        for scene, group in bias.groupby("scene"):
            unit = "deg" if scene == "repose" else "%"
            ax.plot(group["w_jkr"], group["error"], "o", label=f"{scene} [{unit}]")
        ax.axhline(0.0, color="0.6", lw=0.8)
        _log_w(ax)
        ax.set_ylabel("cheap minus fine")
        ax.set_title(f"bias {cheapest} against {', '.join(order.index[1:])}", fontsize=9)
        ax.legend(fontsize=7)
    fig.suptitle(f"{material}: {len(rows)} runs, levels {', '.join(order.index)}", fontsize=10)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
