"""``pidim calibrate``: calibrate a shipped powder, or your own, from sweep data.

Registered in pidim's command line through the ``pidim.commands`` entry point, so that
``pidim`` itself knows nothing of DEM::

    pidim calibrate AlSi10Mg                       # shipped data and Table 4 targets,
                                                   # predicted at the paper's scene size
    pidim calibrate AlSi10Mg --size-ratio level    # at the rows' own size instead
    pidim calibrate --all                          # the three powders
    pidim calibrate --data my.csv --alpha-s 38 --rho-s 1450 --alpha-s-pm 2 --rho-s-pm 15
    pidim calibrate AlSi10Mg --mu-r 0.15           # also w_jkr alone at a chosen mu_r
    pidim calibrate AlSi10Mg --verify              # run both scenes at the estimate
    pidim calibrate Al2O3 --mu-r 0.14 --verify --verify-seeds 3   # mean of 3 seeds
    pidim calibrate AlSi10Mg --adaptive --budget 20
"""

import sys


def register(sub):
    c = sub.add_parser(
        "calibrate",
        help="find w_jkr and mu_r that meet a powder's angle of repose and bulk "
        "density (from sweep data)",
        description="Fit Gaussian-process surrogates of the angle of repose and the bulk "
        "density over (mu_r, w_jkr) to a sweep dataset, invert them for the "
        "measured targets with Monte Carlo intervals, and report the Π collapses "
        "of the paper's groups and of a dimensionless set.",
    )
    c.add_argument("material", nargs="?", help="a shipped powder (AlSi10Mg, Al2O3, PEEK)")
    c.add_argument("--all", action="store_true", help="calibrate the three shipped powders")
    c.add_argument(
        "--data",
        action="append",
        metavar="FILE",
        help="a dataset CSV in the sweep schema (repeatable); default: the "
        "powder's shipped datasets",
    )
    c.add_argument("--alpha-s", type=float, help="target angle of repose [deg]")
    c.add_argument("--rho-s", type=float, help="target bulk density [kg/m^3]")
    c.add_argument(
        "--alpha-s-pm",
        type=float,
        default=None,
        help="95 %% half-width of the angle [deg] (default: Table 4's, or 2)",
    )
    c.add_argument(
        "--rho-s-pm",
        type=float,
        default=None,
        help="95 %% half-width of the density [kg/m^3] (default: Table 4's, or 1 %%)",
    )
    c.add_argument(
        "--mu-r",
        type=float,
        default=None,
        help="also solve w_jkr alone at this mu_r (the paper's route)",
    )
    c.add_argument(
        "--fidelity",
        default=None,
        help="one fidelity level for every scene, single-level (default: each scene its "
        "own: the level with the most rows, corrected by the finest with a few)",
    )
    c.add_argument(
        "--size-ratio",
        default=None,
        type=_size_ratio,
        help="the scene size to predict at, as scene diameter over particle diameter: "
        "'paper' (the paper's scenes, k = 1; the default), 'level' (the rows' own size; "
        "the default with --fidelity) or a number. A scene is moved there by the trend "
        "in 1/size_ratio that its points run at two sizes give",
    )
    c.add_argument("--draws", type=int, default=300, help="Monte Carlo draws (default: 300)")
    c.add_argument(
        "--out", default=None, help="folder of the plots (default: calibration-<material>)"
    )
    c.add_argument("--no-plots", action="store_true")
    c.add_argument("--json", action="store_true", help="print the record as JSON")
    c.add_argument(
        "--verify",
        action="store_true",
        help="run both DEM scenes at the estimate, each at its calibrated fidelity",
    )
    c.add_argument(
        "--verify-seeds",
        type=int,
        default=1,
        metavar="N",
        help="--verify with N seeds of each scene that has valid rows (mean +- sd; default 1)",
    )
    c.add_argument(
        "--adaptive",
        action="store_true",
        help="let the GP choose DEM runs until the estimate is sure or the budget is spent",
    )
    c.add_argument("--budget", type=int, default=20, help="DEM runs of --adaptive (default 20)")
    c.add_argument("--workers", type=int, default=None, help="dask workers of the DEM runs")
    c.set_defaults(handler=run)
    return c


def _size_ratio(text):
    """``--size-ratio``: 'paper', 'level' or a positive number."""
    import argparse
    import math

    if text in ("paper", "level"):
        return text
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(
            f"--size-ratio {text!r}: allowed 'paper', 'level' or a number > 0"
        )
    return v


def _target(args, material):
    from .data import Target

    if args.alpha_s is None and args.rho_s is None:
        if material is None:
            raise ValueError(
                "give the targets (--alpha-s and --rho-s) for --data without a shipped material"
            )
        t = Target.of(material)
        return Target(
            t.alpha_s_deg,
            args.alpha_s_pm if args.alpha_s_pm is not None else t.alpha_s_pm,
            t.rho_s,
            args.rho_s_pm if args.rho_s_pm is not None else t.rho_s_pm,
        )
    if args.alpha_s is None or args.rho_s is None:
        raise ValueError("give both --alpha-s and --rho-s (or neither, for Table 4's)")
    return Target(
        args.alpha_s,
        2.0 if args.alpha_s_pm is None else args.alpha_s_pm,
        args.rho_s,
        0.01 * args.rho_s if args.rho_s_pm is None else args.rho_s_pm,
    )


def run(args, out=None):
    from pathlib import Path

    from .data import CalibrationError
    from .solve import calibrate, to_json

    out = out or sys.stdout
    if args.all:
        if args.material or args.data:
            raise ValueError("--all calibrates the shipped powders; it takes no material or --data")
        names = ["AlSi10Mg", "Al2O3", "PEEK"]
    elif args.material or args.data:
        names = [args.material]
    else:
        raise ValueError("name a material (AlSi10Mg, Al2O3, PEEK), or give --all or --data")
    if args.draws < 0 or args.budget < 2 or args.verify_seeds < 1:
        raise ValueError("--draws must be >= 0, --budget >= 2 and --verify-seeds >= 1")
    status = 0
    for name in names:
        try:
            target = _target(args, name if not args.data or name else None)
            folder = Path(args.out or f"calibration-{name or 'data'}")

            def once(extra=(), plots=not args.no_plots, name=name, target=target, folder=folder):
                # the shipped files (data None) already include the adaptive rows' file
                data = list(args.data) + list(extra) if args.data else None
                return calibrate(
                    name,
                    data,
                    target,
                    args.mu_r,
                    args.fidelity,
                    args.draws,
                    folder,
                    plots,
                    size_ratio=args.size_ratio,
                )

            if args.adaptive:
                from .runs import adaptive

                cal = once(plots=False)
                cal, _ = adaptive(
                    lambda extra: once(extra), cal.internals["data"], args.budget, args.workers
                )
            else:
                cal = once()
            if args.verify:
                from .runs import verify

                cal.verify = verify(cal, folder, workers=args.workers, seeds=args.verify_seeds)
            if cal.adaptive:
                a = cal.adaptive
                print(
                    f"adaptive: {a['runs']} DEM runs of a budget of {a['budget']}, "
                    f"{'converged' if a['converged'] else 'not converged'}; new rows in "
                    f"{a['dataset']}",
                    file=out,
                )
        except CalibrationError as exc:
            if len(names) == 1:
                raise
            print(f"{name}: not calibrated: {exc}", file=out)
            status = 1
            continue
        print(to_json(cal) if args.json else cal.table(), file=out)
        if len(names) > 1:
            print("", file=out)
    return status
