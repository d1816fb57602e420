"""Mapping the engine's contact parameters onto LAMMPS ``pair_style granular`` coefficients.

The LAMMPS model is ``jkr E eta_n0 nu gamma damping viscoelastic tangential mindlin NULL 1.0
mu_s rolling sds k_roll gamma_roll mu_r``, the same for particle pairs and the walls. E, nu,
mu_s, mu_r and the surface energy gamma go across unchanged; the damping and rolling
coefficients are derived at one reference contact (two spheres of the median radius at the
JKR zero-load contact radius) because LAMMPS has neither the engine's restitution-based
damping with JKR nor its rolling model. :mod:`dem_lammps` lists what that leaves different.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from dem.materials import Interaction, eta_n0_like_tsuji, sds_like_epsd


def lammps_contact_coeffs(params: dict, radii: npt.ArrayLike) -> dict:
    """LAMMPS ``pair_style granular`` coefficients for the benchmark physics.

    ``params`` holds ``E`` [Pa], ``nu``, ``density`` [kg/m^3], ``w_jkr`` [J/m^2], ``c_res``,
    ``mu_s``, ``mu_r`` (the keys of :func:`dem_lammps.bed.bed_params`); ``radii`` [m] give the
    reference contact (two spheres of the median radius).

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
    at the JKR zero-load contact radius ``a_ref = (9 pi gamma R*^2 / E*)^(1/3)``
    (without cohesion, ``a_ref = sqrt(R* * 1e-3 R*)``, the Hertz contact radius at an
    overlap of 1e-3 R*).
    (Viscoelastic damping scales as ``a``, the Hertzian dashpot as ``sqrt(a)``:
    at larger contacts LAMMPS damps more, at smaller ones less.)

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

    Returns the LAMMPS coefficients (``E``, ``nu``, ``cohesion``, ``eta_n0``, ``damp_t``,
    ``mu_s``, ``k_roll``, ``gamma_roll``, ``mu_r``) and the reference contact they were derived
    at (``beta``, ``a_ref``, ``R_star_ref``, ``m_star_ref``, ``E_star``, ``k_n_ref``).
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
    m = 4.0 / 3.0 * math.pi * r_med**3 * rho
    m_star = 0.5 * m
    a_ref = (
        (9.0 * math.pi * gamma * R_star**2 / E_star) ** (1.0 / 3.0)
        if gamma > 0
        else (R_star * 1e-3 * R_star) ** 0.5
    )
    beta = Interaction(c_res=c).damping_factor / (2.0 * math.sqrt(5.0 / 6.0))
    eta_n0 = eta_n0_like_tsuji(c, E_star, m_star, a_ref)
    k_n = 2.0 * E_star * a_ref
    k_roll, gamma_roll = sds_like_epsd(mu_r, 0.3, E_star, a_ref, R_star, 0.7 * m * r_med**2)
    return {
        "E": E,
        "nu": nu,
        "cohesion": gamma,
        "eta_n0": eta_n0,
        "damp_t": 1.0,
        "mu_s": mu_s,
        "k_roll": k_roll,
        "gamma_roll": gamma_roll,
        "mu_r": mu_r,
        "beta": beta,
        "a_ref": a_ref,
        "R_star_ref": R_star,
        "m_star_ref": m_star,
        "E_star": E_star,
        "k_n_ref": k_n,
    }


def granular_model_args(coeffs: dict, cohesion_factor: float = 1.0) -> str:
    """The model part shared by ``pair_coeff * *`` and ``fix wall/gran granular``, with the
    JKR cohesion multiplied by ``cohesion_factor`` (0 for a settling stage without it)."""
    c = coeffs
    return (
        f"jkr {c['E']:.9g} {c['eta_n0']:.9g} {c['nu']:.9g} "
        f"{c['cohesion'] * cohesion_factor:.9g} "
        f"damping viscoelastic "
        f"tangential mindlin NULL {c['damp_t']:.9g} {c['mu_s']:.9g} "
        f"rolling sds {c['k_roll']:.9g} {c['gamma_roll']:.9g} {c['mu_r']:.9g}"
    )
