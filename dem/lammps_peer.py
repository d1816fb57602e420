"""LAMMPS peer run for the DEM speed benchmark.

Runs the same polydisperse, cohesive particle bed as the numba engine in
LAMMPS (pip wheel ``lammps`` + ``mpich``, GRANULAR package) and reports its
throughput, so the benchmark can compare particle-steps per second at equal
physics and equal contact density.

Public API
----------
``load_lammps()``
    Import the ``lammps`` Python module, first making ``libmpi.so.12`` (shipped
    by the ``mpich`` wheel in ``<env>/lib``) loadable.  Reusable by a later
    LAMMPS backend.
``find_mpiexec()``, ``mpi_environment()``
    The mpich wheel's launcher and an environment for the launched ranks.
``bed_params()``
    The benchmark's AlSi10Mg parameter dict (E scaled by 1e-3, Rayleigh time step).
``lammps_contact_coeffs(params, radii)``
    Map the physical parameters onto LAMMPS ``pair_style granular`` coefficients
    (documented there: cohesion mapping, viscoelastic damping, rolling stiffness).
``make_test_bed(n, seed)``
    A deposited, non-overlapping bed of ``n`` spheres from the benchmark PSD.
``run_lammps_bed(positions, radii, box, params, n_steps, nprocs=1, settle_steps=0)``
    Build and run the bed in LAMMPS on ``nprocs`` MPI ranks (``mpiexec``
    subprocess, data through temporary files); returns a dict of timings,
    contact statistics, final positions and the LAMMPS version.
``count_contacts(positions, radii)``
    Geometric particle–particle contact count (pairs with ``d < r_i + r_j``).

Box convention: ``box = [[xlo, xhi], [ylo, yhi], [zlo, zhi]]`` in metres.  The
planes ``x = xlo``, ``x = xhi``, ``y = ylo``, ``y = yhi`` are side walls and
``z = zlo`` is the floor; all use the particle–particle contact model.
``zhi`` is only the initial top of the domain (open top: the LAMMPS domain is
shrink-wrapped upward, so no particle is lost).

This module imports only numpy at import time; LAMMPS is loaded lazily, so it
can be imported (and documented) where LAMMPS is not installed.  The parent-side
helpers (``bed_params``, ``make_test_bed``) use the engine (``dem.materials``,
``dem.timestep``, ``dem.psd``, ``dem.packing``), imported inside the functions, so
the MPI worker never imports ``dem``.  Run as a
script (``python lammps_peer.py worker CONFIG.json``) it is the MPI worker.
"""

from __future__ import annotations

import ctypes
import glob
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = [
    "find_mpi_library",
    "load_lammps",
    "find_mpiexec",
    "mpi_environment",
    "lammps_version",
    "bed_params",
    "make_test_bed",
    "lammps_contact_coeffs",
    "granular_model_args",
    "build_commands",
    "count_contacts",
    "run_lammps_bed",
]

MPI_SONAME = "libmpi.so.12"

# --------------------------------------------------------------------------
# locating / loading LAMMPS and MPI
# --------------------------------------------------------------------------


def _env_prefixes() -> list[Path]:
    """Candidate environment prefixes: the running interpreter's venv first."""
    cands = [Path(sys.prefix), Path(sys.executable).resolve().parent.parent,
             Path(sys.executable).parent.parent, Path(sys.base_prefix)]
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


_LAMMPS_MODULE = None


def load_lammps():
    """Import and return the ``lammps`` Python module, ready to instantiate.

    The ``lammps`` pip wheel's ``liblammps.so`` needs ``libmpi.so.12``, which
    the ``mpich`` wheel places in ``<env>/lib`` -- a directory not on the
    loader path, so a bare ``import lammps; lammps.lammps()`` fails with
    ``OSError: libmpi.so.12: cannot open shared object file``.  This function
    preloads that library with ``ctypes.CDLL(path, mode=RTLD_GLOBAL)`` (found
    by :func:`find_mpi_library`) so that the later ``dlopen`` of
    ``liblammps.so`` resolves against it.  No manual step (no
    ``LD_LIBRARY_PATH``) is needed.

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


def find_mpiexec() -> str:
    """The ``mpiexec`` launcher of the mpich wheel (``<env>/bin/mpiexec``).

    ``$PIDIM_MPIEXEC`` overrides; falls back to ``mpiexec`` on ``PATH``.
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
    raise FileNotFoundError("no mpiexec found: install the 'mpich' wheel into this environment")


def mpi_environment(omp_threads: int = 1) -> dict:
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


def lammps_version() -> dict:
    """``{'version': 20250722, 'version_string': '22 Jul 2025', 'packages': [...]}``
    of the installed LAMMPS (creates and closes one serial instance)."""
    lammps = load_lammps()
    lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        info = {
            "version": int(lmp.version()),
            "version_string": _version_string(lmp),
            "has_granular": bool(lmp.has_package("GRANULAR")),
            "has_mpi": bool(lmp.has_mpi_support),
        }
    finally:
        lmp.close()
    return info


def _version_string(lmp) -> str:
    v = str(lmp.version())
    months = ["Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"]
    try:
        return f"{int(v[6:8])} {months[int(v[4:6]) - 1]} {v[0:4]}"
    except (ValueError, IndexError):
        return v


# --------------------------------------------------------------------------
# physical parameters
# --------------------------------------------------------------------------


def bed_params(e_scale: float = 1e-3, dt_fraction: float = 0.4, r_min: float = 10e-6) -> dict:
    """Benchmark parameters (AlSi10Mg, SI units) as a plain dict.

    ``E = 75 GPa * e_scale``, ``dt = dt_fraction * T_r(r_min)`` with the engine's
    Rayleigh time (:func:`dem.timestep.time_step`).  ``w_jkr`` is the surface
    energy gamma (J/m^2); see :func:`lammps_contact_coeffs`.
    """
    from dem.materials import Material  # noqa: PLC0415  (keeps the worker free of dem)
    from dem.timestep import time_step  # noqa: PLC0415

    mat = Material("AlSi10Mg", 75e9 * e_scale, 0.33, 2670.0)
    return {
        "E": mat.youngs_modulus,
        "nu": mat.poisson_ratio,
        "density": mat.density,
        "mu_s": 0.2,
        "mu_r": 0.05,
        "w_jkr": 1e-3,
        "c_res": 0.54,
        "dt": time_step(dt_fraction, r_min, mat),
        "gravity": 9.81,
    }


# PSD: number-based log-normal, median 33.95 um, geometric std 1.23, truncated to 20-60 um
PSD_MEDIAN = 33.95e-6
PSD_GSD = 1.23
PSD_DMIN = 20e-6
PSD_DMAX = 60e-6


def make_test_bed(n: int = 10_000, seed: int = 0, width: float | None = None,
                  candidates: int = 24, height_factor: float = 3.0,
                  method: str = "deposit"):
    """A non-overlapping bed of ``n`` PSD spheres in a square box with walls.

    Diameters: :class:`dem.psd.LogNormalPSD` ``(33.95 um, 1.23, 20 um, 60 um)``
    (number-based log-normal, truncated), drawn with ``numpy.random.default_rng(seed)``.

    ``method='deposit'`` (default): sequential ballistic deposition,
    :func:`dem.packing.deposit` -- each sphere (random order) is dropped at the
    lowest of ``candidates`` random (x, y) positions and stops where it first
    touches the floor or a placed sphere (placed at 1 nm gap, so nothing
    overlaps).  This gives a loose, nearly touching packing that settles within
    a few thousand steps; a sparse jittered lattice would need ~1e5 steps of
    free fall at the Rayleigh time step (dt ~ 0.13 us) before contacts form.
    ``method='lattice'``: jittered cubic lattice, spacing ``1.02 * d_max``.

    ``width`` defaults to ``1 mm * sqrt(n / 1e4)``.  Returns
    ``(positions (n,3), radii (n,), box (3,2))`` with the floor at ``z = 0``;
    ``box[2][1]`` is ``height_factor`` times the top of the bed.
    """
    from dem.packing import deposit  # noqa: PLC0415
    from dem.psd import LogNormalPSD  # noqa: PLC0415

    rng = np.random.default_rng(seed)
    d = LogNormalPSD(PSD_MEDIAN, PSD_GSD, PSD_DMIN, PSD_DMAX).sample(n, rng)
    r = 0.5 * d
    if width is None:
        width = 1.0e-3 * math.sqrt(n / 1e4)
    L = float(width)
    if method == "lattice":
        a = 1.02 * d.max()
        m = int(L // a)
        if m < 1:
            raise ValueError("box narrower than one particle")
        nz = int(math.ceil(n / (m * m)))
        ii, jj, kk = np.meshgrid(np.arange(m), np.arange(m), np.arange(nz), indexing="ij")
        sites = np.stack([ii.ravel(), jj.ravel(), kk.ravel()], axis=1)[:n]
        sites = sites[np.lexsort((sites[:, 1], sites[:, 0], sites[:, 2]))][:n]
        pos = (sites + 0.5) * a
        slack = 0.5 * (a - d)[:, None]
        pos = pos + rng.uniform(-1, 1, size=(n, 3)) * slack * np.array([1, 1, 0.0])
    elif method == "deposit":
        pos = deposit(r, L, rng, candidates=candidates, gap=1e-9)
    else:
        raise ValueError(f"unknown method {method!r}")
    top = float(np.max(pos[:, 2] + r))
    box = np.array([[0.0, L], [0.0, L], [0.0, height_factor * top]])
    return pos, r, box


def lammps_contact_coeffs(params: dict, radii) -> dict:
    """LAMMPS ``pair_style granular`` coefficients for the benchmark physics.

    Normal model ``jkr E eta_n0 nu gamma`` (LAMMPS argument order: Young's
    modulus, damping coefficient, Poisson ratio, cohesion).
    LAMMPS's JKR force is ``F = 4E*a^3/(3R*) - 2 pi a^2 sqrt(4 gamma E* / (pi a))
    = 4E*a^3/(3R*) - sqrt(16 pi gamma E* a^3)`` with pull-off force
    ``3 pi gamma R*``, i.e. its cohesion is the **surface energy** gamma (the
    work of adhesion is ``w = 2 gamma``; classical JKR writes
    ``sqrt(8 pi w E* a^3)``).  Hence ``cohesion = params['w_jkr']`` when
    ``w_jkr`` is the surface energy gamma (the benchmark convention, default),
    or ``w_jkr / 2`` if ``params['w_jkr_convention'] == 'work_of_adhesion'``.
    ``E* = E / (2 (1 - nu^2))`` for like particles, as in LAMMPS.

    Damping ``viscoelastic``: LAMMPS normal damping force
    ``F_d = -eta_n0 * m* * a * v_n`` (LAMMPS refuses the restitution-based
    ``tsuji``/``coeff_restitution`` damping with JKR).  ``eta_n0`` is chosen so
    that at a reference contact it equals the restitution-based Hertzian
    dashpot ``C_n = 2 sqrt(5/6) beta sqrt(S_n m*)`` (``S_n = 2 E* a``,
    ``beta = -ln c / sqrt(ln^2 c + pi^2)``), giving
    ``eta_n0 = 2 sqrt(5/6) beta sqrt(2 E* / (m* a_ref))``.  The reference
    contact is two median spheres (radius of the median diameter of ``radii``)
    at the JKR zero-load contact radius ``a_ref = (9 pi gamma R*^2 / E*)^(1/3)``.
    (Viscoelastic damping scales as ``a``, the Hertzian dashpot as ``sqrt(a)``:
    at larger overlaps LAMMPS damps somewhat more.)

    Tangential ``mindlin NULL 1.0 mu_s``: ``k_t`` derived by LAMMPS from E, nu
    (``8 G* a``), tangential damping = 1.0 x normal damping, Coulomb ``mu_s``.

    Rolling ``sds k_roll gamma_roll mu_r``: LAMMPS's sds rolling force acts on
    the relative rolling displacement ``xi_r`` (length) with torque
    ``R* x F_r``, so a torque stiffness ``k_r`` (N m/rad) is ``k_roll R*^2``.
    Ai et al. (2011): ``k_r = 2.25 k_n mu_r^2 R*^2`` -> ``k_roll = 2.25 k_n mu_r^2``
    with ``k_n = 2 E* a_ref`` (tangent Hertz stiffness at the reference
    contact).  ``gamma_roll`` from Ai's viscous rolling damping
    ``C_r = 0.3 * 2 sqrt(I_r k_r)``, ``I_r = 0.7 m r^2`` (equal spheres),
    divided by ``R*^2``.
    """
    E = float(params["E"])
    nu = float(params["nu"])
    rho = float(params["density"])
    gamma = float(params["w_jkr"])
    if params.get("w_jkr_convention", "surface_energy") == "work_of_adhesion":
        gamma *= 0.5
    c = float(params["c_res"])
    mu_s = float(params["mu_s"])
    mu_r = float(params["mu_r"])
    r_med = 0.5 * float(np.median(2.0 * np.asarray(radii, dtype=float)))
    R_star = 0.5 * r_med
    E_star = E / (2.0 * (1.0 - nu * nu))
    m = 4.0 / 3.0 * math.pi * r_med ** 3 * rho
    m_star = 0.5 * m
    a_ref = (9.0 * math.pi * gamma * R_star ** 2 / E_star) ** (1.0 / 3.0) if gamma > 0 else \
        (R_star * 1e-3 * R_star) ** 0.5
    lnc = math.log(c)
    beta = -lnc / math.sqrt(lnc * lnc + math.pi ** 2)
    eta_n0 = 2.0 * math.sqrt(5.0 / 6.0) * beta * math.sqrt(2.0 * E_star / (m_star * a_ref))
    k_n = 2.0 * E_star * a_ref
    k_roll = 2.25 * k_n * mu_r ** 2
    k_r = k_roll * R_star ** 2
    I_r = 0.7 * m * r_med ** 2
    gamma_roll = 0.3 * 2.0 * math.sqrt(I_r * k_r) / R_star ** 2
    return {
        "E": E, "nu": nu, "cohesion": gamma, "eta_n0": eta_n0, "damp_t": 1.0,
        "mu_s": mu_s, "k_roll": k_roll, "gamma_roll": gamma_roll, "mu_r": mu_r,
        "beta": beta, "a_ref": a_ref, "R_star_ref": R_star, "m_star_ref": m_star,
        "E_star": E_star, "k_n_ref": k_n,
    }


def granular_model_args(coeffs: dict, cohesion_factor: float = 1.0) -> str:
    """The model part shared by ``pair_coeff * *`` and ``fix wall/gran granular``."""
    c = coeffs
    return (f"jkr {c['E']:.9g} {c['eta_n0']:.9g} {c['nu']:.9g} {c['cohesion'] * cohesion_factor:.9g} "
            f"damping viscoelastic "
            f"tangential mindlin NULL {c['damp_t']:.9g} {c['mu_s']:.9g} "
            f"rolling sds {c['k_roll']:.9g} {c['gamma_roll']:.9g} {c['mu_r']:.9g}")


# --------------------------------------------------------------------------
# LAMMPS input
# --------------------------------------------------------------------------


def _write_data_file(path: str, positions, radii, params, domain) -> None:
    pos = np.asarray(positions, dtype=float)
    r = np.asarray(radii, dtype=float)
    n = len(r)
    rho = float(params["density"])
    with open(path, "w") as f:
        f.write("pidim DEM bed for LAMMPS (atom_style sphere)\n\n")
        f.write(f"{n} atoms\n1 atom types\n\n")
        for (lo, hi), ax in zip(domain, "xyz"):
            f.write(f"{lo:.12e} {hi:.12e} {ax}lo {ax}hi\n")
        f.write("\nAtoms # sphere\n\n")
        lines = [f"{i + 1} 1 {2 * r[i]:.12e} {rho:.9g} {pos[i, 0]:.12e} {pos[i, 1]:.12e} {pos[i, 2]:.12e}\n"
                 for i in range(n)]
        f.writelines(lines)


def _settle_stages(settle_steps, settle_gravity_factor, settle_cohesion_factor, settle_stages):
    if settle_stages is not None:
        return [(int(a), float(b), float(c)) for a, b, c in settle_stages if int(a) > 0]
    if settle_steps and settle_steps > 0:
        return [(int(settle_steps), float(settle_gravity_factor), float(settle_cohesion_factor))]
    return []


def build_commands(data_file: str, box, params: dict, coeffs: dict, *, nprocs: int = 1,
                   skin: float = 5e-6, settle_stages=(), n_steps: int = 0) -> dict:
    """LAMMPS commands as three lists: ``setup``, ``settle`` and ``run``.

    ``settle_stages`` is a sequence of ``(steps, gravity_factor,
    cohesion_factor)``: untimed runs with gravity ``g * gravity_factor`` and
    JKR cohesion ``gamma * cohesion_factor`` (same model otherwise, walls
    included).  Before the timed run the benchmark model (cohesion 1x) and
    real gravity are (re)issued; re-issuing ``pair_coeff`` between runs keeps
    the contact history.
    """
    box = np.asarray(box, dtype=float)
    g = float(params["gravity"])
    walls = [f"xplane {box[0, 0]:.12e} {box[0, 1]:.12e}",
             f"yplane {box[1, 0]:.12e} {box[1, 1]:.12e}",
             f"zplane {box[2, 0]:.12e} NULL"]

    def model_cmds(cf: float, gf: float, first: bool) -> list[str]:
        m = granular_model_args(coeffs, cf)
        cmds = [] if first else [f"unfix wall{k}" for k in range(len(walls))] + ["unfix grav"]
        cmds.append(f"pair_coeff * * {m}")
        cmds += [f"fix wall{k} all wall/gran granular {m} {w}" for k, w in enumerate(walls)]
        cmds.append(f"fix grav all gravity {g * gf:.9g} vector 0 0 -1")
        return cmds

    setup = [
        "units si",
        "atom_style sphere",
        "atom_modify map array",
        "dimension 3",
        "boundary f f fm",
        "newton off",
        "comm_modify vel yes",
        "processors * * 1",
        f"read_data {data_file}",
        f"neighbor {skin:.9g} bin",
        "neigh_modify delay 0 every 1 check yes",
        "pair_style granular",
        f"timestep {float(params['dt']):.12e}",
        "fix integ all nve/sphere",
        "compute cont all contact/atom",
        "compute ncont all reduce sum c_cont",
        "thermo_style custom step atoms ke c_ncont cpu",
        "thermo_modify norm no lost error",
    ]
    settle: list[str] = []
    current = None
    for steps, gf, cf in settle_stages:
        if current != (gf, cf):
            settle += model_cmds(cf, gf, current is None)
            current = (gf, cf)
        settle += [f"thermo {max(1, steps)}", f"run {steps}"]
    # the timed run: benchmark model and real gravity (not re-issued if already
    # active, so wall-contact history is kept)
    run = [] if current == (1.0, 1.0) else model_cmds(1.0, 1.0, current is None)
    run += [f"thermo {max(1, n_steps)}"]
    return {"setup": setup, "settle": settle, "run": run, "n_steps": int(n_steps)}


def count_contacts(positions, radii, tol: float = 0.0) -> int:
    """Number of particle–particle pairs with ``|x_i - x_j| < r_i + r_j + tol``."""
    from scipy.spatial import cKDTree  # noqa: PLC0415

    pos = np.asarray(positions, dtype=float)
    r = np.asarray(radii, dtype=float)
    tree = cKDTree(pos)
    pairs = tree.query_pairs(2.0 * r.max() + tol, output_type="ndarray")
    if len(pairs) == 0:
        return 0
    d = np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
    return int(np.count_nonzero(d < r[pairs[:, 0]] + r[pairs[:, 1]] + tol))


# --------------------------------------------------------------------------
# driver and worker
# --------------------------------------------------------------------------


# Run this file as the worker without putting dem/ (or the cwd) on sys.path,
# so sibling modules of dem/ cannot shadow stdlib/third-party imports and the
# (possibly heavy) dem package __init__ is not imported by every rank.
_WORKER_BOOT = ("import runpy, sys; p, c = sys.argv[1:3]; "
                "sys.path[:] = [q for q in sys.path if q not in ('', '.')]; "
                "sys.argv = [p, 'worker', c]; runpy.run_path(p, run_name='__main__')")


def run_lammps_bed(positions, radii, box, params: dict, n_steps: int, nprocs: int = 1,
                   settle_steps: int = 0, *, settle_gravity_factor: float = 1.0,
                   settle_cohesion_factor: float = 1.0, settle_stages=None, skin: float = 5e-6,
                   timeout: float | None = None, keep_dir: str | None = None,
                   log: bool = False) -> dict:
    """Run the bed in LAMMPS for ``n_steps`` (after ``settle_steps`` untimed).

    Launches ``mpiexec -n nprocs <python> -c <boot> lammps_peer.py cfg.json``
    (i.e. this file run as the worker)
    (also for ``nprocs=1``), with the mpich wheel's ``mpiexec`` and one OpenMP
    thread per rank; inputs and outputs go through a temporary directory.

    Settling (untimed): ``settle_steps`` with ``settle_gravity_factor`` and
    ``settle_cohesion_factor`` (defaults 1: the benchmark model), or a list
    ``settle_stages=[(steps, gravity_factor, cohesion_factor), ...]``
    (overrides the three).  A fast way to a settled bed from
    :func:`make_test_bed` is ``[(8000, 100, 0), (4000, 1, 1)]``: collapse
    without cohesion at 100 g, then relax with the full model at 1 g (gives
    ~4 particle–particle contacts per particle).

    Only the timed ``run n_steps`` is timed: ``wall_s`` is wall time around the
    ``run`` command on rank 0 after an MPI barrier (includes LAMMPS's per-run
    setup, ~ms); ``loop_s`` is LAMMPS's own loop time (thermo ``cpu``, the
    "Loop time" of the log), used for ``particle_steps_per_s``.

    Returns a dict with ``particles``, ``steps``, ``ranks``, ``wall_s``,
    ``loop_s``, ``particle_steps_per_s`` (= particles * steps / loop_s),
    ``particle_steps_per_s_wall``, ``contacts_per_particle`` (particle–particle
    only, = 2 * pairs_in_contact / N, geometric ``d < r_i + r_j`` at the end of
    the timed run), ``contacts_per_particle_start`` (same, at its start),
    ``contacts_per_particle_lammps`` (LAMMPS ``compute contact/atom`` summed / N
    at the end), ``lammps_version`` (e.g. '22 Jul 2025'), ``lammps_version_int``,
    ``coeffs`` (the LAMMPS coefficients used), ``commands`` and final
    ``positions`` (N,3 array, by input order), ``settle_s``, ``lost_atoms``.
    """
    pos = np.asarray(positions, dtype=float)
    r = np.asarray(radii, dtype=float)
    box = np.asarray(box, dtype=float)
    n = len(r)
    if pos.shape != (n, 3):
        raise ValueError("positions must be (N, 3) and match radii")
    coeffs = lammps_contact_coeffs(params, r)
    # domain slightly larger than the wall planes so no particle crosses a fixed boundary
    margin = float(r.min())
    top = max(float(box[2, 1]), float(np.max(pos[:, 2] + r)) + margin)
    domain = [[box[0, 0] - margin, box[0, 1] + margin],
              [box[1, 0] - margin, box[1, 1] + margin],
              [box[2, 0] - margin, top]]
    tmp_ctx = None
    if keep_dir is None:
        tmp_ctx = tempfile.TemporaryDirectory(prefix="lammps_peer_")
        work = tmp_ctx.name
    else:
        work = keep_dir
        os.makedirs(work, exist_ok=True)
    try:
        data_file = os.path.join(work, "bed.data")
        _write_data_file(data_file, pos, r, params, domain)
        stages = _settle_stages(settle_steps, settle_gravity_factor, settle_cohesion_factor,
                                settle_stages)
        cmds = build_commands(data_file, box, params, coeffs, nprocs=nprocs, skin=skin,
                              settle_stages=stages, n_steps=n_steps)
        cfg = {"commands": cmds, "out": os.path.join(work, "out.npz"),
               "log": os.path.join(work, "log.lammps") if log else "none", "n": n}
        cfg_path = os.path.join(work, "cfg.json")
        with open(cfg_path, "w") as f:
            json.dump(cfg, f)
        argv = [find_mpiexec(), "-n", str(int(nprocs)), sys.executable, "-c", _WORKER_BOOT,
                os.path.abspath(__file__), cfg_path]
        proc = subprocess.run(argv, env=mpi_environment(), capture_output=True, text=True,
                              timeout=timeout, cwd=work)
        if proc.returncode != 0 or not os.path.exists(cfg["out"]):
            raise RuntimeError(f"LAMMPS worker failed (rc={proc.returncode}):\n"
                               f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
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


def _gather_x(lmp, n: int) -> np.ndarray:
    x = lmp.gather_atoms("x", 1, 3)
    return np.ctypeslib.as_array(x, shape=(n * 3,)).reshape(n, 3).copy()


def _worker(cfg_path: str) -> int:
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
        meta = {"ranks": size, "wall_s": wall_s, "loop_s": loop_s, "settle_s": settle_s,
                "ncont_end": ncont, "natoms": natoms, "ke_end": ke,
                "version": int(lmp.version()), "version_string": _version_string(lmp)}
        np.savez(cfg["out"], x_start=x_start, x_end=x_end, meta=json.dumps(meta))
    lmp.close()
    return 0


def _bench(argv: list[str]) -> int:
    """``python -m dem.lammps_peer bench [--n N] [--steps S] [--ranks 1 2] [--seed K]``:
    build the test bed, settle it once (untimed, on the largest rank count),
    then time ``S`` steps from the settled state on each rank count."""
    import argparse  # noqa: PLC0415

    ap = argparse.ArgumentParser(prog="lammps_peer bench")
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--collapse-steps", type=int, default=8000)
    ap.add_argument("--relax-steps", type=int, default=4000)
    a = ap.parse_args(argv)
    params = bed_params()
    pos, r, box = make_test_bed(a.n, seed=a.seed)
    t0 = time.perf_counter()
    settled = run_lammps_bed(pos, r, box, params, n_steps=0, nprocs=max(a.ranks),
                             settle_stages=[(a.collapse_steps, 100.0, 0.0),
                                            (a.relax_steps, 1.0, 1.0)])
    print(f"settled {a.n} particles in {time.perf_counter() - t0:.1f} s: "
          f"{settled['contacts_per_particle']:.2f} p-p contacts/particle", flush=True)
    rows = []
    for nr in a.ranks:
        res = run_lammps_bed(settled["positions"], r, box, params, n_steps=a.steps, nprocs=nr)
        row = {k: res[k] for k in ("particles", "steps", "ranks", "wall_s", "loop_s",
                                    "particle_steps_per_s", "particle_steps_per_s_wall",
                                    "contacts_per_particle_start", "contacts_per_particle",
                                    "lammps_version")}
        rows.append(row)
        print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":  # MPI worker / benchmark entry point
    if len(sys.argv) == 3 and sys.argv[1] == "worker":
        sys.exit(_worker(sys.argv[2]))
    if len(sys.argv) >= 2 and sys.argv[1] == "bench":
        sys.exit(_bench(sys.argv[2:]))
    print("usage: python lammps_peer.py worker CONFIG.json | bench [--n N --steps S --ranks 1 2]",
          file=sys.stderr)
    sys.exit(2)
