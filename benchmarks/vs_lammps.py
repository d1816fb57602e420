#!/usr/bin/env python
"""The benchmark bed in both engines on the same cores, in one run: wall times and ratio.

The bed, its parameters, the settling and both timed runs are those of ``benchmarks/bed.py``
(imported, not copied): the settled AlSi10Mg bed (cached under ``$PIDIM_CACHE/bench``), then
for each core count c in ``--cores``, interleaved so that both engines see the same machine
load, ``--steps`` steps of our engine on c numba threads and of LAMMPS on c MPI ranks from
the same settled positions (LAMMPS first steps ``--lammps-settle-steps`` untimed, so that its
contact history forms; ours restarts from the checkpoint, history included). The contact
models are the comparable, not identical, ones of :mod:`dem_lammps` (ours: the default
model, Tsuji + CDT; LAMMPS: viscoelastic + sds).

Printed per core count: both wall times [s] of the timed steps (ours: around ``run``;
LAMMPS: around ``run`` on rank 0, its loop time next to it), both particle-steps per second
and the ratio ours / LAMMPS (> 1: ours faster); the load average before and after each run
(the figures mean little on a loaded machine: say so when quoting them). The last line is
one JSON object.

    python benchmarks/vs_lammps.py --quick            # N = 2000, 500 steps, 1 core
    python benchmarks/vs_lammps.py --cores 1 2        # N = 10,000, 3000 steps
"""

import argparse
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bed  # noqa: E402  (benchmarks/bed.py: the bed, its settling and both timed runs)
import numba  # noqa: E402

import dem_lammps as lp  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--n", type=int, default=None, help="particles (default 10000)")
    ap.add_argument("--steps", type=int, default=None, help="timed steps (default 3000)")
    ap.add_argument("--cores", type=int, nargs="+", default=[1], help="core counts to time")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="N = 2000, 500 steps")
    ap.add_argument("--resettle", action="store_true", help="ignore a cached settled bed")
    ap.add_argument("--chunk", type=int, default=500, help="steps per timed chunk (ours)")
    ap.add_argument("--lammps-settle-steps", type=int, default=500)
    a = ap.parse_args(argv)
    n = a.n if a.n is not None else (2000 if a.quick else 10_000)
    steps = a.steps if a.steps is not None else (500 if a.quick else 3000)
    cores = [c for c in a.cores if 1 <= c <= numba.config.NUMBA_NUM_THREADS]
    if not cores:
        raise SystemExit(f"--cores {a.cores}: none within NUMBA_NUM_THREADS")
    try:
        lp.load_lammps()
    except ImportError as exc:
        raise SystemExit(
            f"LAMMPS is not importable ({exc}): pip install 'lammps>=2025.7.22' mpich"
        ) from None
    load_start = bed.load_average()
    bed.log(
        f"bed in both engines: N={n}, steps={steps}, cores={cores}; load average "
        f"{load_start} on {os.cpu_count()} CPUs"
    )
    params = lp.bed_params()
    compile_s, warm, _ = bed.measure_compile(params)
    bed.log(f"our compile (or cache load): {compile_s:.1f} s")
    path, r, box, settle_s, _ = bed.settled_bed(n, a.seed, params, a.resettle, 1)
    rows = []
    for c in cores:
        ours, _ = bed.time_engine(path, c, steps, a.chunk, compile_s, warm)
        theirs = bed.time_lammps(path, r, box, params, c, steps, a.lammps_settle_steps)
        row = {
            "cores": c,
            "ours_wall_s": ours["elapsed_s"],
            "lammps_wall_s": theirs["wall_s"],
            "lammps_loop_s": theirs["loop_s"],
            "ours_particle_steps_per_s": ours["particle_steps_per_s"],
            "lammps_particle_steps_per_s": theirs["particle_steps_per_s_wall"],
            "ratio_ours_over_lammps": theirs["wall_s"] / ours["elapsed_s"],
            "ours_contacts_per_particle_geometric": ours["contacts_per_particle_geometric"],
            "lammps_contacts_per_particle_geometric": theirs["contacts_per_particle_geometric"],
            "load_avg_ours": ours["load_avg"],
            "load_avg_lammps": theirs["load_avg"],
        }
        rows.append(row)
        bed.log(
            f"{c} core(s): ours {row['ours_wall_s']:.2f} s, LAMMPS {row['lammps_wall_s']:.2f} s "
            f"(loop {row['lammps_loop_s']:.2f} s) for {steps} steps of {n} particles: "
            f"ours/LAMMPS speed {row['ratio_ours_over_lammps']:.2f}"
        )
    summary = {
        "benchmark": "vs_lammps",
        "particles": n,
        "steps": steps,
        "seed": a.seed,
        "rows": rows,
        "ratio_ours_over_lammps": {str(r_["cores"]): r_["ratio_ours_over_lammps"] for r_ in rows},
        "compile_s": round(compile_s, 2),
        "settle_s": None if settle_s is None else round(settle_s, 1),
        "lammps_version": theirs["lammps_version"],
        "load_avg_start": load_start,
        "load_avg_end": bed.load_average(),
        "cpus": os.cpu_count(),
    }
    print(json.dumps(summary), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
