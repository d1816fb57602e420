"""``python -m dem_lammps bench [--n N] [--steps S] [--ranks 1 2] [--seed K]``: the LAMMPS
half of the speed benchmark on its own (``benchmarks/bed.py`` runs both engines).

``python -m dem_lammps twobody``: the two-body comparison of both engines
(:func:`dem_lammps.twobody.comparison_rows`) as a markdown table, then one JSON line."""

from __future__ import annotations

import argparse
import json
import sys
import time

from .bed import bed_params, make_test_bed
from .driver import run_lammps_bed


def bench(argv: list[str]) -> int:
    """Build the test bed, settle it once (untimed, on the largest rank count), then time
    ``--steps`` steps from the settled state on each rank count; one JSON line per count."""
    ap = argparse.ArgumentParser(prog="python -m dem_lammps bench")
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--collapse-steps", type=int, default=8000)
    ap.add_argument("--relax-steps", type=int, default=4000)
    a = ap.parse_args(argv)
    params = bed_params()
    pos, r, box = make_test_bed(a.n, seed=a.seed)
    t0 = time.perf_counter()
    settled = run_lammps_bed(
        pos,
        r,
        box,
        params,
        n_steps=0,
        nprocs=max(a.ranks),
        settle_stages=[(a.collapse_steps, 100.0, 0.0), (a.relax_steps, 1.0, 1.0)],
    )
    print(
        f"settled {a.n} particles in {time.perf_counter() - t0:.1f} s: "
        f"{settled['contacts_per_particle']:.2f} p-p contacts/particle",
        flush=True,
    )
    for nr in a.ranks:
        res = run_lammps_bed(settled["positions"], r, box, params, n_steps=a.steps, nprocs=nr)
        row = {
            k: res[k]
            for k in (
                "particles",
                "steps",
                "ranks",
                "wall_s",
                "loop_s",
                "particle_steps_per_s",
                "particle_steps_per_s_wall",
                "contacts_per_particle_start",
                "contacts_per_particle",
                "lammps_version",
            )
        }
        print(json.dumps(row), flush=True)
    return 0


def twobody(argv: list[str]) -> int:
    """Print the two-body comparison table (``docs/lammps.md``) and its rows as JSON."""
    from .twobody import comparison_rows  # noqa: PLC0415

    rows = comparison_rows()

    def fmt(x):
        return "" if x is None else f"{x:.5g}"

    print("| case | quantity | unit | ours | LAMMPS | ours/LAMMPS - 1 | theory |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        rel = "" if r["rel_diff"] is None else f"{100 * r['rel_diff']:+.3f} %"
        print(
            f"| {r['case']} | {r['quantity']} | {r['unit']} | {fmt(r['ours'])} | "
            f"{fmt(r['lammps'])} | {rel} | {fmt(r['theory'])} |"
        )
    print(json.dumps(rows), flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m dem_lammps``."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] == "bench":
        return bench(argv[1:])
    if argv and argv[0] == "twobody":
        return twobody(argv[1:])
    print(
        "usage: python -m dem_lammps bench [--n N --steps S --ranks 1 2 --seed K]\n"
        "       python -m dem_lammps twobody\n"
        "(the MPI worker is python -m dem_lammps.worker CONFIG.json)",
        file=sys.stderr,
    )
    return 2
