"""The MPI worker: one copy runs in every rank, ``python -m dem_lammps.worker CONFIG.json``.

It reads the command lists written by :func:`dem_lammps.driver.run_lammps_bed`, runs the
setup and the untimed settling, synchronises the ranks, times the ``run`` of ``n_steps`` and
(rank 0) saves the start and end positions and the timings to ``cfg['out']`` (``.npz``).

It imports numpy and :mod:`dem_lammps.mpi` only, never the engine (``dem``), so that no rank
pays for importing numba and the engine's modules.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from .mpi import load_lammps, version_string


def _gather_x(lmp, n: int) -> np.ndarray:
    x = lmp.gather_atoms("x", 1, 3)
    return np.ctypeslib.as_array(x, shape=(n * 3,)).reshape(n, 3).copy()


def run_worker(cfg_path: str) -> int:
    """Run the configuration at ``cfg_path`` in this rank; returns the exit status."""
    with open(cfg_path) as f:
        cfg = json.load(f)
    lammps = load_lammps()
    args = ["-log", cfg["log"], "-screen", "none", "-nocite"]
    lmp = lammps.lammps(cmdargs=args)
    rank = lmp.extract_setting("world_rank")
    size = lmp.extract_setting("world_size")
    cmds = cfg["commands"]
    n = int(cfg["n"])
    for c in cmds["setup"]:
        lmp.command(c)
    t0 = time.perf_counter()
    for c in cmds["settle"]:
        lmp.command(c)
    settle_s = time.perf_counter() - t0
    for c in cmds["run"]:
        lmp.command(c)
    x_start = _gather_x(lmp, n)
    nsteps = int(cmds["n_steps"])
    # barrier: a zero-step run synchronises all ranks (and builds neighbour lists)
    lmp.command("run 0 post no")
    t0 = time.perf_counter()
    lmp.command(f"run {nsteps}")
    wall_s = time.perf_counter() - t0
    th = lmp.last_thermo()  # values of the last thermo output (end of this run)
    loop_s = float(th["CPU"])
    ncont = float(th["c_ncont"])
    ke = float(th["KinEng"])
    natoms = int(lmp.get_natoms())
    x_end = _gather_x(lmp, n) if natoms == n else np.zeros((0, 3))
    # wall time is rank 0's; take the max over ranks via LAMMPS's own loop time instead if needed
    if rank == 0:
        meta = {
            "ranks": size,
            "wall_s": wall_s,
            "loop_s": loop_s,
            "settle_s": settle_s,
            "ncont_end": ncont,
            "natoms": natoms,
            "ke_end": ke,
            "version": int(lmp.version()),
            "version_string": version_string(lmp),
        }
        np.savez(cfg["out"], x_start=x_start, x_end=x_end, meta=json.dumps(meta))
    lmp.close()
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: python -m dem_lammps.worker CONFIG.json", file=sys.stderr)
        sys.exit(2)
    sys.exit(run_worker(sys.argv[1]))
