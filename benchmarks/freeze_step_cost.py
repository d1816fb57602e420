"""What a step costs with and without freezing, by process CPU time, on saved scene states.

``--make`` runs the quick cup (AlSi10Mg, mu_r 0.15, w 2.5e-4 J/m^2, seed 0, no freezing)
once and keeps two states in ``--dir``: ``pour.npz`` after 80 chunks (particles falling and
piling) and ``settled.npz`` at its end (the settled cup). Each case then loads a state,
runs ``--warm`` steps (with freezing the calm particles freeze), and times ``--steps``
further steps by :func:`time.process_time` (CPU time of this process, which the other jobs
on a shared machine inflate less than wall time), ``--repeats`` times, each from the state
after the warm-up. ``stirred`` gives every particle of the settled state a seeded random
velocity of 0.03 m/s first (almost nothing freezes); ``frozen`` freezes every particle of
the settled state after the warm-up (with freezing only: what a step costs that has nothing
to integrate). Example (one thread)::

    NUMBA_NUM_THREADS=1 python benchmarks/freeze_step_cost.py --make
    NUMBA_NUM_THREADS=1 python benchmarks/freeze_step_cost.py settled stirred pour
"""

import argparse
import copy
import tempfile
import time
from pathlib import Path

import numpy as np

from dem.freezing import Freezing
from dem.kernels.freeze import FROZEN
from dem.scenes import DEFAULT_POWDER, QUICK, SCENES, powder_spec
from dem.scenes.signals import Interrupted
from dem.simulation import Simulation

CASES = {
    "settled": ("settled.npz", 4000),
    "stirred": ("settled.npz", 4000),
    "pour": ("pour.npz", 2000),
    "frozen": ("settled.npz", 4000),
}


def make_states(folder: Path) -> None:
    """Run the quick cup without freezing; keep ``pour.npz`` (after 80 chunks) and
    ``settled.npz`` (its end) in ``folder``."""
    scene_cls, config_cls = SCENES["bulk-density"]
    cfg = config_cls(
        powder=powder_spec(DEFAULT_POWDER), mu_r=0.15, w_jkr=2.5e-4, seed=0, **QUICK["bulk-density"]
    )
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cup"
        try:
            scene_cls(cfg).run(out, resume=False, progress=False, stop_after_chunks=80)
        except Interrupted:
            pass
        Simulation.load(out / "checkpoint.npz").save(folder / "pour.npz")
        scene_cls(cfg).run(out, resume=True, progress=False)
        Simulation.load(out / "checkpoint.npz").save(folder / "settled.npz")


def warmed(path: Path, freeze: bool, stir: bool, warm: int) -> Simulation:
    """The state at ``path`` after ``warm`` steps, with freezing (default thresholds) or
    without, stirred (random velocities of 0.03 m/s, seed 0) or not."""
    sim = Simulation.load(path)
    sim.set_freezing(Freezing() if freeze else None)
    if stir:
        rng = np.random.default_rng(0)
        d = rng.normal(size=sim.p.v.shape)
        sim.p.v[:] = 0.03 * d / np.linalg.norm(d, axis=1)[:, None]
    sim.run(warm, chunk=500)
    return sim


def cpu_seconds(sim: Simulation, steps: int) -> tuple[float, Simulation]:
    """CPU time [s] of ``steps`` steps (chunks of 500) of a copy of ``sim``, and the copy."""
    s = copy.deepcopy(sim)
    t = time.process_time()
    s.run(steps, chunk=500)
    return time.process_time() - t, s


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", help=f"of {', '.join(CASES)} (default all)")
    ap.add_argument("--dir", default="/tmp/freeze-step-cost")
    ap.add_argument("--make", action="store_true", help="make the two states first")
    ap.add_argument("--warm", type=int, default=1000)
    ap.add_argument("--steps", type=int, help="steps timed (default 4000, pour 2000)")
    ap.add_argument("--repeats", type=int, default=4)
    args = ap.parse_args(argv)
    bad = set(args.cases) - set(CASES)
    if bad:
        ap.error(f"unknown cases {sorted(bad)}: choose from {', '.join(CASES)}")
    folder = Path(args.dir)
    if args.make:
        make_states(folder)
    for case in args.cases or CASES:
        name, steps = CASES[case]
        steps = args.steps or steps
        for freeze in (True,) if case == "frozen" else (False, True):
            sim = warmed(folder / name, freeze, case == "stirred", args.warm)
            if case == "frozen":
                sim._frozen[:, 0] = FROZEN
                sim.p.v[:] = sim.p.w[:] = 0.0
            cpu_seconds(sim, 10)  # compile outside the timing
            times = []
            for _ in range(args.repeats):
                t, end = cpu_seconds(sim, steps)
                times.append(t)
            print(
                f"{case:8s} freeze {'on ' if freeze else 'off'} n {sim.p.n} frozen "
                f"{int(sim.frozen().sum())}->{int(end.frozen().sum())} steps {steps} rebuilds "
                f"{end.rebuilds - sim.rebuilds} integrated {end.integrated - sim.integrated} "
                f"CPU s {' '.join(f'{t:.3f}' for t in times)}",
                flush=True,
            )


if __name__ == "__main__":
    main()
