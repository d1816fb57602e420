"""How much of a filling cup is at rest: speeds and net accelerations in the middle of the pour.

Runs the cup (default: the quick cup at scale 0.5, k = 2, ~3,700 particles: the ``mid``
size of ``scene_speed.py``; AlSi10Mg, mu_r 0.15, w_jkr 2.5e-4 J/m^2, seed 0) for
``--chunks`` chunks of its pour, without freezing, then takes one more step and prints, per
height band of the pile, the share of particles slower than the freeze speed (speed and
rim speed) and, among those slow ones, their net acceleration |dv/dt| over g: what
:func:`dem.kernels.freeze.calm_now` tests. It is the measurement behind "the filling cup is
not at rest" in ``docs/dem_engine.md`` (Freezing). Example (one thread, ~1 min)::

    NUMBA_NUM_THREADS=1 python benchmarks/rest_in_pour.py
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np

from dem.freezing import Freezing
from dem.scenes import DEFAULT_POWDER, QUICK, SCENES, powder_spec
from dem.scenes.signals import Interrupted
from dem.simulation import Simulation


def pour_state(args, folder: Path) -> Simulation:
    """The cup after ``args.chunks`` chunks of its run (in its pour)."""
    scene_cls, config_cls = SCENES["bulk-density"]
    opts = {**QUICK["bulk-density"], "max_time": 1.0, "scale": args.scale}
    cfg = config_cls(
        powder=powder_spec(args.material), mu_r=args.mu_r, w_jkr=args.w_jkr, seed=0, **opts
    )
    try:
        scene_cls(cfg).run(folder, resume=False, progress=False, stop_after_chunks=args.chunks)
    except Interrupted:
        pass
    return Simulation.load(folder / "checkpoint.npz")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--material", default=DEFAULT_POWDER)
    ap.add_argument("--mu-r", type=float, default=0.15)
    ap.add_argument("--w-jkr", type=float, default=2.5e-4)
    ap.add_argument("--scale", type=float, default=0.5, help="cup scale (k = 2 as quick)")
    ap.add_argument("--chunks", type=int, default=120, help="chunks of 500 steps run first")
    ap.add_argument("--speed", type=float, default=Freezing.speed, help="freeze speed [m/s]")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        sim = pour_state(args, Path(tmp) / "cup")
    p = sim.p
    z, v0 = p.x[:, 2].copy(), p.v.copy()
    slow = np.maximum(np.linalg.norm(p.v, axis=1), np.linalg.norm(p.w, axis=1) * p.r)
    slow = slow < args.speed
    sim.run(1)
    acc = np.linalg.norm(p.v - v0, axis=1) / sim.dt / 9.81
    print(
        f"{args.material}, mu_r {args.mu_r:g}, w_jkr {args.w_jkr:g} J/m^2, cup scale "
        f"{args.scale:g}, k = 2: {p.n} particles at t = {sim.time * 1e3:.2f} ms of the pour; "
        f"freeze speed {args.speed:g} m/s, default freeze force {Freezing.force:g} g"
    )
    top = np.percentile(z, 99)
    print(f"{'height band (of z_99)':<24}{'particles':>10}{'slow':>8}{'|a|/g of slow: p10':>22}"
          f"{'p50':>8}{'p90':>8}{'> force':>9}")  # fmt: skip
    for lo, hi in ((0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.01)):
        band = (z >= lo * top) & (z < hi * top)
        s = band & slow
        q = np.percentile(acc[s], [10, 50, 90]) if s.any() else [np.nan] * 3
        over = float((acc[s] > Freezing.force).mean()) if s.any() else np.nan
        print(
            f"{f'{lo:.2f}-{min(hi, 1):.2f}':<24}{int(band.sum()):>10}"
            f"{slow[band].mean() if band.any() else np.nan:>8.2f}{q[0]:>22.2f}{q[1]:>8.2f}"
            f"{q[2]:>8.2f}{over:>9.2f}"
        )


if __name__ == "__main__":
    main()
