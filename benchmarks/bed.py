#!/usr/bin/env python
"""DEM speed benchmark: a settled, cohesive, polydisperse AlSi10Mg bed.

The bed
    N spheres, diameters from AlSi10Mg's capped number-based log-normal PSD, deposited
    ballistically (:func:`dem.packing.deposit`) into a square box of side
    1 mm * sqrt(N / 1e4) with four side walls and a floor (:class:`dem.Plane` x 5).
    AlSi10Mg's solid, mu_s, c_res and PSD come from the shipped powder tables
    (``datasets/powders/``, :func:`dem.powders.powder`), E scaled by 1e-3; mu_r 0.05 and
    w_jkr (surface energy) 1e-3 J/m^2 are the benchmark's choice inside Table 5's ranges; the
    default :class:`dem.ContactModel` (Hertz, Tsuji, Mindlin, JKR, CDT rolling);
    dt = 0.4 T_r(r = c_low / 2). The bed and its parameters come from
    :func:`dem_lammps.make_test_bed` and :func:`dem_lammps.bed_params`, so the LAMMPS peer
    runs the same numbers (its contact model differs where LAMMPS has no equivalent: see
    :mod:`dem_lammps`).

Settling (untimed, cached)
    8000 steps at 100 g without cohesion (w_jkr = 0), then 28000 steps at 1 g with the full
    model: with cohesion the bed compacts for about 20000 steps (contacts per particle
    4.3 -> 4.9); after 28000 steps the mean speed is about 0.1 mm/s (after 4000 steps it
    was 5.5 mm/s, the bed still collapsing). The mean and largest speed after each stage are
    logged. The settled state is saved with :meth:`dem.Simulation.save` to
    ``$PIDIM_CACHE/bench/bed-N-SEED.npz`` (``$PIDIM_CACHE`` defaults to ``~/.cache/pidim``)
    and reused on later runs unless ``--resettle``.

Measured
    ``compile_s``: wall time of the first 5-step run of the full model in this process, on a
    200-sphere probe bed (so it is numba compilation or cache loading, not stepping).
    ``numba_cache_warm``: True when that run wrote no numba cache file under dem/ (nothing
    had to be compiled), False when it did.
    Per thread count t (``numba.set_num_threads(t)``): ``--steps`` steps from a fresh copy of
    the settled checkpoint, timed; ``particle_steps_per_s = N * steps / elapsed``.
    ``contacts_per_particle`` = 2 x (active particle-particle contacts of the engine, JKR
    contacts still held at a small negative overlap included) / N at the end of the run,
    walls excluded; ``contacts_per_particle_geometric`` = 2 x (pairs with
    |x_i - x_j| < r_i + r_j) / N, the definition of the LAMMPS peer.
    ``bitwise_identical_across_threads``: final positions and velocities of all thread counts
    equal bit for bit.
    LAMMPS peer (when ``import lammps`` works and not ``--no-lammps``): the same settled
    positions, radii, box and parameters (:func:`dem_lammps.run_lammps_bed`), 500
    untimed steps so that velocities and contact history form, then ``--steps`` timed steps
    on 1 and 2 MPI ranks (one per thread count); ratio = ours(t threads) / LAMMPS(t ranks).

Shared machines: with numba's OpenMP threading layer, t threads on t cores stall at every
parallel region while another process holds one of the cores (measured: 2 threads 5-50x
slower than 1), so each timed run is also split into ``--chunk``-step chunks and the best
chunk's rate is reported next to the whole run's; the load average is recorded per run.

Output: one human-readable line and one JSON line per run; the LAST line is one JSON
summary object whose ``particle_steps_per_s`` etc. are dicts keyed by the thread (rank)
count as a string.

    python benchmarks/bed.py                      # N = 10,000, 3000 steps, 1 and 2 threads
    python benchmarks/bed.py --quick              # N = 2000, 500 steps
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numba
import numpy as np

import dem
import dem_lammps as lp
from dem_lammps.bed import MATERIAL

SETTLE = ((8000, 100.0, 0.0), (28000, 1.0, 1.0))  # (steps, gravity factor, cohesion factor)
PROBE_N = 200


def log(msg):
    print(msg, flush=True)


def load_average():
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:
        return None


def cache_path(n, seed):
    root = Path(os.environ.get("PIDIM_CACHE") or Path.home() / ".cache" / "pidim")
    return root / "bench" / f"bed-{n}-{seed}.npz"


def materials(params, cohesion_factor=1.0):
    mat = dem.Material(MATERIAL, params["E"], params["nu"], params["density"])
    inter = dem.Interaction(
        mu_s=params["mu_s"],
        mu_r=params["mu_r"],
        c_res=params["c_res"],
        w_jkr=params["w_jkr"] * cohesion_factor,
    )
    return dem.MaterialSet([mat], {(MATERIAL, MATERIAL): inter})


def scene(box):
    """Walls (floor and four sides, at the box faces) and the domain of the bed."""
    lx, ly = float(box[0, 1]), float(box[1, 1])
    walls = [
        dem.Plane((0, 0, 0), (0, 0, 1), MATERIAL),
        dem.Plane((0, 0, 0), (1, 0, 0), MATERIAL),
        dem.Plane((lx, 0, 0), (-1, 0, 0), MATERIAL),
        dem.Plane((0, 0, 0), (0, 1, 0), MATERIAL),
        dem.Plane((0, ly, 0), (0, -1, 0), MATERIAL),
    ]
    m = 1e-4
    domain = ((-m, -m, -m), (lx + m, ly + m, float(box[2, 1])))
    return walls, domain


def simulation(pos, r, box, params, gravity_factor, cohesion_factor, particles=None):
    ms = materials(params, cohesion_factor)
    walls, domain = scene(box)
    p = dem.Particles.spheres(pos, r, 0, ms) if particles is None else particles
    return dem.Simulation(
        p,
        ms,
        params["dt"],
        domain,
        walls,
        gravity=(0.0, 0.0, -params["gravity"] * gravity_factor),
        energy_guard=None,
    )


# ----------------------------------------------------------------------- numba cache
def _numba_cache_files():
    roots = (
        [Path(numba.config.CACHE_DIR)] if numba.config.CACHE_DIR else [Path(dem.__file__).parent]
    )
    out = {}
    for root in roots:
        for f in root.rglob("*.nb[ic]"):
            if "dem" in str(f):
                st = f.stat()
                out[str(f)] = (st.st_mtime_ns, st.st_size)
    return out


def measure_compile(params):
    """Time the first short run of the full model on a small probe bed (fresh process)."""
    pos, r, box = lp.make_test_bed(PROBE_N, seed=12345)  # compiles/loads deposit: not timed
    before = _numba_cache_files()
    t0 = time.perf_counter()
    sim = simulation(pos, r, box, params, 1.0, 1.0)
    sim.run(5, chunk=5)
    compile_s = time.perf_counter() - t0
    after = _numba_cache_files()
    warm = before == after
    return compile_s, warm, len(before)


# ----------------------------------------------------------------------- settling
def engine_hash():
    """Hash of the engine's kernel and simulation sources (to tell which engine settled)."""
    import hashlib  # noqa: PLC0415

    root = Path(dem.__file__).parent
    h = hashlib.sha256()
    for f in sorted(root.glob("kernels/*.py")) + [root / "simulation.py"]:
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def settled_bed(n, seed, params, resettle, settle_threads):
    """Path of the settled checkpoint and the box; settles (and caches) it if needed, on
    ``settle_threads`` threads (the result does not depend on the thread count)."""
    pos, r, box = lp.make_test_bed(n, seed=seed)
    path = cache_path(n, seed)
    if path.exists() and not resettle:
        try:
            sim = dem.Simulation.load(path)
            ok = (
                sim.p.n == n
                and np.array_equal(sim.p.r, r)
                and sim.dt == params["dt"]
                and sim.materials.to_dict() == materials(params).to_dict()
                and sim.steps == sum(s for s, _, _ in SETTLE)
            )
        except dem.DemInputError:
            ok = False
        if ok:
            meta = path.with_suffix(".json")
            settled_by = json.loads(meta.read_text()).get("engine_hash") if meta.exists() else None
            same = settled_by == engine_hash()
            log(
                f"settled bed: reusing {path}"
                + (
                    ""
                    if same
                    else " (settled by another version of the engine sources; --resettle to redo)"
                )
            )
            return path, r, box, None, same
        log(f"settled bed: {path} does not match this bed; settling again")
    path.parent.mkdir(parents=True, exist_ok=True)
    numba.set_num_threads(settle_threads)
    t0 = time.perf_counter()
    sim = None
    for steps, gf, cf in SETTLE:
        # a new Simulation per stage (contact history restarts; the model is compiled
        # per stage)
        sim = simulation(pos, r, box, params, gf, cf, None if sim is None else sim.p)
        sim.run(steps, chunk=2000)
        if sim.p.n != n:
            raise RuntimeError(f"{n - sim.p.n} particles left the domain while settling")
        speed = np.linalg.norm(sim.p.v, axis=1)
        log(
            f"  settle stage {steps} steps at {gf:g} g, cohesion x{cf:g}: "
            f"{2 * sim.contacts() / n:.2f} contacts/particle, {sim.rebuilds} rebuilds, "
            f"mean |v| {speed.mean() * 1e3:.3g} mm/s (max {speed.max() * 1e3:.3g}), "
            f"{time.perf_counter() - t0:.1f} s"
        )
    # record the steps of both stages so that a cached file can be recognised
    sim.steps = sum(s for s, _, _ in SETTLE)
    sim.save(path)
    settle_s = time.perf_counter() - t0
    path.with_suffix(".json").write_text(
        json.dumps(
            {
                "engine_hash": engine_hash(),
                "stages": SETTLE,
                "settle_threads": settle_threads,
                "settle_s": settle_s,
            }
        )
    )
    log(f"settled bed: {n} particles in {settle_s:.1f} s, saved to {path}")
    return path, r, box, settle_s, True


# ----------------------------------------------------------------------- timed runs
def time_engine(path, threads, steps, chunk, compile_s, warm):
    numba.set_num_threads(threads)
    sim = dem.Simulation.load(path)
    n = sim.p.n
    rebuilds0 = sim.rebuilds
    cpp0 = 2.0 * sim.contacts() / n
    marks = []
    t0 = time.perf_counter()
    sim.run(steps, chunk=chunk, callback=lambda s: marks.append(time.perf_counter()))
    elapsed = time.perf_counter() - t0
    chunk_s = np.diff([t0] + marks)
    sizes = [min(chunk, steps - k * chunk) for k in range(len(chunk_s))]
    best = max(n * k / dt for k, dt in zip(sizes, chunk_s))
    if sim.p.n != n:
        raise RuntimeError(f"{n - sim.p.n} particles left the domain during the timed run")
    row = {
        "engine": "dem",
        "particles": n,
        "steps": steps,
        "threads": threads,
        "elapsed_s": round(elapsed, 4),
        "particle_steps_per_s": n * steps / elapsed,
        "particle_steps_per_s_best_chunk": best,
        "chunk_steps": chunk,
        "chunk_s": [round(float(c), 4) for c in chunk_s],
        "contacts_per_particle": 2.0 * sim.contacts() / n,
        "contacts_per_particle_start": cpp0,
        "contacts_per_particle_geometric": 2.0 * lp.count_contacts(sim.p.x, sim.p.r) / n,
        "contacts_definition": "2 x active particle-particle contacts / N at the end "
        "(walls excluded); _geometric: pairs with d < r_i + r_j",
        "rebuilds": sim.rebuilds - rebuilds0,
        "compile_s": round(compile_s, 3),
        "numba_cache_warm": warm,
        "load_avg": load_average(),
    }
    return row, (sim.p.x.copy(), sim.p.v.copy(), sim.p.w.copy())


def time_lammps(path, r, box, params, ranks, steps, settle_steps):
    pos = dem.Simulation.load(path).p.x
    res = lp.run_lammps_bed(
        pos, r, box, params, n_steps=steps, nprocs=ranks, settle_steps=settle_steps
    )
    return {
        "engine": "lammps",
        "particles": res["particles"],
        "steps": res["steps"],
        "ranks": res["ranks"],
        "loop_s": round(res["loop_s"], 4),
        "wall_s": round(res["wall_s"], 4),
        "particle_steps_per_s": res["particle_steps_per_s"],
        "particle_steps_per_s_wall": res["particle_steps_per_s_wall"],
        "contacts_per_particle_geometric": res["contacts_per_particle"],
        "contacts_per_particle_lammps": res["contacts_per_particle_lammps"],
        "settle_steps": res["settle_steps"],
        "lost_atoms": res["lost_atoms"],
        "lammps_version": res["lammps_version"],
        "load_avg": load_average(),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--n", type=int, default=None, help="particles (default 10000)")
    ap.add_argument("--steps", type=int, default=None, help="timed steps (default 3000)")
    ap.add_argument(
        "--threads",
        type=int,
        nargs="+",
        default=[1, 2],
        help="numba thread counts (and LAMMPS rank counts) to time",
    )
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-lammps", action="store_true", help="skip the LAMMPS peer")
    ap.add_argument("--quick", action="store_true", help="N = 2000, 500 steps")
    ap.add_argument("--resettle", action="store_true", help="ignore a cached settled bed")
    ap.add_argument(
        "--chunk",
        type=int,
        default=500,
        help="steps per timed chunk (the best chunk's rate is reported too, "
        "as a figure less sensitive to other load on a shared machine)",
    )
    ap.add_argument(
        "--settle-threads",
        type=int,
        default=1,
        help="numba threads for the (untimed) settling; default 1, which is "
        "robust on a shared machine (2 threads on 2 busy cores stall)",
    )
    ap.add_argument(
        "--lammps-settle-steps",
        type=int,
        default=500,
        help="untimed LAMMPS steps before its timed run",
    )
    a = ap.parse_args(argv)
    n = a.n if a.n is not None else (2000 if a.quick else 10_000)
    steps = a.steps if a.steps is not None else (500 if a.quick else 3000)
    load_start = load_average()
    log(
        f"DEM bed benchmark: N={n}, steps={steps}, threads={a.threads}, seed={a.seed}; "
        f"load average at start {load_start}, {os.cpu_count()} CPUs, "
        f"numba {numba.__version__} (max threads {numba.config.NUMBA_NUM_THREADS})"
    )
    busy = load_start is not None and load_start[0] > 0.5 * (os.cpu_count() or 1)
    if busy:
        log(
            f"  warning: the machine is busy (1-min load {load_start[0]} on {os.cpu_count()} "
            "CPUs): multi-thread figures can be far too low (numba's OpenMP threads wait on "
            "each other at every parallel region); see particle_steps_per_s_best_chunk"
        )
    threads = [t for t in a.threads if 1 <= t <= numba.config.NUMBA_NUM_THREADS]
    if threads != a.threads:
        log(f"  skipping thread counts above NUMBA_NUM_THREADS: using {threads}")

    params = lp.bed_params()
    compile_s, warm, ncache = measure_compile(params)
    log(
        f"compile: first 5-step run of the full model {compile_s:.2f} s "
        f"(numba cache {'warm' if warm else 'cold: compiled and written'}; "
        f"{ncache} cache files before)"
    )

    path, r, box, settle_s, same_engine = settled_bed(
        n, a.seed, params, a.resettle, min(a.settle_threads, numba.config.NUMBA_NUM_THREADS)
    )

    rows, finals = {}, {}
    for t in threads:
        row, final = time_engine(path, t, steps, a.chunk, compile_s, warm)
        rows[t], finals[t] = row, final
        log(
            f"dem  {t} thread(s): {row['particle_steps_per_s']:.3e} particle-steps/s "
            f"({steps} steps in {row['elapsed_s']:.2f} s; best {a.chunk}-step chunk "
            f"{row['particle_steps_per_s_best_chunk']:.3e}), "
            f"{row['contacts_per_particle']:.2f} contacts/particle "
            f"(geometric {row['contacts_per_particle_geometric']:.2f}), "
            f"{row['rebuilds']} rebuilds, load {row['load_avg']}"
        )
        log(json.dumps(row))
    identical = None
    if len(finals) > 1:
        ref = finals[threads[0]]
        identical = all(
            all(np.array_equal(a_, b_) for a_, b_ in zip(ref, finals[t])) for t in threads[1:]
        )
        dmax = max(float(np.max(np.abs(ref[0] - finals[t][0]))) for t in threads[1:])
        log(
            f"determinism: final state {'bitwise identical' if identical else 'DIFFERS'} "
            f"across threads {threads} (max |dx| = {dmax:.3e} m)"
        )
        log(json.dumps({"bitwise_identical_across_threads": identical, "max_abs_dx_m": dmax}))

    lammps, lrows = None, {}
    if a.no_lammps:
        log("lammps: skipped (--no-lammps)")
    else:
        try:
            lp.load_lammps()
            available = True
        except (ImportError, OSError) as exc:
            available = False
            log(f"lammps: not available ({exc})")
        if available:
            for t in threads:
                row = time_lammps(path, r, box, params, t, steps, a.lammps_settle_steps)
                lrows[t] = row
                log(
                    f"lammps {t} rank(s): {row['particle_steps_per_s']:.3e} particle-steps/s "
                    f"(loop {row['loop_s']:.2f} s), {row['contacts_per_particle_geometric']:.2f} "
                    f"contacts/particle, load {row['load_avg']}"
                )
                log(json.dumps(row))
            lammps = {str(t): lrows[t]["particle_steps_per_s"] for t in threads}
    ratio = None
    if lrows:
        ratio = {
            str(t): rows[t]["particle_steps_per_s"] / lrows[t]["particle_steps_per_s"]
            for t in threads
        }
        log(
            "ours / LAMMPS at equal cores: "
            + ", ".join(f"{t}: {ratio[str(t)]:.2f}" for t in threads)
        )

    last = rows[threads[-1]]
    summary = {
        "engine": "dem",
        "particles": n,
        "steps": steps,
        "seed": a.seed,
        "threads": threads,
        "particle_steps_per_s": {str(t): rows[t]["particle_steps_per_s"] for t in threads},
        "particle_steps_per_s_best_chunk": {
            str(t): rows[t]["particle_steps_per_s_best_chunk"] for t in threads
        },
        "contacts_per_particle": last["contacts_per_particle"],
        "contacts_per_particle_geometric": last["contacts_per_particle_geometric"],
        "contacts_definition": last["contacts_definition"] + f" (the {threads[-1]}-thread run)",
        "rebuilds": {str(t): rows[t]["rebuilds"] for t in threads},
        "compile_s": round(compile_s, 3),
        "numba_cache_warm": warm,
        "settle_s": None if settle_s is None else round(settle_s, 2),
        "settled_from_cache": settle_s is None,
        "settled_by_this_engine": same_engine,
        "lammps": lammps,
        "lammps_contacts_per_particle_geometric": {
            str(t): lrows[t]["contacts_per_particle_geometric"] for t in lrows
        }
        or None,
        "ratio_vs_lammps": ratio,
        "bitwise_identical_across_threads": identical,
        "load_avg_start": load_start,
        "machine_busy_at_start": busy,
        "load_avg_end": load_average(),
        "cpus": os.cpu_count(),
    }
    print(json.dumps(summary), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
