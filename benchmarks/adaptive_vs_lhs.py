"""Adaptive calibration against a Latin hypercube of the same budget, on a stand-in model.

The DEM scenes cost minutes to an hour each here, so this comparison runs the whole
calibration machinery (sweep runner, dataset, surrogates, inverse, the adaptive loop of
``pidim calibrate --adaptive``) with each "DEM run" answered by a smooth made-up model of
the angle of repose and the bulk density (the one of ``tests/test_calibration.py``, with
seed-like scatter). It measures the method, not the engine: how many runs each design needs
before the estimate's predictions lie inside the targets with the surrogates sure enough.

For each trial (a seed): start from ``--start`` LHS points (both scenes), then

* adaptive: up to ``--budget`` more runs chosen by the loop;
* LHS: the same number of runs as a fresh Latin hypercube over the same box, added at once.

Both are judged by the distance of their estimate from the true (mu_r, w_jkr) in log space
and by whether they converged. Last line: JSON. Usage::

    python benchmarks/adaptive_vs_lhs.py --trials 5 --budget 12
"""

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from test_calibration import TRUE, fake_run_one, synthetic, target_at  # noqa: E402

import dem.sweep  # noqa: E402
from calibration import calibrate  # noqa: E402
from calibration.runs import adaptive, converged, specs_at  # noqa: E402
from dem.sweep import Axis, Sweep, design  # noqa: E402


def miss(cal):
    return math.hypot(math.log(cal.w_jkr / TRUE[1]), math.log(cal.mu_r / TRUE[0]))


def trial(seed, start, budget, folder):
    folder = Path(folder)
    base = folder / f"start-{seed}.csv"
    synthetic(base, n=start, seed=seed, material="AlSi10Mg")
    target = target_at(*TRUE, pm=(0.6, 5.0))

    def fn(extra):
        return calibrate(
            data=[base, *extra], target=target, n_draws=20, plots=False, random_state=seed
        )

    t0 = time.perf_counter()
    first = fn([])
    cal_a, _ = adaptive(
        fn,
        first.internals["data"],
        budget,
        serial=True,
        progress=False,
        out=folder / f"adaptive-{seed}.csv",
    )
    wall_a = time.perf_counter() - t0
    runs = cal_a.adaptive["runs"]
    # an LHS of the same number of points, over the same box, added to the same start
    (m0, m1), (w0, w1) = first.box
    pts = design(
        [Axis("mu_r", m0, m1), Axis("w_jkr", w0, w1, log=True)],
        "lhs",
        max(runs // 2, 1),
        seed=100 + seed,
    )
    lhs = folder / f"lhs-{seed}.csv"
    specs = [s for p in pts for s in specs_at(first.internals["data"], p["mu_r"], p["w_jkr"])]
    Sweep(specs, lhs).run(serial=True, progress=False)
    cal_l = fn([lhs]) if runs else first
    return dict(
        seed=seed,
        runs=runs,
        adaptive_converged=cal_a.adaptive["converged"],
        adaptive_miss=miss(cal_a),
        lhs_converged=converged(cal_l),
        lhs_miss=miss(cal_l),
        start_miss=miss(first),
        wall_s=wall_a,
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=5)
    ap.add_argument("--start", type=int, default=7, help="initial LHS points")
    ap.add_argument("--budget", type=int, default=12, help="runs the adaptive loop may add")
    args = ap.parse_args(argv)
    dem.sweep.run_one = fake_run_one  # the stand-in for the DEM runs
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for seed in range(args.trials):
            r = trial(seed, args.start, args.budget, d)
            rows.append(r)
            print(
                f"seed {seed}: {r['runs']:>2} runs; adaptive miss {r['adaptive_miss']:.3f} "
                f"({'converged' if r['adaptive_converged'] else 'not converged'}), LHS miss "
                f"{r['lhs_miss']:.3f} ({'converged' if r['lhs_converged'] else 'not'}), "
                f"start {r['start_miss']:.3f}",
                flush=True,
            )
    summary = dict(
        trials=args.trials,
        start=args.start,
        budget=args.budget,
        mean_runs=float(np.mean([r["runs"] for r in rows])),
        adaptive_converged=sum(r["adaptive_converged"] for r in rows),
        lhs_converged=sum(r["lhs_converged"] for r in rows),
        median_miss_adaptive=float(np.median([r["adaptive_miss"] for r in rows])),
        median_miss_lhs=float(np.median([r["lhs_miss"] for r in rows])),
        median_miss_start=float(np.median([r["start_miss"] for r in rows])),
    )
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
