"""The driver: run a bed in LAMMPS on N MPI ranks as a subprocess and collect the results.

:func:`run_lammps_bed` writes the data file and the commands (:mod:`dem_lammps.deck`) to a
temporary folder, launches ``mpiexec -n N python -c BOOT ROOT cfg.json``, which runs
:mod:`dem_lammps.worker` in every rank, and reads back the timings and positions. ``BOOT``
puts ``ROOT`` (the folder holding this package) first on the ranks' ``sys.path`` and drops
``''``/``'.'``, so the ranks run the same source as the caller and the temporary folder (the
ranks' working directory) cannot shadow a module.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .coefficients import lammps_contact_coeffs
from .contacts import count_contacts
from .deck import build_commands, resolve_stages, write_data_file
from .errors import LammpsInputError, LammpsRunError
from .mpi import find_mpiexec, mpi_environment

_PACKAGE_ROOT = str(Path(__file__).resolve().parents[1])

_WORKER_BOOT = (
    "import runpy, sys; root, cfg = sys.argv[1:3]; "
    "sys.path[:] = [root] + [q for q in sys.path if q not in ('', '.', root)]; "
    "sys.argv = ['dem_lammps.worker', cfg]; "
    "runpy.run_module('dem_lammps.worker', run_name='__main__', alter_sys=True)"
)


def run_lammps_bed(
    positions: npt.ArrayLike,
    radii: npt.ArrayLike,
    box: npt.ArrayLike,
    params: dict,
    n_steps: int,
    nprocs: int = 1,
    settle_steps: int = 0,
    *,
    settle_gravity_factor: float = 1.0,
    settle_cohesion_factor: float = 1.0,
    settle_stages: Iterable[Sequence] | None = None,
    skin: float = 5e-6,
    timeout: float | None = None,
    keep_dir: str | None = None,
    log: bool = False,
) -> dict:
    """Run the bed in LAMMPS for ``n_steps`` (after ``settle_steps`` untimed).

    ``positions`` (N, 3) and ``radii`` (N,) [m], ``box`` as in :mod:`dem_lammps.deck`,
    ``params`` as :func:`dem_lammps.bed.bed_params` returns. Launches ``mpiexec -n nprocs``
    (also for ``nprocs=1``) with the mpich wheel's ``mpiexec`` and one OpenMP thread per
    rank; inputs and outputs go through a temporary directory (``keep_dir`` to keep them,
    ``log=True`` for a ``log.lammps`` there).

    Settling (untimed): ``settle_steps`` with ``settle_gravity_factor`` and
    ``settle_cohesion_factor`` (defaults 1: the benchmark model), or a list
    ``settle_stages=[(steps, gravity_factor, cohesion_factor), ...]``
    (overrides the three).  A fast way to a settled bed from
    :func:`dem_lammps.bed.make_test_bed` is ``[(8000, 100, 0), (4000, 1, 1)]``: collapse
    without cohesion at 100 g, then relax with the full model at 1 g (gives
    ~4 particle-particle contacts per particle).

    Only the timed ``run n_steps`` is timed: ``wall_s`` is wall time around the
    ``run`` command on rank 0 after an MPI barrier (includes LAMMPS's per-run
    setup, ~ms); ``loop_s`` is LAMMPS's own loop time (thermo ``cpu``, the
    "Loop time" of the log), used for ``particle_steps_per_s``.

    Returns a dict with ``particles``, ``steps``, ``ranks``, ``wall_s``,
    ``loop_s``, ``particle_steps_per_s`` (= particles * steps / loop_s),
    ``particle_steps_per_s_wall``, ``contacts_per_particle`` (particle-particle
    only, = 2 * pairs_in_contact / N, geometric ``d < r_i + r_j`` at the end of
    the timed run), ``contacts_per_particle_start`` (same, at its start),
    ``contacts_per_particle_lammps`` (LAMMPS ``compute contact/atom`` summed / N
    at the end), ``lammps_version`` (e.g. '22 Jul 2025'), ``lammps_version_int``,
    ``coeffs`` (the LAMMPS coefficients used), ``commands`` and final
    ``positions`` (N,3 array, by input order), ``settle_s``, ``lost_atoms``.

    Raises :class:`dem_lammps.errors.LammpsInputError` for positions that do not match the
    radii and :class:`dem_lammps.errors.LammpsRunError` when the worker fails.
    """
    pos = np.asarray(positions, dtype=float)
    r = np.asarray(radii, dtype=float)
    box = np.asarray(box, dtype=float)
    n = len(r)
    if pos.shape != (n, 3):
        raise LammpsInputError(
            f"positions must be (N, 3) and match radii: got positions {pos.shape} for {n} radii"
        )
    coeffs = lammps_contact_coeffs(params, r)
    # domain slightly larger than the wall planes so no particle crosses a fixed boundary
    margin = float(r.min())
    top = max(float(box[2, 1]), float(np.max(pos[:, 2] + r)) + margin)
    domain = [
        [box[0, 0] - margin, box[0, 1] + margin],
        [box[1, 0] - margin, box[1, 1] + margin],
        [box[2, 0] - margin, top],
    ]
    tmp_ctx = None
    if keep_dir is None:
        tmp_ctx = tempfile.TemporaryDirectory(prefix="dem_lammps_")
        work = tmp_ctx.name
    else:
        work = keep_dir
        os.makedirs(work, exist_ok=True)
    try:
        data_file = os.path.join(work, "bed.data")
        write_data_file(data_file, pos, r, params, domain)
        stages = resolve_stages(
            settle_steps, settle_gravity_factor, settle_cohesion_factor, settle_stages
        )
        cmds = build_commands(
            data_file,
            box,
            params,
            coeffs,
            nprocs=nprocs,
            skin=skin,
            settle_stages=stages,
            n_steps=n_steps,
        )
        cfg = {
            "commands": cmds,
            "out": os.path.join(work, "out.npz"),
            "log": os.path.join(work, "log.lammps") if log else "none",
            "n": n,
        }
        cfg_path = os.path.join(work, "cfg.json")
        with open(cfg_path, "w") as f:
            json.dump(cfg, f)
        argv = [
            find_mpiexec(),
            "-n",
            str(int(nprocs)),
            sys.executable,
            "-c",
            _WORKER_BOOT,
            _PACKAGE_ROOT,
            cfg_path,
        ]
        proc = subprocess.run(
            argv, env=mpi_environment(), capture_output=True, text=True, timeout=timeout, cwd=work
        )
        if proc.returncode != 0 or not os.path.exists(cfg["out"]):
            raise LammpsRunError(
                f"LAMMPS worker failed (rc={proc.returncode}):\n"
                f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
            )
        with np.load(cfg["out"], allow_pickle=False) as z:
            out = {k: z[k] for k in z.files}
    finally:
        if tmp_ctx is not None:
            tmp_ctx.cleanup()
    meta = json.loads(str(out["meta"]))
    final = out["x_end"]
    start = out["x_start"]
    pairs_end = count_contacts(final, r)
    pairs_start = count_contacts(start, r)
    loop_s = float(meta["loop_s"])
    wall_s = float(meta["wall_s"])
    ps = n * n_steps
    return {
        "particles": n,
        "steps": int(n_steps),
        "ranks": int(meta["ranks"]),
        "wall_s": wall_s,
        "loop_s": loop_s,
        "particle_steps_per_s": ps / loop_s if loop_s > 0 else float("nan"),
        "particle_steps_per_s_wall": ps / wall_s if wall_s > 0 else float("nan"),
        "contacts_per_particle": 2.0 * pairs_end / n,
        "contacts_per_particle_start": 2.0 * pairs_start / n,
        "contacts_per_particle_lammps": float(meta["ncont_end"]) / n,
        "contact_definition": "particle-particle pairs with |x_i-x_j| < r_i+r_j; "
        "contacts_per_particle = 2*pairs/N (walls excluded)",
        "settle_s": float(meta["settle_s"]),
        "settle_steps": int(sum(st[0] for st in stages)),
        "settle_stages": stages,
        "lost_atoms": n - int(meta["natoms"]),
        "lammps_version": meta["version_string"],
        "lammps_version_int": int(meta["version"]),
        "dt": float(params["dt"]),
        "coeffs": coeffs,
        "commands": cmds,
        "positions": final,
        "ke_end": float(meta["ke_end"]),
    }
