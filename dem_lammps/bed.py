"""The benchmark bed: a deposited polydisperse AlSi10Mg bed and its parameters.

The solid (E, nu, rho), the contact coefficients mu_s and c_res and the PSD (number-based
log-normal median, gsd, caps) are those of the shipped powder tables
(:func:`dem.powders.powder`, ``datasets/powders/``); nothing of the material is written here.
The benchmark's own choices are the E scale, the time-step fraction and the two calibration
parameters mu_r and w_jkr, which Table 5 gives only as ranges.

This module imports the engine; the MPI ranks never import it (:mod:`dem_lammps.worker`).
"""

from __future__ import annotations

import math

import numpy as np

from dem.packing import deposit
from dem.powders import powder
from dem.timestep import time_step

from .errors import LammpsInputError

#: The powder of the benchmark bed (a name of the shipped tables).
MATERIAL = "AlSi10Mg"
#: Rolling friction and surface energy [J/m^2] of the benchmark: inside AlSi10Mg's Table 5
#: ranges (mu_r 0.02-0.12, w_jkr 5e-4 - 3.5e-3 J/m^2), chosen, not measured.
MU_R = 0.05
W_JKR = 1e-3
#: Gravity [m/s^2] (docs/physics.md, "Contact model").
GRAVITY = 9.81


def bed_params(
    e_scale: float = 1e-3,
    dt_fraction: float = 0.4,
    r_min: float | None = None,
    material: str = MATERIAL,
) -> dict:
    """Benchmark parameters (SI units) as a plain dict, the powder from the shipped tables.

    ``E = e_scale * E_real``; ``nu``, ``density``, ``mu_s``, ``c_res`` of ``material``
    (Table 5); ``mu_r`` = :data:`MU_R`, ``w_jkr`` = :data:`W_JKR` (the surface energy gamma,
    see :func:`dem_lammps.coefficients.lammps_contact_coeffs`); ``dt = dt_fraction * T_r``,
    the engine's Rayleigh time (:func:`dem.timestep.time_step`) at ``r_min``, by default the
    smallest radius of the PSD (c_low / 2: 10 um for AlSi10Mg); ``gravity`` 9.81 m/s^2.
    """
    p = powder(material)
    mat = p.scaled_material(e_scale)
    if r_min is None:
        r_min = 0.5 * p.psd.d_min
    return {
        "E": mat.youngs_modulus,
        "nu": mat.poisson_ratio,
        "density": mat.density,
        "mu_s": p.mu_s,
        "mu_r": MU_R,
        "w_jkr": W_JKR,
        "c_res": p.c_res,
        "dt": time_step(dt_fraction, r_min, mat),
        "gravity": GRAVITY,
    }


def make_test_bed(
    n: int = 10_000,
    seed: int = 0,
    width: float | None = None,
    candidates: int = 24,
    height_factor: float = 3.0,
    method: str = "deposit",
    material: str = MATERIAL,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A non-overlapping bed of ``n`` PSD spheres in a square box with walls.

    Diameters: the capped number-based log-normal PSD of ``material`` from the shipped tables
    (:attr:`dem.powders.Powder.psd`; AlSi10Mg: 33.95 um, gsd 1.23, 20-60 um), drawn with
    ``numpy.random.default_rng(seed)``.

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
    rng = np.random.default_rng(seed)
    d = powder(material).psd.sample(n, rng)
    r = 0.5 * d
    if width is None:
        width = 1.0e-3 * math.sqrt(n / 1e4)
    L = float(width)
    if method == "lattice":
        a = 1.02 * d.max()
        m = int(L // a)
        if m < 1:
            raise LammpsInputError(
                f"width = {L:g} m is narrower than one lattice cell "
                f"({a:g} m): give a larger width or more particles"
            )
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
        raise LammpsInputError(f"method = {method!r}: expected 'deposit' or 'lattice'")
    top = float(np.max(pos[:, 2] + r))
    box = np.array([[0.0, L], [0.0, L], [0.0, height_factor * top]])
    return pos, r, box
