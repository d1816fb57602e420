#!/usr/bin/env python
"""What compiling the step for one contact model saves, on the settled bed of benchmarks/bed.py.

Variants, each a new :class:`dem.Simulation` built from the settled particles of
``benchmarks/bed.py`` (positions, velocities, spins; contact history starts afresh), same walls,
dt and gravity (1 g):

    full, specialised     the default model (JKR, Tsuji, Mindlin, Thornton load, CDT), specialised
    full, generic         the same model, ``specialise=False`` (one step branching at run time)
    w_jkr = 0, spec.      JKR replaced by Hertz (the JKR solver is compiled out)
    mu_r = 0, spec.       rolling friction dropped

Per variant: ``--warmup`` untimed steps (compilation or cache loading, history forming), then
``--rounds`` rounds of ``--steps`` timed steps, the variants interleaved round by round so that
a change of load on a shared machine hits all of them alike; reported are the best and the
median round (particle-steps/s = N * steps / s). All on ``--threads`` numba threads, in one
process. The last line is one JSON object. Contacts per particle (end of the run) are listed:
without cohesion the settled bed relaxes and most contacts open, so the w_jkr = 0 row steps
a different, sparser system, not only a cheaper law.

    python benchmarks/specialisation.py               # N = 10,000, 1 thread
    python benchmarks/specialisation.py --threads 2
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bed  # noqa: E402

import dem  # noqa: E402
import dem_lammps as lp  # noqa: E402

VARIANTS = (  # name, specialise, interaction overrides
    ("full, specialised", True, {}),
    ("full, generic", False, {}),
    ("w_jkr = 0, specialised", True, {"w_jkr": 0.0}),
    ("mu_r = 0, specialised", True, {"mu_r": 0.0}),
)


def build(settled, box, params, specialise, overrides):
    prm = dict(params, **overrides)
    ms = bed.materials(prm)
    walls, domain = bed.scene(box)
    p = settled.take(np.arange(settled.n))
    return dem.Simulation(
        p,
        ms,
        prm["dt"],
        domain,
        walls,
        gravity=(0.0, 0.0, -prm["gravity"]),
        energy_guard=None,
        specialise=specialise,
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args(argv)
    params = lp.bed_params()
    path, _, box, _, _ = bed.settled_bed(a.n, a.seed, params, False, 1)
    settled = dem.Simulation.load(path).p
    numba.set_num_threads(a.threads)
    print(
        f"specialisation benchmark: N={settled.n}, {a.threads} thread(s), warmup {a.warmup}, "
        f"{a.rounds} x {a.steps} steps; load {bed.load_average()}",
        flush=True,
    )
    sims, warm_s = {}, {}
    for name, spec, over in VARIANTS:
        sim = build(settled, box, params, spec, over)
        t0 = time.perf_counter()
        sim.run(a.warmup, chunk=a.warmup)
        warm_s[name] = time.perf_counter() - t0
        sims[name] = sim
    rates = {name: [] for name, _, _ in VARIANTS}
    for _ in range(a.rounds):
        for name, _, _ in VARIANTS:
            sim = sims[name]
            t0 = time.perf_counter()
            sim.run(a.steps, chunk=a.steps)
            rates[name].append(sim.p.n * a.steps / (time.perf_counter() - t0))
    ref = max(rates["full, specialised"])
    rows = []
    print(
        f"{'variant':26s} {'model':44s} {'best ps/s':>10s} {'median':>10s} {'vs full spec':>12s}"
        f" {'warmup s':>9s} {'contacts/p':>10s}"
    )
    for name, _, _ in VARIANTS:
        sim = sims[name]
        m = sim.model
        model = f"{m.normal}/{m.damping}/{m.tangential}/{m.friction_load}/{m.rolling}"
        best, med = max(rates[name]), float(np.median(rates[name]))
        rows.append(
            dict(
                variant=name,
                model=model,
                specialised=sim.specialise,
                particle_steps_per_s_best=best,
                particle_steps_per_s_median=med,
                relative_to_full_specialised=best / ref,
                contacts_per_particle=2.0 * sim.contacts() / sim.p.n,
                warmup_s=round(warm_s[name], 2),
            )
        )
        print(
            f"{name:26s} {model:44s} {best:10.3e} {med:10.3e} {best / ref:12.2f} "
            f"{warm_s[name]:9.1f} {2.0 * sim.contacts() / sim.p.n:10.2f}"
        )
    print(
        json.dumps(
            dict(
                benchmark="specialisation",
                particles=settled.n,
                threads=a.threads,
                steps=a.steps,
                rounds=a.rounds,
                rows=rows,
                load_avg_end=bed.load_average(),
                cpus=os.cpu_count(),
            )
        ),
        flush=True,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
