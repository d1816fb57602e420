#!/usr/bin/env python
"""The quick cup (and, with ``--heap``, the quick heap) on both engines with the same seed.

Each scene runs once on our engine and once on LAMMPS (``backend="lammps"``,
:mod:`dem_lammps.scene_backend`), interleaved, with the same inputs and seed and the
sub-models both engines share (``--cohesion jkr-fmin-thornton --damping viscoelastic
--rolling epsd`` by default; docs/lammps.md). The feeder, stop rules, spill removal, settle
test and measurement are the same code; only the dynamics between chunks differ. Before the
timed runs each engine runs three chunks of the scene untimed, so that our first compile (or
its cache load) is not counted.

Printed per scene and engine: the measurement (rho_s [kg/m^3] or alpha_s [deg]), the
particles inserted, the wall time [s] of the whole run, the particle-steps per second of the
run (particle-steps / wall time), and for LAMMPS the part of the wall time in its loop and in
its set-ups after insertions (``restart_s``). The load average before and after each run says
how shared the machine was. The last line is one JSON object.

    python benchmarks/scenes_vs_lammps.py                 # the quick cup (scale 0.3)
    python benchmarks/scenes_vs_lammps.py --scale 0.2     # a smaller cup
    python benchmarks/scenes_vs_lammps.py --heap          # and the quick heap
    python benchmarks/scenes_vs_lammps.py --heap-only --mu-r 0.25 --w-jkr 5.4e-4
"""

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from dem.errors import DemInputError
from dem.scenes import QUICK, SCENES, Interrupted


def run_one(scene_name, opts, backend, folder, warm=True):
    """One run of ``scene_name`` with config ``opts`` on ``backend`` in ``folder``; returns
    its record (after an untimed warm-up of three chunks in ``folder``/warm)."""
    scene_cls, config_cls = SCENES[scene_name]
    scene = scene_cls(config_cls(backend=backend, **opts))
    if warm:
        try:
            scene.run(folder / "warm", resume=False, progress=False, stop_after_chunks=3)
        except Interrupted:
            pass
    return scene.run(folder / "run", resume=False, progress=False)


def summary(scene_name, backend, rec, wall, load):
    """The figures of one run."""
    res = rec["result"]
    key = "bulk_density_kg_m3" if scene_name == "bulk-density" else "angle_of_repose_deg"
    row = dict(
        scene=scene_name,
        backend=backend,
        measured=key,
        value=res[key],
        status=rec["status"],
        particles_inserted=rec["particles_inserted"],
        steps=rec["steps"],
        particle_steps=rec["particle_steps"],
        wall_s=wall,
        particle_steps_per_s=rec["particle_steps"] / wall,
        load_avg=load,
    )
    if backend == "lammps":
        cost = rec["backend_info"]["cost"]
        row.update(
            lammps_version=rec["lammps_version"],
            lammps_loop_s=cost["loop_s"],
            lammps_restart_s=cost["restart_s"],
            lammps_runs=cost["runs"],
            lammps_setups=cost["setups"],
            sync_s=cost["sync_s"],
        )
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--scale", type=float, default=None, help="cup scale (default: --quick's)")
    ap.add_argument("--heap", action="store_true", help="also the quick heap")
    ap.add_argument("--heap-only", action="store_true", help="the quick heap only")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--mu-r", type=float, default=0.15)
    ap.add_argument("--w-jkr", type=float, default=2.5e-4, help="[J/m^2]")
    ap.add_argument("--cohesion", default="jkr-fmin-thornton")
    ap.add_argument("--damping", default="viscoelastic")
    ap.add_argument("--rolling", default="epsd")
    ap.add_argument(
        "--max-time", type=float, default=None, help="simulated time cap [s] (default: --quick's)"
    )
    ap.add_argument("--out", default=None, help="folder for the runs (default: a temporary one)")
    a = ap.parse_args(argv)
    scenes = (["bulk-density"] if not a.heap_only else []) + (
        ["repose"] if a.heap or a.heap_only else []
    )
    common = dict(
        mu_r=a.mu_r, w_jkr=a.w_jkr, seed=a.seed, cohesion=a.cohesion, damping=a.damping,
        rolling=a.rolling,
    )  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="scenes_vs_lammps_") as tmp:
        root = Path(a.out or tmp)
        rows = []
        for name in scenes:
            opts = dict(QUICK[name], **common)
            if name == "bulk-density" and a.scale is not None:
                opts["scale"] = a.scale
            if a.max_time is not None:
                opts["max_time"] = a.max_time
            for backend in ("dem", "lammps"):
                load0 = os.getloadavg()[0]
                t0 = time.perf_counter()
                try:
                    rec = run_one(name, opts, backend, root / f"{name}-{backend}")
                except DemInputError as exc:  # max_time reached: say so, go on
                    wall = time.perf_counter() - t0
                    row = dict(scene=name, backend=backend, status="unfinished", reason=str(exc))
                    row.update(wall_s=wall, load_avg=[load0, os.getloadavg()[0]])
                    rows.append(row)
                    print(f"{name:<12} {backend:<6} unfinished after {wall:.0f} s: {exc}")
                    continue
                wall = time.perf_counter() - t0
                row = summary(name, backend, rec, rec["wall_time_s"], [load0, os.getloadavg()[0]])
                row["wall_with_warmup_s"] = wall
                rows.append(row)
                extra = (
                    f", LAMMPS loop {row['lammps_loop_s']:.1f} s, set-ups "
                    f"{row['lammps_restart_s']:.2f} s ({row['lammps_setups']} of "
                    f"{row['lammps_runs']} runs)"
                    if backend == "lammps"
                    else ""
                )
                print(
                    f"{name:<12} {backend:<6} {row['measured']} = {row['value']:.4g} "
                    f"[{row['status']}], {row['particles_inserted']} particles, "
                    f"{row['steps']} steps, wall {row['wall_s']:.1f} s, "
                    f"{row['particle_steps_per_s']:.3g} particle-steps/s{extra}, "
                    f"load {row['load_avg'][0]:.1f}-{row['load_avg'][1]:.1f}",
                    flush=True,
                )
    out = dict(inputs=dict(common, scale=a.scale, scenes=scenes), runs=rows)
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
