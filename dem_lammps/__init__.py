"""dem_lammps: the benchmark bed of the ``dem`` engine run in LAMMPS (GRANULAR package).

The same polydisperse, cohesive AlSi10Mg bed as ``benchmarks/bed.py`` (same positions, radii,
box, material, time step and gravity) runs in LAMMPS (pip wheels ``lammps`` and ``mpich``) on
one or more MPI ranks, and reports its throughput and contact density, so that the benchmark
compares particle-steps per second against a widely used code. It depends on ``dem``; ``dem``
does not import it (``dem.scenes.backend`` imports :mod:`dem_lammps.scene_backend` only when a
scene asks for ``backend="lammps"``).

**What is the same in both engines, and what is not.** The same: E (scaled), nu, rho, the
PSD and the particles, mu_s, mu_r, the surface energy gamma = ``w_jkr``, the restitution c_res
as the input of the normal damping, the JKR normal force (LAMMPS's is the engine's, in the
same gamma convention), the Mindlin tangential stiffness 8 G* a with the Coulomb cap at
mu_s L, L = ``abs(F_n + 2 F_c)`` (F_c = 3 pi gamma R*; LAMMPS's JKR load and the engine's
default, after Thornton & Yin 1991), walls of the particle material, the time step and
gravity.

Different (the coefficients are in :func:`dem_lammps.coefficients.lammps_contact_coeffs`):

- **normal damping**: the engine's Tsuji dashpot 2 sqrt(5/6) beta sqrt(S_n m*), S_n = 2 E* a,
  grows as sqrt(a); LAMMPS (which refuses restitution-based damping with JKR) uses
  ``viscoelastic``, eta_n0 m* a, linear in a. eta_n0 makes the two equal at one reference
  contact (two median spheres at the JKR zero-load contact radius); LAMMPS damps more in
  larger contacts and less in smaller ones, so its restitution is not exactly c_res.
- **tangential damping**: the engine's is the Tsuji form with S_t = 8 G* a; LAMMPS's is 1.0 x
  its normal damping coefficient (about 1.1 x the engine's at the reference contact for
  nu = 0.33).
- **rolling**: the engine's default is CDT (the paper's model 1: a constant torque
  mu_r L R_i against each particle's own spin, L the load of the Coulomb cap); LAMMPS's
  ``sds`` is a spring-dashpot-slider on the relative rolling displacement (stiffness
  2.25 k_n mu_r^2 after Ai et al. 2011 with k_n taken at the reference contact, damping 0.3 of
  critical, slider at mu_r L, torque arm R*): it reaches static equilibrium where CDT
  chatters.
- **JKR break**: the engine's default ``jkr`` holds a contact in tension down to
  delta_c = -3 a_c^2 / r* (a_c = (pi gamma r*^2 / (4 E*))^(1/3)); LAMMPS releases it at the
  separation (3 pi^2 gamma^2 R* / (16 E*^2))^(1/3) = 3^(1/3) a_c^2 / r* (about 2.1 times
  shorter), the force minimum: the engine's ``normal="jkr-fmin"`` does the same.
- **integration and neighbours**: leapfrog and the engine's Verlet list against LAMMPS's
  velocity Verlet (``fix nve/sphere``) and its ``neighbor`` skin; not bitwise comparable.
- **contact count**: the engine counts its active contacts (JKR contacts in tension included);
  this package counts geometric overlaps d < r_i + r_j (:func:`count_contacts`), which
  ``benchmarks/bed.py`` also reports for the engine.

So the benchmark compares the cost of comparable, not identical, physics at equal contact
density; docs/physics.md, "Measured facts about this engine" lists what was measured of the
differences.

**Modules, one job each:**

- :mod:`~dem_lammps.mpi`: finding the MPI library and launcher, loading ``lammps``
  (:func:`load_lammps`, :func:`find_mpiexec`, :func:`mpi_environment`, :func:`lammps_version`);
- :mod:`~dem_lammps.coefficients`: the engine's parameters as ``pair_style granular``
  coefficients (:func:`lammps_contact_coeffs`, :func:`granular_model_args`);
- :mod:`~dem_lammps.deck`: the data file and the command lists of a run
  (:func:`write_data_file`, :func:`build_commands`);
- :mod:`~dem_lammps.driver`: launching the ranks and collecting the result
  (:func:`run_lammps_bed`);
- :mod:`~dem_lammps.worker`: what each MPI rank runs (imports no ``dem``);
- :mod:`~dem_lammps.bed`: the benchmark bed and its parameters, from the shipped powder tables
  (:func:`bed_params`, :func:`make_test_bed`);
- :mod:`~dem_lammps.contacts`: the geometric contact count (:func:`count_contacts`);
- :mod:`~dem_lammps.errors`: its errors, in the hierarchy of :mod:`dem.errors`;
- :mod:`~dem_lammps.twobody`: two-body set-ups run in both engines, serial LAMMPS through
  its Python module (:func:`~dem_lammps.twobody.run`, :func:`~dem_lammps.twobody.case`,
  :func:`~dem_lammps.twobody.lammps_model`), the verification of ``docs/lammps.md``;
- :mod:`~dem_lammps.scene_backend`: the scenes on LAMMPS, the backend of ``dem run ...
  --backend lammps`` (:class:`~dem_lammps.scene_backend.LammpsBackend`): our scene code at
  the chunk boundaries, LAMMPS's dynamics between them;
- :mod:`~dem_lammps.scene_ranks`: a scene on N MPI ranks (``dem run ... --backend lammps
  --np N``): the launch and what each rank runs;
- :mod:`~dem_lammps.cli`: ``python -m dem_lammps bench`` and ``python -m dem_lammps twobody``.

The names below are importable from ``dem_lammps`` itself; they are loaded on first use, so
that ``import dem_lammps`` (and each MPI rank) does not import the engine or LAMMPS.
"""

from importlib import import_module

_EXPORTS = {
    "find_mpi_library": "mpi",
    "load_lammps": "mpi",
    "find_mpiexec": "mpi",
    "mpi_environment": "mpi",
    "lammps_version": "mpi",
    "lammps_contact_coeffs": "coefficients",
    "granular_model_args": "coefficients",
    "write_data_file": "deck",
    "build_commands": "deck",
    "run_lammps_bed": "driver",
    "bed_params": "bed",
    "make_test_bed": "bed",
    "count_contacts": "contacts",
    "LammpsInputError": "errors",
    "LammpsRunError": "errors",
    "MpiNotFoundError": "errors",
    "LammpsBackend": "scene_backend",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'dem_lammps' has no attribute {name!r}")
    value = getattr(import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
