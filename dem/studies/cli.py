"""``dem study``: the command line of :mod:`dem.studies`.

``dem study stability`` runs the stability matrix and writes its CSV;
``dem study fidelity`` runs (or resumes) the fidelity ladders of one scene and writes the
study's CSV, its Pareto plot and recommendation table; ``dem study models`` runs one scene
under each modelling difference and on LAMMPS (:mod:`~dem.studies.models`).
"""

from __future__ import annotations

import time
from pathlib import Path

from ..errors import DemInputError

STABILITY_CSV = "datasets/studies/stability.csv"


def add_study_parser(sub):
    """The ``dem study`` group with its ``stability`` and ``fidelity`` commands."""
    s = sub.add_parser("study", help="engine studies: stability matrix, error against run time")
    group = s.add_subparsers(dest="study", required=True, metavar="study")
    _stability_parser(group)
    from .fidelity_cli import add_fidelity_parser

    add_fidelity_parser(group)
    from .models import add_models_parser

    add_models_parser(group)
    return s


def seeds_of(args) -> list[int]:
    """The seeds a study runs: ``--seed`` as given, else 0..``--seeds``-1."""
    if args.seed:
        bad = [n for n in args.seed if n < 0]
        if bad:
            raise DemInputError(f"--seed {bad[0]}: give a seed >= 0")
        return list(dict.fromkeys(args.seed))
    if args.seeds < 1:
        raise DemInputError(f"--seeds {args.seeds}: give at least 1")
    return list(range(args.seeds))


def add_common_arguments(p, name: str) -> None:
    """The arguments every scene study shares: powder, scene, seeds, base level, fixed
    settings, the CSV (default ``datasets/studies/<name>-...``), report-only, dry run."""
    p.add_argument("--material", default="AlSi10Mg", help="powder (default: %(default)s)")
    p.add_argument("--scene", required=True, choices=["repose", "bulk-density"])
    p.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1 (default: %(default)s)")
    p.add_argument(
        "--seed",
        type=int,
        action="append",
        default=None,
        metavar="N",
        help="run this seed only (repeat; instead of --seeds): e.g. a seed another process "
        "is not running",
    )
    p.add_argument("--base", default="quick", choices=["quick", "half", "full"])
    p.add_argument(
        "--set", action="append", default=None, metavar="NAME=VALUE", help="a fixed setting"
    )
    p.add_argument("--out", default=None, help=f"CSV (default: datasets/studies/{name}-...)")
    p.add_argument("--report-only", action="store_true", help="report what the CSV holds")
    p.add_argument("--dry-run", action="store_true", help="list the runs and stop")
    p.add_argument("--no-progress", action="store_true")


def _stability_parser(group):
    from .stability import CASES

    p = group.add_parser(
        "stability",
        help="run the stability matrix of stiff and extreme cases",
        description="Run every case of the stability matrix (issue 10) on small dedicated "
        "set-ups (a poured bed of 200 AlSi10Mg particles unless the case says otherwise) "
        "and write one CSV row per case: outcome (ok, stopped by a guard, refused at input, "
        "or suspect: completed but a sanity check failed), the guard's cause and knob, the "
        "energy account [J], the largest overlap / smaller radius and the wall time.",
        epilog="cases: " + ", ".join(c.name for c in CASES),
    )
    p.add_argument(
        "--case", action="append", default=None, metavar="NAME", help="run only this case"
    )
    p.add_argument("--fast", action="store_true", help="only the fast cases (the test set)")
    p.add_argument("--out", default=STABILITY_CSV, help="CSV to write (default: %(default)s)")
    p.add_argument(
        "--specialise",
        action="store_true",
        help="compile one step per contact model (faster steps, ~15 s of compilation each)",
    )
    p.add_argument(
        "--report-only", action="store_true", help="print the CSV's table as Markdown and stop"
    )
    p.set_defaults(func=_stability)
    return p


def _read(path) -> list[dict]:
    import pandas as pd

    return pd.read_csv(path, keep_default_na=False).to_dict("records")


def _stability(args):
    from .stability import CASES, markdown, merge_rows, run_matrix, write_rows

    if args.report_only:
        print(markdown(_read(args.out)))
        return 0
    names = args.case or ([c.name for c in CASES if c.fast] if args.fast else None)
    t0 = time.perf_counter()
    rows = run_matrix(names, specialise=args.specialise)
    if args.case and Path(args.out).exists():  # replace those cases' rows, keep the others
        rows = merge_rows(_read(args.out), rows)
    write_rows(rows, args.out)
    bad = [r["case"] for r in rows if r["outcome"] == "suspect"]
    print(f"{len(rows)} cases in {time.perf_counter() - t0:.0f} s -> {args.out}")
    if bad:
        print("suspect (completed with a failed sanity check): " + ", ".join(bad))
    return 0
