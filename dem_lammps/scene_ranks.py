"""A scene on N MPI ranks: the launch (:func:`run_on_ranks`) and what each rank runs
(:func:`rank_main`).

SPMD: the calling process claims the run folder (:func:`dem.scenes.inputs.claim_folder`),
writes the job (the scene's class and config) into it and launches
``LAUNCHER -n N python -c BOOT ROOT JOB`` (:func:`dem_lammps.mpi.find_mpiexec`, so
``PIDIM_MPIEXEC=srun`` inside a SLURM allocation), with ``PIDIM_SCENE_RANKS`` set. Every
rank then runs the same runner (:func:`dem.scenes.runner.run_scene`) on the same scene: the
scene's code is deterministic given the gathered arrays and the seed, so every rank takes
the same decisions; LAMMPS, created on ``MPI_COMM_WORLD``, decomposes the box; the
checkpoint decision and the signals, which depend on each rank's clock, are agreed at every
chunk boundary (:meth:`dem_lammps.scene_backend.LammpsBackend.agree`). Only rank 0 writes
files (checkpoints, VTK, result, progress); the folder must be on a file system every rank
reads (the others read the checkpoint when resuming).

The caller waits, forwarding SIGINT and SIGTERM to the launcher (which forwards them to the
ranks: they stop together at the next chunk boundary with a checkpoint), and returns the
record rank 0 wrote, or raises the error rank 0 met, of its class (``ranks-error.json``).
"""

from __future__ import annotations

import json
import os
import pickle
import signal
import subprocess
import sys
import threading
import traceback
from pathlib import Path

from .mpi import find_mpiexec, mpi_abort, mpi_environment, mpi_finalize, mpi_init, world_rank
from .scene_backend import RANKS_ENV

#: the job rank 0 and its peers read (in the run folder), and the error rank 0 reports
JOB, ERROR = "ranks-job.pickle", "ranks-error.json"

_PACKAGE_ROOT = str(Path(__file__).resolve().parents[1])

#: what each rank runs: this source first on ``sys.path`` (as :mod:`dem_lammps.driver`)
_RANK_BOOT = (
    "import sys; root, job = sys.argv[1:3]; "
    "sys.path[:] = [root] + [q for q in sys.path if q not in ('', '.', root)]; "
    "from dem_lammps.scene_ranks import rank_main; sys.exit(rank_main(job))"
)

#: exit status of a rank per error (those of ``dem``'s command line)
EXIT = {"DemInputError": 2, "InstabilityError": 3, "BackendError": 4}


def run_on_ranks(scene, out, progress: bool = True, stop_after_chunks: int | None = None) -> dict:
    """Run ``scene`` on ``scene.config.ranks`` MPI ranks in the claimed folder ``out``;
    returns the record rank 0 wrote (``result.json``). Raises what rank 0 raised
    (:class:`dem.scenes.Interrupted`, :class:`dem.DemInputError`, ...), and
    :class:`dem_lammps.errors.LammpsRunError` when the ranks failed without saying why."""
    out = Path(out).resolve()
    job, err = _write_job(scene, out, progress, stop_after_chunks), out / ERROR
    n = int(scene.config.ranks)
    argv = [find_mpiexec(), "-n", str(n), sys.executable, "-c", _RANK_BOOT, _PACKAGE_ROOT, str(job)]
    env = mpi_environment()
    env[RANKS_ENV] = str(n)
    env["NUMBA_NUM_THREADS"] = "1"  # the ranks are the parallelism
    try:
        rc = _wait(subprocess.Popen(argv, env=env, start_new_session=True))
    finally:
        job.unlink(missing_ok=True)
    if err.exists():
        info = json.loads(err.read_text())
        err.unlink()
        raise _error_of(info)
    result = out / "result.json"
    if rc != 0 or not result.exists():
        from .errors import LammpsRunError  # noqa: PLC0415

        raise LammpsRunError(
            f"the {n} MPI ranks exited with status {rc} and no result (their output is "
            f"above); command: {' '.join(argv[:3])} {sys.executable} ..."
        )
    from dem.scenes.storage import read_result  # noqa: PLC0415

    return read_result(result)


def _write_job(scene, out: Path, progress: bool, stop_after_chunks: int | None) -> Path:
    """Write the ranks' job into the run folder ``out`` (the scene's class, by reference,
    and its config; the run's options) and clear an old error report; returns its path."""
    (out / ERROR).unlink(missing_ok=True)
    job = out / JOB
    options = dict(progress=bool(progress), stop_after_chunks=stop_after_chunks)
    with open(job, "wb") as f:
        pickle.dump(dict(scene=type(scene), config=scene.config, out=str(out), **options), f)
    return job


def _wait(proc: subprocess.Popen) -> int:
    """Wait for the launcher, forwarding SIGINT and SIGTERM to it (it runs in a session of
    its own, so that a terminal's Ctrl-C reaches it once, from here)."""
    if threading.current_thread() is not threading.main_thread():
        return proc.wait()
    old = {}

    def forward(signum, frame):
        proc.send_signal(signum)

    for sig in (signal.SIGINT, signal.SIGTERM):
        old[sig] = signal.signal(sig, forward)
    try:
        return proc.wait()
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


def _error_of(info: dict) -> Exception:
    """The exception rank 0 reported (:func:`_report`), of its class where it is one of
    the project's."""
    from dem.errors import BackendError, DemInputError, InstabilityError  # noqa: PLC0415
    from dem.scenes.signals import Interrupted  # noqa: PLC0415

    from . import errors  # noqa: PLC0415

    kind, msg = info["type"], info["message"]
    if kind == "Interrupted":
        return Interrupted(msg, signal=info.get("signal"))
    if kind == "InstabilityError":
        return InstabilityError(msg, info["cause"], info["step"], info["knob"])
    cls = getattr(errors, kind, None) or {"DemInputError": DemInputError}.get(kind)
    if isinstance(cls, type) and issubclass(cls, (DemInputError, BackendError)):
        return cls(msg)
    return errors.LammpsRunError(f"rank 0: {kind}: {msg}")


def _report(exc: Exception, path: Path) -> None:
    """Write rank 0's exception to ``path`` for :func:`_error_of`."""
    info = dict(type=type(exc).__name__, message=str(exc))
    for k in ("signal", "cause", "step", "knob"):
        if hasattr(exc, k):
            info[k] = getattr(exc, k)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(info))
    os.replace(tmp, path)


def _exit_status(exc: Exception) -> int:
    """A rank's exit status for ``exc``: as ``dem``'s command line."""
    if type(exc).__name__ == "Interrupted":
        return 143 if getattr(exc, "signal", None) == "SIGTERM" else 130
    for cls in type(exc).__mro__:
        if cls.__name__ in EXIT:
            return EXIT[cls.__name__]
    return 1


def rank_main(job_path: str) -> int:
    """One rank of a scene's run: read the job at ``job_path``, run the scene, finalise
    MPI; returns the exit status. An error every rank meets alike (bad input, instability,
    an interrupt: the scene code is the same on all) ends each rank with its status, rank 0
    reporting it; any other aborts the job (the other ranks would wait for this one)."""
    from dem.errors import BackendError, DemInputError, InstabilityError  # noqa: PLC0415
    from dem.scenes.runner import run_scene  # noqa: PLC0415
    from dem.scenes.signals import Interrupted  # noqa: PLC0415

    mpi_init()
    rank = world_rank()
    with open(job_path, "rb") as f:
        job = pickle.load(f)  # our own file, written by run_on_ranks
    out = Path(job["out"])
    try:
        scene = job["scene"](job["config"])
        run_scene(
            scene,
            out,
            resume=True,
            progress=job["progress"] and rank == 0,
            stop_after_chunks=job["stop_after_chunks"],
        )
    except (DemInputError, InstabilityError, Interrupted, BackendError) as exc:
        if rank == 0:
            _report(exc, out / ERROR)
        mpi_finalize()
        return _exit_status(exc)
    except BaseException as exc:  # noqa: BLE001 - one rank's own failure ends the job
        traceback.print_exc()
        if rank == 0:
            _report(exc, out / ERROR)
        mpi_abort(1)
        raise
    mpi_finalize()
    return 0
