"""Where a scene with freezing spends its time: per chunk and per phase of the step.

Runs one scene (the quick cup by default) with the scene runner, with freezing on or off,
and logs for every chunk its wall time, particles, frozen particles, how many froze and
woke across the chunk (net, from the masks at the chunk's ends), rebuilds and particle-steps
integrated. Every ``--sample`` chunks it also times, on a copy of the state, the parts of a
step: the whole chunk (:meth:`Simulation.run`), one neighbour-list rebuild
(:func:`dem.kernels.step.rebuild`) and the freeze bookkeeping
(:func:`dem.kernels.freeze.wake_and_freeze`), so that pair and integration work is the
rest. With ``--cprofile`` the Python side is profiled too. Example::

    NUMBA_NUM_THREADS=1 python benchmarks/freeze_profile.py --freeze --sample 10
"""

import argparse
import copy
import cProfile
import json
import pstats
import tempfile
import time
from pathlib import Path

import numpy as np

from dem.freezing import Freezing
from dem.kernels.freeze import wake_and_freeze
from dem.kernels.step import rebuild
from dem.scenes import DEFAULT_POWDER, QUICK, SCENES, powder_spec
from dem.simulation import Simulation


def part_times(sim, reps=20):
    """Seconds of one rebuild and of one wake_and_freeze pass (with its freeze pass) on a
    copy of ``sim``'s state (best of ``reps``)."""
    p, nl = sim.p, sim._nl
    tr, tw = np.inf, np.inf
    for _ in range(3):
        t = time.perf_counter()
        rebuild(
            p.x,
            p.r,
            sim.reach,
            sim.lo,
            sim.cell,
            sim.dims,
            nl["row"],
            nl["pj"],
            nl["hist"],
            nl["active"],
        )
        tr = min(tr, time.perf_counter() - t)
    fr, calm, fs = sim._frozen.copy(), sim._calm.copy(), sim._fstate.copy()
    v, w = p.v.copy(), p.w.copy()
    for _ in range(reps):
        t = time.perf_counter()
        wake_and_freeze(
            p.x,
            v,
            w,
            p.r,
            p.m,
            p.inertia,
            nl["row"],
            nl["pj"],
            nl["pi"],
            nl["rev_row"],
            nl["rev"],
            fr,
            calm,
            fs,
            sim._fprm,
            np.arange(p.n),  # every particle listed: the pass's cost at its largest
            p.n,
            4,
            True,
        )
        tw = min(tw, time.perf_counter() - t)
    return tr, tw


def value(rec):
    """The scene's measured value: rho_s [g/cm^3] or alpha_s [deg]."""
    res = rec["result"]
    return res.get("bulk_density_g_cm3", res.get("angle_of_repose_deg"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="bulk-density", choices=sorted(SCENES))
    ap.add_argument("--freeze", action="store_true")
    ap.add_argument("--freeze-speed", type=float, default=Freezing.speed)
    ap.add_argument("--freeze-steps", type=int, default=Freezing.steps)
    ap.add_argument("--wake-force", type=float, default=Freezing.wake_force)
    ap.add_argument("--sample", type=int, default=0, help="time the parts every N chunks")
    ap.add_argument("--cprofile", action="store_true")
    ap.add_argument("--json", help="write the chunk log here")
    args = ap.parse_args(argv)
    scene_cls, config_cls = SCENES[args.scene]
    opts = dict(QUICK[args.scene])
    if args.freeze:
        opts.update(
            freeze_speed=args.freeze_speed,
            freeze_steps=args.freeze_steps,
            wake_force=args.wake_force,
        )
    cfg = config_cls(powder=powder_spec(DEFAULT_POWDER), mu_r=0.15, w_jkr=2.5e-4, seed=0, **opts)
    log = []
    original = Simulation._advance

    def logged(sim, n):
        f0, rb0, it0 = sim.frozen(), sim.rebuilds, sim.integrated
        t = time.perf_counter()
        done = original(sim, n)
        wall = time.perf_counter() - t
        f1 = sim.frozen()
        m = min(len(f0), len(f1))  # particles added or removed between chunks
        row = dict(
            t=sim.time,
            wall=wall,
            n=int(sim.p.n),
            frozen=int(f1.sum()),
            froze=int((~f0[:m] & f1[:m]).sum()),
            woke=int((f0[:m] & ~f1[:m]).sum()),
            rebuilds=sim.rebuilds - rb0,
            integrated=sim.integrated - it0,
        )
        if args.sample and len(log) % args.sample == 0 and sim.p.n:
            row["rebuild_s"], row["wake_freeze_s"] = part_times(copy.deepcopy(sim))
        log.append(row)
        return done

    Simulation._advance = logged
    prof = cProfile.Profile() if args.cprofile else None
    with tempfile.TemporaryDirectory() as tmp:
        # compile outside the timed run
        try:
            scene_cls(cfg).run(Path(tmp) / "w", resume=False, progress=False, stop_after_chunks=3)
        except Exception:  # noqa: BLE001 - the warm-up stops with Interrupted
            pass
        log.clear()
        t0 = time.perf_counter()
        if prof:
            prof.enable()
        rec = scene_cls(cfg).run(Path(tmp) / "r", resume=False, progress=False)
        if prof:
            prof.disable()
        total = time.perf_counter() - t0
    for i, row in enumerate(log):
        if i % 10 == 0 or "rebuild_s" in row:
            extra = (
                f" rebuild {row['rebuild_s'] * 1e3:.1f} ms, wake/freeze "
                f"{row['wake_freeze_s'] * 1e3:.2f} ms"
                if "rebuild_s" in row
                else ""
            )
            print(
                f"t {row['t']:.4f} s  wall {row['wall']:.3f} s  n {row['n']:5d}  frozen "
                f"{row['frozen']:5d}  +{row['froze']:4d} -{row['woke']:4d}  rebuilds "
                f"{row['rebuilds']:3d}  integrated {row['integrated']:8d}{extra}"
            )
    print(
        f"total {total:.1f} s, in steps {sum(r['wall'] for r in log):.1f} s, chunks {len(log)}, "
        f"rebuilds {rec['rebuilds']}, steps {rec['steps']}, particle-steps "
        f"{rec['particle_steps']:.4g}, integrated {rec['integrated_particle_steps']:.4g}, "
        f"froze {sum(r['froze'] for r in log)}, woke {sum(r['woke'] for r in log)}, "
        f"result {value(rec)}"
    )
    for phase, c in rec["phase_cost"].items():
        print(
            f"  {phase}: wall {c['wall_s']:.1f} s, {c['steps']} steps, active "
            f"{c['active_fraction']:.3f}, {c['rebuilds']} rebuilds"
        )
    if prof:
        pstats.Stats(prof).sort_stats("cumulative").print_stats(25)
    if args.json:
        Path(args.json).write_text(json.dumps(dict(log=log, record=rec), default=str))


if __name__ == "__main__":
    main()
