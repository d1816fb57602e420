"""Regenerate the shipped sweep datasets in ``datasets/generated/`` from scratch, or resume.

Each dataset is one ``dem sweep`` command, listed in :data:`DATASETS`; this script runs it
(``--print`` shows the command instead). A run already in the CSV is skipped, so the same
command resumes a sweep that was stopped. Usage::

    python datasets/regenerate.py alsi10mg-quick            # one dataset
    python datasets/regenerate.py --all --workers 2         # every dataset, in order
    python datasets/regenerate.py --print --all             # the commands
    python datasets/regenerate.py al2o3-quick --scene bulk-density   # one scene only

``--scene`` runs one scene of a two-scene dataset: the same rows, with the same keys, as the
full command writes for that scene (a later ``--scene`` wins in ``dem sweep``).

The ranges cover the region where this engine's scenes bracket each powder's measured angle
of repose and bulk density (this engine's cohesion is stronger than the paper's EDEM at
equal w_jkr, so w starts near 5e-5 J/m^2 rather than at Table 5's 5e-4), and mu_r runs up to
where the angle saturates (PEEK: up to mu_r = mu_s).
"""

import argparse
import shlex
import sys
from pathlib import Path

from dem.scenes import SCENES

HERE = Path(__file__).resolve().parent

#: name -> the arguments of ``dem sweep`` (the output file is datasets/generated/<name>.csv)
DATASETS = {
    "alsi10mg-quick": "--material AlSi10Mg --scene both --design lhs --n 30 "
    "--mu-r 0.02:0.3 --w-jkr 5e-5:3e-3:log --fidelity quick --replicate 3",
    "al2o3-quick": "--material Al2O3 --scene both --design lhs --n 30 "
    "--mu-r 0.014:0.3 --w-jkr 1e-4:1e-2:log --fidelity quick --replicate 3",
    # PEEK is fed at AlSi10Mg's volume rate (the quick levels' mass rates x 1300/2670): at
    # the mass rate its light, soft particles hit at twice the speed and overlap beyond the
    # engine's 5 % guard (datasets/README.md)
    "peek-quick": "--material PEEK --scene both --design lhs --n 30 "
    "--mu-r 0.05:0.52 --w-jkr 5e-5:4e-3:log --fidelity quick --replicate 3 "
    "--set bulk-density.feed_rate=2.434e-4 --set repose.feed_rate=2.434e-6",
    # the higher fidelity: half the paper's size, k = 1 (size ratio ~ 28), overlapping the
    # cheap designs around the targets
    "alsi10mg-half": "--material AlSi10Mg --scene both --design lhs --n 6 "
    "--mu-r 0.05:0.25 --w-jkr 1e-4:1e-3:log --fidelity half --design-seed 1",
    "al2o3-half": "--material Al2O3 --scene both --design lhs --n 6 "
    "--mu-r 0.05:0.25 --w-jkr 2e-4:3e-3:log --fidelity half --design-seed 1",
    # the half designs' points at the cheap fidelity: the bias between the two levels is
    # then measured point by point, not through a surrogate
    "alsi10mg-quick-overlap": "--material AlSi10Mg --scene both --design lhs --n 6 "
    "--mu-r 0.05:0.25 --w-jkr 1e-4:1e-3:log --fidelity quick --design-seed 1",
    "al2o3-quick-overlap": "--material Al2O3 --scene both --design lhs --n 6 "
    "--mu-r 0.05:0.25 --w-jkr 2e-4:3e-3:log --fidelity quick --design-seed 1",
}


def command(name, extra=()):
    out = HERE / "generated" / f"{name}.csv"
    return ["sweep", *shlex.split(DATASETS[name]), "--out", str(out), *extra]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "names",
        nargs="*",
        choices=sorted(DATASETS) + [[]],
        metavar="NAME",
        help=f"datasets: {', '.join(DATASETS)}",
    )
    ap.add_argument("--all", action="store_true", help="every dataset, in the order above")
    ap.add_argument("--print", action="store_true", help="print the commands only")
    ap.add_argument("--workers", default=None, help="dask LocalCluster workers")
    ap.add_argument(
        "--scene", default=None, choices=sorted(SCENES), help="run only this scene's rows"
    )
    args = ap.parse_args(argv)
    names = list(DATASETS) if args.all else args.names
    if not names:
        ap.error("name a dataset or give --all")
    extra = ["--workers", args.workers] if args.workers else []
    extra += ["--scene", args.scene] if args.scene else []
    from dem.cli import main as dem_main

    status = 0
    for name in names:
        cmd = command(name, extra)
        if args.print:
            print("dem " + " ".join(shlex.quote(c) for c in cmd))
            continue
        print(f"== {name}: dem {' '.join(cmd)}", flush=True)
        status = max(status, dem_main(cmd))
    return status


if __name__ == "__main__":
    sys.exit(main())
