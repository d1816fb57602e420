"""What a virtual experiment costs against its size: particles, steps, particle-steps and wall
time of one scene run at several scene scales, and the power law of the growth.

Each size runs (or resumes, or reads the finished record of) ``dem run`` into
``--out/<scene>-s<scale>-k<k>``, so an interrupted study continues where it stopped. The table
and a last JSON line report only what the records hold. Example (the figures of the scenes
issue's closing note)::

    python benchmarks/scene_cost.py bulk-density --scales 0.3 0.4 0.5 --w-jkr 1e-4
"""

import argparse
import json
import math
from pathlib import Path

import numpy as np

from dem.scenes import DEFAULT_POWDER, SCENES, powder_spec


def run_size(scene, scale, k, args):
    scene_cls, config_cls = SCENES[scene]
    cfg = config_cls(
        powder=powder_spec(args.material),
        mu_r=args.mu_r,
        w_jkr=args.w_jkr,
        scale=scale,
        coarse_graining=k,
        seed=args.seed,
    )
    out = Path(args.out) / f"{scene}-s{scale:g}-k{k:g}"
    done = out / "result.json"
    if done.exists():
        return json.loads(done.read_text())
    return scene_cls(cfg).run(out, progress=not args.no_progress)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", choices=sorted(SCENES))
    ap.add_argument("--scales", type=float, nargs="+", default=[0.3, 0.4, 0.5])
    ap.add_argument("--coarse-graining", type=float, default=1.0)
    ap.add_argument("--material", default=DEFAULT_POWDER)
    ap.add_argument("--mu-r", type=float, default=0.15)
    ap.add_argument("--w-jkr", type=float, default=1e-4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(Path.home() / "pidim-runs" / "scene-cost"))
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for s in args.scales:
        rec = run_size(args.scene, s, args.coarse_graining, args)
        res = rec["result"]
        value = res.get("angle_of_repose_deg", res.get("bulk_density_g_cm3"))
        spread = res.get("angle_std_deg", res.get("bulk_density_spread_kg_m3"))
        rows.append(
            dict(
                scale=s,
                inserted=rec["particles_inserted"],
                left=rec["particles_left"],
                steps=rec["steps"],
                particle_steps=rec.get("particle_steps"),
                sim_time_s=rec["simulated_time_s"],
                wall_s=rec["wall_time_s"],
                value=value,
                spread=spread,
            )
        )
    print(
        f"{args.scene}, {args.material}, mu_r {args.mu_r:g}, w_jkr {args.w_jkr:g} J/m^2, "
        f"k {args.coarse_graining:g}"
    )
    print(
        f"{'scale':>6} {'inserted':>9} {'left':>7} {'steps':>9} {'p-steps':>10} "
        f"{'sim [s]':>8} {'wall [s]':>9} {'p-steps/s':>10} {'value':>8}"
    )
    for r in rows:
        rate = r["particle_steps"] / r["wall_s"] if r["particle_steps"] else float("nan")
        print(
            f"{r['scale']:6.2f} {r['inserted']:9d} {r['left']:7d} {r['steps']:9d} "
            f"{r['particle_steps'] or 0:10.3g} {r['sim_time_s']:8.4f} {r['wall_s']:9.1f} "
            f"{rate:10.3g} {r['value']:8.4g}"
        )
    fit = {}
    if len(rows) >= 2:
        ls = np.log([r["scale"] for r in rows])
        for key in ("inserted", "steps", "particle_steps", "wall_s"):
            fit[key] = float(np.polyfit(ls, np.log([r[key] for r in rows]), 1)[0])
        print(
            "growth exponents (quantity ~ scale^p): "
            + ", ".join(f"{k} p = {v:.2f}" for k, v in fit.items())
        )
        # the work extrapolates; the wall time of a shared machine does not, so the
        # extrapolated work is priced at the largest run's own rate
        big = rows[-1]
        work_1 = big["particle_steps"] * (1.0 / big["scale"]) ** fit["particle_steps"]
        rate = big["particle_steps"] / big["wall_s"]
        print(
            f"extrapolated to scale 1: {work_1:.3g} particle-steps, {work_1 / rate / 3600:.1f} h "
            f"at the scale-{big['scale']:g} run's {rate:.3g} particle-steps/s"
        )
        fit["particle_steps_at_scale_1"] = work_1 if math.isfinite(work_1) else None
    print(json.dumps(dict(scene=args.scene, rows=rows, exponents=fit)))


if __name__ == "__main__":
    main()
