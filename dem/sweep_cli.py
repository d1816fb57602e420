"""``dem sweep``: the command line of :mod:`dem.sweep`.

Example (30 Latin-hypercube points, both scenes, the quick fidelity)::

    dem sweep --material AlSi10Mg --scene both --design lhs --n 30 --mu-r 0.02:0.3 \\
        --w-jkr 5e-5:3e-3:log --fidelity quick --out datasets/generated/alsi10mg-quick.csv

Run the same command again to resume: rows already in the CSV are skipped.
"""

import sys

#: ``--scene`` value that runs every scene of :data:`dem.scenes.SCENES` at each point
ALL = "both"


def add_sweep_parser(sub):
    from .scenes import SCENES
    from .sweep import FIDELITY, SWEPT

    s = sub.add_parser(
        "sweep",
        help="run the scenes over a design, one dataset row per run",
        description="Run the virtual experiments over a design of mu_r, w_jkr (and mu_s, "
        "c_res) on a dask cluster, appending one row per finished run to a CSV "
        "dataset. Rerunning the same command skips what is done; failed runs are "
        "kept with their reason and rerun only with --retry-failed.",
        epilog="Ranges: LOW:HIGH (linear), LOW:HIGH:log, or one VALUE (fixed).",
    )
    s.add_argument("--material", required=True, help="powder from datasets/powders")
    s.add_argument(
        "--scene",
        default=ALL,
        choices=[*SCENES, ALL],
        help=f"scene(s) to run at every point; {ALL}: all of them (default: %(default)s)",
    )
    s.add_argument(
        "--design",
        default="lhs",
        choices=["lhs", "grid"],
        help="Latin hypercube or full grid (default: %(default)s)",
    )
    s.add_argument(
        "--n",
        type=int,
        default=10,
        help="LHS: number of points; grid: values per axis (default: %(default)s)",
    )
    s.add_argument("--design-seed", type=int, default=0, help="seed of the LHS (default: 0)")
    for name in SWEPT:
        s.add_argument(
            "--" + name.replace("_", "-"),
            default=None,
            metavar="RANGE",
            help=f"range of {name}"
            + (" (default: the powder's value)" if name in ("mu_s", "c_res") else ""),
        )
    s.add_argument(
        "--fidelity",
        default="quick",
        choices=sorted(FIDELITY),
        help="named scene sizes: quick (= dem run --quick), half, full (default: %(default)s)",
    )
    s.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="a fixed scene setting (a fidelity knob: scale, coarse_graining, e_scale, "
        "dt_fraction, feed_rate, ...) for every run of the scenes that have it, or for one "
        "scene's runs as SCENE.NAME=VALUE (e.g. repose.feed_rate=2.4e-6)",
    )
    s.add_argument("--seeds", default="0", help="comma-separated seeds of every point (default: 0)")
    s.add_argument(
        "--replicate",
        type=int,
        default=0,
        metavar="N",
        help="the N points nearest the design's centre also run with "
        "--replicate-seeds (seed spread)",
    )
    s.add_argument("--replicate-seeds", default="1,2", help="(default: %(default)s)")
    s.add_argument(
        "--out", required=True, help="dataset CSV (run folders go beside it, in <out>.runs/)"
    )
    s.add_argument(
        "--workers",
        type=int,
        default=None,
        help="LocalCluster workers, one thread each (default: one per core)",
    )
    s.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="use this dask scheduler (e.g. tcp://host:8786) instead of a LocalCluster",
    )
    s.add_argument("--serial", action="store_true", help="run in this process, no dask")
    s.add_argument("--retry-failed", action="store_true", help="rerun failed rows")
    s.add_argument("--dry-run", action="store_true", help="list the runs and stop")
    s.add_argument("--no-progress", action="store_true")
    s.set_defaults(func=_sweep)
    return s


def add_dataset_parser(sub):
    d = sub.add_parser(
        "dataset",
        help="check a sweep dataset and summarise it",
        description="Read sweep datasets with the schema check, and print rows "
        "per status, CPU-hours, the seed spread, the range of the "
        "valid outputs and whether the powder's targets lie in it; with files of several "
        "fidelity levels, also the bias between the levels at the points both ran.",
    )
    d.add_argument("files", nargs="+", help="dataset CSV files")
    d.add_argument(
        "--plot",
        metavar="PNG",
        default=None,
        help="also draw the runs in (w_jkr, mu_r) coloured by their output, the target's "
        "level line and the bias between levels (dem.dataset_plot); one material",
    )
    d.set_defaults(func=_dataset)
    return d


def _dataset(args):
    import pandas as pd

    from .dataset import bias_table, read_dataset, summary
    from .powders import load_powders

    powders = load_powders()
    frames = []
    for f in args.files:
        t = read_dataset(f)
        names = sorted(set(t["material"]))
        for name in names:
            rows = t[t["material"] == name]
            for level in sorted(set(rows["fidelity"])):
                print(f"{f}: {name}, fidelity {level}")
                print(summary(rows[rows["fidelity"] == level], powders.get(name)))
        frames.append(t)
    frame = pd.concat(frames, ignore_index=True)
    table = bias_table(frame)
    if table:
        print(table)
    if args.plot:
        from .dataset_plot import plot_datasets
        from .errors import DemInputError

        materials = sorted(set(frame["material"]))
        if len(materials) != 1:
            raise DemInputError(f"--plot draws one material; the files hold {materials}")
        print(f"plot: {plot_datasets(frame, powders, args.plot)}")
    return 0


def _ints(text, name):
    from .errors import DemInputError

    try:
        values = [int(t) for t in str(text).split(",") if t.strip()]
    except ValueError:
        raise DemInputError(f"--{name} {text!r}: expected comma-separated integers") from None
    if not values or min(values) < 0:
        raise DemInputError(f"--{name} {text!r}: expected integers >= 0")
    return values


def build_sweep(args):
    """The :class:`dem.sweep.Sweep` of parsed ``dem sweep`` arguments."""
    from .cli import _settings
    from .errors import DemInputError
    from .scenes import SCENES
    from .sweep import SWEPT, Axis, Sweep, design, scene_settings, sweep_runs

    axes = [Axis.parse(n, getattr(args, n)) for n in SWEPT if getattr(args, n) is not None]
    if args.replicate < 0:
        raise DemInputError(f"--replicate {args.replicate}: must be >= 0")
    if args.workers is not None and args.workers < 1:
        raise DemInputError(f"--workers {args.workers}: must be >= 1")
    points = design(axes, args.design, args.n, seed=args.design_seed)
    scenes = list(SCENES) if args.scene == ALL else [args.scene]
    fixed = {}
    for item in args.set or ():
        # a setting goes to the scenes that have it (rim_height: the repose table only), or
        # to one scene when named SCENE.NAME (repose.feed_rate)
        name, _, text = item.partition("=")
        name = name.strip().replace("-", "_")
        scene_of, dot, bare = name.rpartition(".")
        owners = [s for s in scenes if (not dot or s == scene_of.replace("_", "-"))]
        owners = [s for s in owners if bare in scene_settings(s)]
        if not owners:
            known = sorted(set().union(*(scene_settings(s) for s in scenes)))
            raise DemInputError(
                f"--set {item!r}: expected NAME=VALUE or SCENE.NAME=VALUE with SCENE one of "
                f"{scenes} and NAME a setting of it: one of {known}"
            )
        value = _settings(SCENES[owners[0]][1], [f"{bare}={text}"])[bare]
        fixed[f"{owners[0]}.{bare}" if dot else bare] = value
    runs = sweep_runs(
        args.material,
        scenes,
        points,
        args.fidelity,
        fixed,
        seeds=_ints(args.seeds, "seeds"),
        replicate=args.replicate,
        replicate_seeds=_ints(args.replicate_seeds, "replicate-seeds"),
    )
    return Sweep(runs, args.out)


def _sweep(args):
    sweep = build_sweep(args)
    todo = sweep.pending(args.retry_failed)
    print(
        f"sweep: {len(sweep.runs)} runs ({len(sweep.runs) - len(todo)} already in "
        f"{sweep.out}), {len(todo)} to run; run folders in {sweep.runs_dir}",
        flush=True,
    )
    if args.dry_run:
        for key, spec in todo:
            shown = ", ".join(
                f"{k}={v:g}"
                for k, v in spec.settings.items()
                if k in ("mu_r", "w_jkr", "mu_s", "c_res", "seed")
            )
            print(f"  {key}  {spec.scene:<13} {shown}")
        return 0
    summary = sweep.run(
        scheduler=args.scheduler,
        workers=args.workers,
        retry_failed=args.retry_failed,
        progress=not args.no_progress,
        serial=args.serial,
    )
    print(
        f"sweep: {summary['done']} done, {summary['failed']} failed (kept with their "
        f"reason), {summary['lost']} lost, {summary['skipped']} skipped; dataset {sweep.out}"
    )
    for line in sweep.log:
        print(f"  lost: {line}", file=sys.stderr)
    if summary["lost"]:
        print(
            "sweep: some runs were lost (a worker died?); run the same command again to "
            "finish them",
            file=sys.stderr,
        )
        return 1
    return 0
