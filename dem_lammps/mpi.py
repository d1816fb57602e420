"""Finding MPI and loading LAMMPS: the ``mpich`` wheel's library and launcher.

The ``lammps`` pip wheel's ``liblammps.so`` links against ``libmpi.so.12``, which the ``mpich``
wheel installs into ``<env>/lib``, a folder not on the loader's path: a bare
``import lammps; lammps.lammps()`` fails with ``OSError: libmpi.so.12: cannot open shared
object file``. :func:`load_lammps` preloads the library found by :func:`find_mpi_library`, so
no ``LD_LIBRARY_PATH`` is needed.

The few MPI calls a scene on N ranks needs beyond LAMMPS's own (:mod:`dem_lammps.scene_ranks`:
initialise, rank and size, one agreement per chunk, finalise, abort) go through ``ctypes``
to the same library (:func:`mpi_init`, :func:`world_rank`, :func:`world_size`,
:func:`agree_max`, :func:`mpi_finalize`, :func:`mpi_abort`), so that no ``mpi4py`` is
needed. They take MPICH's ABI (``libmpi.so.12``: the mpich wheel, which the lammps wheel
links against; Intel MPI and Cray MPICH share it), whose handles are ints
(``MPICH_COMM_WORLD`` and the rest, from MPICH 5.0.2's ``mpi.h``); another MPI is refused
(:func:`mpi_library`).

This module imports only the standard library: it runs in every MPI rank
(:mod:`dem_lammps.worker`), which must not import the engine.
"""

from __future__ import annotations

import ctypes
import glob
import os
import shutil
import sys
from pathlib import Path
from types import ModuleType

MPI_SONAME = "libmpi.so.12"

_MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")


def _env_prefixes() -> list[Path]:
    """Candidate environment prefixes: the running interpreter's venv first."""
    cands = [
        Path(sys.prefix),
        Path(sys.executable).resolve().parent.parent,
        Path(sys.executable).parent.parent,
        Path(sys.base_prefix),
    ]
    out: list[Path] = []
    for c in cands:
        if c not in out:
            out.append(c)
    return out


def find_mpi_library() -> str | None:
    """Path of the MPI shared library the ``lammps`` wheel links against.

    Search order: ``$PIDIM_MPI_LIB`` (explicit override); ``<env>/lib/libmpi.so.12``
    for the running environment (where the ``mpich`` wheel installs it);
    ``lib*/libmpi.so.12`` next to an installed ``mpich`` package.  Returns
    ``None`` if nothing is found (then the system loader is left to try).
    """
    override = os.environ.get("PIDIM_MPI_LIB")
    if override and os.path.exists(override):
        return override
    for prefix in _env_prefixes():
        p = prefix / "lib" / MPI_SONAME
        if p.exists():
            return str(p)
    for sp in sys.path:
        if not sp or not os.path.isdir(sp):
            continue
        hits = glob.glob(os.path.join(sp, "mpich*", "**", MPI_SONAME), recursive=True)
        if hits:
            return hits[0]
    return None


_LAMMPS_MODULE: ModuleType | None = None
_MPI_LIB: ctypes.CDLL | None = None

#: MPICH's handles (``mpi.h`` of MPICH 5.0.2: ``MPI_Comm``, ``MPI_Datatype``, ``MPI_Op`` are int)
MPICH_COMM_WORLD = 0x44000000
MPICH_INT = 0x4C000405
MPICH_MAX = 0x58000001


def load_lammps() -> ModuleType:
    """Import and return the ``lammps`` Python module, ready to instantiate.

    Preloads the MPI library (:func:`find_mpi_library`) with
    ``ctypes.CDLL(path, mode=RTLD_GLOBAL)`` so that the later ``dlopen`` of ``liblammps.so``
    resolves against it.

    Raises ``ImportError`` if the ``lammps`` package is not installed.
    """
    global _LAMMPS_MODULE
    if _LAMMPS_MODULE is not None:
        return _LAMMPS_MODULE
    lib = find_mpi_library()
    if lib is not None:
        try:
            ctypes.CDLL(lib, mode=ctypes.RTLD_GLOBAL)
        except OSError:  # pragma: no cover - fall back to the system loader
            pass
    import lammps  # noqa: PLC0415

    _LAMMPS_MODULE = lammps
    return lammps


def mpi_library() -> ctypes.CDLL:
    """The MPI library as a ``ctypes`` handle (:func:`find_mpi_library`, else the loader's
    ``libmpi.so.12``), checked to be an MPICH-ABI one by its version string; raises
    :class:`dem_lammps.errors.LammpsRunError` otherwise."""
    global _MPI_LIB
    if _MPI_LIB is not None:
        return _MPI_LIB
    lib = ctypes.CDLL(find_mpi_library() or MPI_SONAME, mode=ctypes.RTLD_GLOBAL)
    buf, n = ctypes.create_string_buffer(8192), ctypes.c_int(0)
    lib.MPI_Get_library_version(buf, ctypes.byref(n))
    text = buf.value.decode(errors="replace")
    if not any(k in text for k in ("MPICH", "Intel(R) MPI", "CRAY MPICH")):
        from .errors import LammpsRunError  # noqa: PLC0415

        raise LammpsRunError(
            f"a scene on several ranks needs an MPI of MPICH's ABI (libmpi.so.12: the mpich "
            f"wheel); this one is {text.splitlines()[0] if text else 'unknown'!r}"
        )
    _MPI_LIB = lib
    return lib


def _check(rc: int, call: str) -> None:
    if rc != 0:
        from .errors import LammpsRunError  # noqa: PLC0415

        raise LammpsRunError(f"{call} failed (MPI error code {rc})")


def mpi_init() -> None:
    """Initialise MPI in this process unless it is already (LAMMPS then uses it as is)."""
    lib = mpi_library()
    flag = ctypes.c_int(0)
    lib.MPI_Initialized(ctypes.byref(flag))
    if not flag.value:
        _check(lib.MPI_Init(None, None), "MPI_Init")


def mpi_finalize() -> None:
    """Finalise MPI (after the last LAMMPS instance of this process is closed)."""
    lib = mpi_library()
    flag = ctypes.c_int(0)
    lib.MPI_Finalized(ctypes.byref(flag))
    if not flag.value:
        lib.MPI_Finalize()


def mpi_abort(code: int) -> None:
    """End every rank of the job at once with exit status ``code`` (a failure one rank
    alone met: the others would wait for it in their next collective call)."""
    mpi_library().MPI_Abort(MPICH_COMM_WORLD, int(code))


def _world(call: str) -> int:
    out = ctypes.c_int(0)
    _check(getattr(mpi_library(), call)(MPICH_COMM_WORLD, ctypes.byref(out)), call)
    return out.value


def world_rank() -> int:
    """This process's rank in ``MPI_COMM_WORLD`` (MPI initialised)."""
    return _world("MPI_Comm_rank")


def world_size() -> int:
    """The number of ranks of ``MPI_COMM_WORLD`` (MPI initialised)."""
    return _world("MPI_Comm_size")


def agree_max(values: list[int]) -> list[int]:
    """The element-wise largest of ``values`` over all ranks (``MPI_Allreduce`` with
    ``MPI_MAX``; collective: every rank calls it with as many values)."""
    n = len(values)
    send, recv = (ctypes.c_int * n)(*values), (ctypes.c_int * n)()
    rc = mpi_library().MPI_Allreduce(send, recv, n, MPICH_INT, MPICH_MAX, MPICH_COMM_WORLD)
    _check(rc, "MPI_Allreduce")
    return list(recv)


def find_mpiexec() -> str:
    """The ``mpiexec`` launcher of the mpich wheel (``<env>/bin/mpiexec``).

    ``$PIDIM_MPIEXEC`` overrides; falls back to ``mpiexec`` on ``PATH``; raises
    :class:`dem_lammps.errors.MpiNotFoundError` when there is none.
    """
    override = os.environ.get("PIDIM_MPIEXEC")
    if override:
        return override
    for prefix in _env_prefixes():
        for name in ("mpiexec", "mpiexec.hydra", "mpirun"):
            p = prefix / "bin" / name
            if p.exists() and os.access(p, os.X_OK):
                return str(p)
    exe = shutil.which("mpiexec")
    if exe:
        return exe
    # imported here: the error classes import the engine, which the MPI ranks must not
    from .errors import MpiNotFoundError  # noqa: PLC0415

    raise MpiNotFoundError(
        "no mpiexec found: install the 'mpich' wheel into this environment "
        "(pip install mpich) or set PIDIM_MPIEXEC to an MPI launcher"
    )


def mpi_environment(omp_threads: int = 1) -> dict[str, str]:
    """Environment for the MPI ranks: ``<env>/lib`` prepended to
    ``LD_LIBRARY_PATH`` (belt and braces next to :func:`load_lammps`'s preload)
    and ``OMP_NUM_THREADS`` pinned (one thread per rank; no oversubscription)."""
    env = dict(os.environ)
    lib = find_mpi_library()
    if lib:
        d = os.path.dirname(lib)
        old = env.get("LD_LIBRARY_PATH", "")
        env["LD_LIBRARY_PATH"] = d + (os.pathsep + old if old else "")
    env["OMP_NUM_THREADS"] = str(omp_threads)
    return env


def version_string(lmp) -> str:
    """``'22 Jul 2025'`` for a LAMMPS instance whose ``version()`` is 20250722."""
    v = str(lmp.version())
    try:
        return f"{int(v[6:8])} {_MONTHS[int(v[4:6]) - 1]} {v[0:4]}"
    except (ValueError, IndexError):
        return v


def lammps_version() -> dict:
    """``{'version': 20250722, 'version_string': '22 Jul 2025', 'has_granular': True,
    'has_mpi': True}`` of the installed LAMMPS (creates and closes one serial instance)."""
    lammps = load_lammps()
    lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        info = {
            "version": int(lmp.version()),
            "version_string": version_string(lmp),
            "has_granular": bool(lmp.has_package("GRANULAR")),
            "has_mpi": bool(lmp.has_mpi_support),
        }
    finally:
        lmp.close()
    return info
