"""Speed of the ballistic deposition :func:`dem.packing.deposit` (the scenes' and the bed's
initial packings).

Two figures, both wall time of one call:

* ``first_call_s``: 3,000 AlSi10Mg spheres (number-based log-normal, median 33.95 um,
  gsd 1.23, caps 20-60 um) into a 0.55 mm square box, the first call of the process, so it
  includes numba compilation or loading of the on-disk cache (``cache_warm`` says which:
  True when the call wrote no numba cache file of ``dem``, as in ``benchmarks/bed.py``);
* ``n_s`` for each ``--n`` (default 10,000) spheres into a box of side
  1 mm * sqrt(n / 1e4), compiled: best of ``--repeat`` calls, so that other load on a shared
  machine counts as little as it can.

The default test suite used to assert these times (under 10 s and 5 s); on a loaded machine
that fails for reasons unrelated to the code, so the figures are measured here instead.
Last line: JSON. Usage::

    python benchmarks/packing.py [--n 10000 30000] [--repeat 3]
"""

import argparse
import json
import time
from pathlib import Path

import numba
import numpy as np

import dem
from dem import LogNormalPSD
from dem.packing import deposit

PSD = LogNormalPSD(33.95e-6, 1.23, 20e-6, 60e-6)


def _cache_files():
    """numba cache files of ``dem`` with their modification time and size."""
    roots = (
        [Path(numba.config.CACHE_DIR)] if numba.config.CACHE_DIR else [Path(dem.__file__).parent]
    )
    return {
        str(f): (f.stat().st_mtime_ns, f.stat().st_size)
        for root in roots
        for f in root.rglob("*.nb[ic]")
        if "dem" in str(f)
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--n",
        type=int,
        nargs="+",
        default=[10_000],
        help="sphere counts of the timed calls (default: 10000)",
    )
    ap.add_argument("--repeat", type=int, default=3, help="timed calls per count (best kept)")
    args = ap.parse_args(argv)

    before = _cache_files()
    r = 0.5 * PSD.sample(3000, np.random.default_rng(7))
    t = time.perf_counter()
    deposit(r, 0.55e-3, np.random.default_rng(11))
    first = time.perf_counter() - t
    warm = _cache_files() == before
    print(
        f"first call, 3000 spheres (compilation {'cached' if warm else 'done now'}): {first:.3f} s"
    )

    result = dict(first_call_s=first, cache_warm=warm, timed={})
    for n in args.n:
        r = 0.5 * PSD.sample(n, np.random.default_rng(0))
        width = 1e-3 * (n / 1e4) ** 0.5
        times = []
        for k in range(args.repeat):
            t = time.perf_counter()
            deposit(r, width, k)
            times.append(time.perf_counter() - t)
        best = min(times)
        result["timed"][str(n)] = dict(
            best_s=best, median_s=float(np.median(times)), spheres_per_s=n / best
        )
        print(
            f"{n:>8d} spheres, box {width * 1e3:.3g} mm: best {best:.3f} s "
            f"({n / best:.3g} spheres/s), median {np.median(times):.3f} s"
        )
    print(json.dumps(result))


if __name__ == "__main__":
    main()
