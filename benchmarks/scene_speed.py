"""Scene speed: the same cup and the same heap (fixed seeds), with freezing on and off.

Prints wall time, the process's CPU time [s] (less noisy than the wall time on a loaded
machine; none for a run read from its folder), particle-steps (and those integrated), the
per-phase cost and the measured rho_s and alpha_s of each run; with ``--spread-seeds`` also
the seed-to-seed spread of the unfrozen runs. The last line is JSON with ``speedup_cup``,
``speedup_heap`` (by wall time; ``*_cpu`` by CPU time), ``delta_rho_s_rel`` and
``delta_alpha_s_deg`` (frozen minus unfrozen). Runs resume from, or read, their folders
under ``--out``. Example (the issue's sizes)::

    NUMBA_NUM_THREADS=2 python benchmarks/scene_speed.py --cup half --heap quick
"""

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from dem.freezing import Freezing
from dem.scenes import DEFAULT_POWDER, QUICK, SCENES, powder_spec
from dem.scenes.signals import Interrupted

#: the sizes a scene can run at: the --quick smoke size; ``mid``, the quick cup at scale 0.5
#: (k = 2: size ratio 15, ~8x the quick cup's particles; the heap has no mid size); or the
#: paper's at half and full size
SIZES = {"quick": None, "mid": dict(scale=0.5), "half": dict(scale=0.5), "full": dict(scale=1.0)}


def settings(scene, size):
    if size == "quick":
        return dict(QUICK[scene])
    if size == "mid":
        if scene != "bulk-density":
            raise SystemExit("the mid size is the cup's only")
        return {**QUICK[scene], "max_time": 1.0, **SIZES[size]}
    return dict(SIZES[size])


def run(scene, size, freeze, seed, args, out=None, chunks=None):
    """The record of one run (its folder under ``--out``), or, with ``chunks``, only that
    many chunks of it in ``out`` (a warm-up: the kernels compile or load there, not inside
    a timed run)."""
    scene_cls, config_cls = SCENES[scene]
    opts = settings(scene, size)
    if freeze:
        opts.update(
            freeze_speed=args.freeze_speed,
            freeze_steps=args.freeze_steps,
            wake_force=args.wake_force,
            freeze_force=args.freeze_force,
            wake_speed=args.wake_speed,
            freeze_every=args.freeze_every,
        )
    cfg = config_cls(
        powder=powder_spec(args.material), mu_r=args.mu_r, w_jkr=args.w_jkr, seed=seed, **opts
    )
    tag = f"{scene}-{size}-seed{seed}-{'freeze' if freeze else 'plain'}"
    if chunks is not None:
        try:
            scene_cls(cfg).run(
                Path(out) / tag, resume=False, progress=False, stop_after_chunks=chunks
            )
        except Interrupted:
            pass
        return None
    cpu = time.process_time()
    rec = scene_cls(cfg).run(Path(args.out) / tag, progress=not args.no_progress)
    cpu = time.process_time() - cpu
    rec["cpu_s"] = cpu if cpu > 0.05 * rec["wall_time_s"] else None  # None: read, not run
    return rec


def warm_up(scene, size, args):
    """Compile (or load) the steps of a scene, with and without freezing, in this process,
    so that the timed runs' wall times hold no compilation. The first chunks of a feeding
    scene may have no particles yet: it runs until the step has run on some."""
    with tempfile.TemporaryDirectory() as tmp:
        for freeze in (False, True):
            run(scene, size, freeze, args.seed, args, out=tmp, chunks=3)


def value(rec):
    res = rec["result"]
    return res.get("angle_of_repose_deg", res.get("bulk_density_g_cm3"))


def show(name, rec):
    print(
        f"{name:<28} {rec['particles_inserted']:>9} {rec['particle_steps']:>12.4g} "
        f"{rec['integrated_particle_steps']:>12.4g} {rec['wall_time_s']:>9.1f} "
        f"{rec['cpu_s'] or float('nan'):>8.1f} {value(rec):>9.4f}  {rec['status']}"
    )
    for phase, c in rec["phase_cost"].items():
        print(
            f"    {phase:<10} wall {c['wall_s']:8.1f} s, {c['steps']:>8} steps, "
            f"{c['particle_steps']:.3g} particle-steps, active {c['active_fraction']:.3f}, "
            f"{c['rebuilds']} rebuilds"
        )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cup", choices=sorted(SIZES), default="half")
    ap.add_argument("--heap", choices=sorted(SIZES), default="quick")
    ap.add_argument("--material", default=DEFAULT_POWDER)
    ap.add_argument("--mu-r", type=float, default=0.15)
    ap.add_argument("--w-jkr", type=float, default=2.5e-4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--spread-seeds", type=int, default=0, help="extra unfrozen seeds")
    ap.add_argument("--freeze-speed", type=float, default=Freezing.speed)
    ap.add_argument("--freeze-steps", type=int, default=Freezing.steps)
    ap.add_argument("--wake-force", type=float, default=Freezing.wake_force)
    ap.add_argument("--freeze-force", type=float, default=Freezing.force)
    ap.add_argument("--wake-speed", type=float, default=None, help="default 5 x freeze speed")
    ap.add_argument("--freeze-every", type=int, default=Freezing.every)
    ap.add_argument("--out", default=str(Path.home() / "pidim-runs" / "scene-speed"))
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument(
        "--only", choices=("cup", "heap"), help="run one scene (the JSON then lacks the other)"
    )
    args = ap.parse_args(argv)
    print(
        f"{args.material}, mu_r {args.mu_r:g}, w_jkr {args.w_jkr:g} J/m^2, seed {args.seed}, "
        f"freeze speed {args.freeze_speed:g} m/s, {args.freeze_steps} steps, force "
        f"{args.freeze_force:g} x weight, every {args.freeze_every} steps; wake force "
        f"{args.wake_force:g} x weight, wake speed {args.wake_speed or 5 * args.freeze_speed:g} m/s"
    )
    print(
        f"{'run':<28} {'inserted':>9} {'p-steps':>12} {'integrated':>12} {'wall [s]':>9} "
        f"{'cpu [s]':>8} {'value':>9}"
    )
    out = {}
    for scene, size, key in (("bulk-density", args.cup, "cup"), ("repose", args.heap, "heap")):
        if args.only not in (None, key):
            continue
        warm_up(scene, size, args)
        recs = {}
        for freeze in (True, False):
            recs[freeze] = run(scene, size, freeze, args.seed, args)
            show(f"{key} {size} {'freeze' if freeze else 'plain'}", recs[freeze])
        spread = [value(recs[False])]
        for s in range(1, args.spread_seeds + 1):
            rec = run(scene, size, False, args.seed + s, args)
            show(f"{key} {size} plain seed {args.seed + s}", rec)
            spread.append(value(rec))
        out[key] = dict(
            speedup=recs[False]["wall_time_s"] / recs[True]["wall_time_s"],
            speedup_cpu=recs[False]["cpu_s"]
            and recs[True]["cpu_s"]
            and (recs[False]["cpu_s"] / recs[True]["cpu_s"]),
            plain=value(recs[False]),
            frozen=value(recs[True]),
            spread=float(np.ptp(spread)) if len(spread) > 1 else None,
            size=size,
        )
    cup, heap = out.get("cup"), out.get("heap")
    summary = dict(
        speedup_cup=cup and cup["speedup"],
        speedup_heap=heap and heap["speedup"],
        speedup_cup_cpu=cup and cup["speedup_cpu"],
        speedup_heap_cpu=heap and heap["speedup_cpu"],
        delta_rho_s_rel=cup and (cup["frozen"] - cup["plain"]) / cup["plain"],
        delta_alpha_s_deg=heap and heap["frozen"] - heap["plain"],
        rho_s_seed_spread_rel=cup and cup["spread"] and cup["spread"] / cup["plain"],
        alpha_s_seed_spread_deg=heap and heap["spread"],
        cup_size=args.cup,
        heap_size=args.heap,
    )
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
