"""``dem study fidelity``: run (or resume) the fidelity ladders of one scene, then report.

Example (the time-step and E-scale ladders of the quick cup, three seeds)::

    dem study fidelity --material AlSi10Mg --scene bulk-density --mu-r 0.15 --w-jkr 2.5e-4 \\
        --knob dt_fraction --knob e_scale --seeds 3

Run the same command again to resume: rows already in the CSV are skipped.
"""

from __future__ import annotations

import time
from pathlib import Path


def add_fidelity_parser(group):
    from .fidelity import ALIASES, LADDERS

    p = group.add_parser(
        "fidelity",
        help="error against run time over fidelity ladders",
        description="Run one scene over a ladder of each fidelity knob, the other knobs "
        "held at the reference (the --base sweep fidelity), over several seeds; one CSV row "
        "per run (resumable: a rerun skips what is done), then the rung table, the error "
        "against each ladder's most faithful rung that ran, the Pareto plot and the "
        "recommendation table.",
        epilog="ladders: "
        + "; ".join(f"{k} {','.join(f'{v:g}' for v in r)}" for k, r in LADDERS.items())
        + " (feed_rate: multiples of the reference; freeze_speed [m/s], the resting-particle "
        "threshold, against freezing off, also called " + ", ".join(ALIASES) + ")",
    )
    from .cli import add_common_arguments

    add_common_arguments(p, "fidelity")
    p.add_argument("--mu-r", type=float, default=None, help="rolling friction (default: scene's)")
    p.add_argument("--w-jkr", type=float, default=None, help="surface energy [J/m^2]")
    p.add_argument(
        "--knob",
        action="append",
        default=None,
        help="a knob to ladder (repeat; default: dt_fraction and e_scale)",
    )
    p.add_argument(
        "--ladder", action="append", default=None, metavar="KNOB=V1,V2", help="own rungs"
    )
    p.add_argument(
        "--cost",
        default="wall_s",
        choices=["wall_s", "particle_steps"],
        help="the cost the Pareto front and the recommendation rank by (default: %(default)s)",
    )
    p.set_defaults(func=_fidelity)
    return p


def _extra(args) -> dict:
    from ..cli import _settings
    from ..scenes import SCENES

    extra = _settings(SCENES[args.scene][1], args.set)
    for name in ("mu_r", "w_jkr"):
        if getattr(args, name) is not None:
            extra[name] = getattr(args, name)
    return extra


def _fidelity(args):
    from .cli import seeds_of
    from .fidelity import make_sweep, parse_ladder, plan, reference_settings, study_path

    seeds = seeds_of(args)
    ladders = dict(parse_ladder(t) for t in args.ladder or ())
    knobs = args.knob or list(ladders) or ["dt_fraction", "e_scale"]
    extra = _extra(args)
    rungs = plan(args.material, args.scene, knobs, seeds, args.base, extra, ladders)
    out = Path(args.out) if args.out else study_path(args.material, args.scene)
    sweep = make_sweep(rungs, out)
    if args.dry_run:
        for r in rungs:
            print(f"{r.knob:<16} {r.value:<8g} seed {r.seed}")
        print(f"{len(sweep.runs)} distinct runs, {len(sweep.pending())} pending -> {out}")
        return 0
    if not args.report_only:
        t0 = time.perf_counter()
        s = sweep.run(serial=True, progress=not args.no_progress)
        print(f"study: {s} in {time.perf_counter() - t0:.0f} s -> {out}")
    ref = reference_settings(args.scene, args.base, extra)
    return report(out, args.scene, ref, knobs, args.cost)


def png_path(out: Path, ref: dict) -> Path:
    """The plot of one (mu_r, w_jkr) point of a study, beside its CSV."""
    return out.with_name(f"{out.stem}-mu_r{ref['mu_r']:g}-w{ref['w_jkr']:g}.png")


def report(out: Path, scene: str, ref: dict, knobs, cost: str = "wall_s") -> int:
    """Print the rung table and the recommendation; write the plot beside the CSV."""
    from ..dataset import read_dataset
    from .report import (
        SIZE_KNOBS,
        add_errors,
        markdown,
        plot,
        recommend,
        rung_table,
        size_table,
        size_trend,
    )

    if not out.exists():
        print(f"{out}: no rows yet")
        return 0
    frame = read_dataset(out, check=False)
    table = add_errors(rung_table(frame, scene, ref, knobs), scene)
    print(markdown(table, scene))
    print(f"{scene}: mu_r = {ref['mu_r']:g}, w_jkr = {ref['w_jkr']:g} J/m^2, cost {cost}")
    for r in recommend(table, cost=cost):
        if r["knob"] is None:
            print(f"within {r['tolerance']:g}: no rung")
        else:
            print(
                f"within {r['tolerance']:g}: {r['knob']} = {r['value']:g} "
                f"(error {r['error']:+.2f} ± {r['error_se']:.2g}, {r['wall_s']:.0f} s)"
            )
    if any(k in SIZE_KNOBS for k in knobs or ()):
        sizes = size_table(frame, scene, ref)
        trend = size_trend(sizes, frame)
        if trend is not None:
            _print_reference(sizes, scene, trend, cost)
    png = png_path(out, ref)
    title = f"{scene}, mu_r {ref['mu_r']:g}, w_jkr {ref['w_jkr']:g} J/m^2\n(ref: {_ref_text(ref)})"
    plot(table, scene, png, cost, title)
    print(f"plot: {png}")
    return 0


def _print_reference(sizes, scene, trend, cost) -> None:
    """The extrapolated full-size, k = 1 reference and every size measured against it."""
    from .report import OUTPUT, against_reference, recommend

    unit = OUTPUT[scene][1]
    print(
        f"reference (full size, k = 1: size ratio {trend['target']:.3g}), linear in "
        f"1/size_ratio over {trend['rungs']} (scale, k) pairs: "
        f"{trend['estimate']:.4g} ± {trend['se']:.2g} (chi2/dof {trend['chi2']:.2g})"
    )
    rel = against_reference(sizes, scene, trend)
    print(f"| scale | k | size ratio | seeds | mean ± sd | error [{unit}] ± se | {cost} |")
    print("|---|---|---|---|---|---|---|")
    for _, r in rel.iterrows():
        sd = f" ± {r['sd']:.2g}" if r["n"] > 1 else ""
        print(
            f"| {r['scale']:g} | {r['coarse_graining']:g} | {r['size_ratio']:.3g} | {r['n']} "
            f"| {r['mean']:.4g}{sd} | {r['error']:+.2f} ± {r['error_se']:.2g} | {r[cost]:.3g} |"
        )
    for r in recommend(rel, cost=cost):
        what = (
            "no size"
            if r["knob"] is None
            else f"size ratio {r['value']:.3g} ({r['error']:+.2f} ± {r['error_se']:.2g})"
        )
        print(f"  within {r['tolerance']:g} {unit} of it: {what}")


def _ref_text(ref: dict) -> str:
    return ", ".join(
        f"{k} {ref[k]:g}" for k in ("scale", "coarse_graining", "e_scale", "dt_fraction")
    )
