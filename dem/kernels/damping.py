"""The damping slot: the viscous normal force, and the tangential damping coefficient.

Contract
    ``kernel(fne, vn, prm, a, mstar) -> (fn, eta_t)``: from the elastic normal force ``fne``
    [N], the normal relative velocity ``vn`` [m/s] (positive separating), the pair's
    parameters, the contact radius ``a`` [m] and the effective mass ``mstar`` [kg], the normal
    force with damping ``fn`` [N] and the coefficient ``eta_t`` [kg/s] of the tangential
    damping force -eta_t v_t, for the Mindlin tangent stiffness S_t = 8 G* a.
"""

import math

from numba import njit

from .ids import P_DAMP, P_ESTAR, P_ETA_N0, P_GSTAR
from .registry import SubModel, declare_slot, register

declare_slot("damping", "fne, vn, prm, a, mstar")


@njit(cache=True, inline="always")
def no_damping(fne, vn, prm, a, mstar):
    return fne, 0.0


NONE = register(
    SubModel(
        "damping",
        "none",
        no_damping,
        test="tests/test_dem_contacts.py::test_elastic_wall_impact_duration_peak_overlap",
        doc="no damping",
    )
)


@njit(cache=True, inline="always")
def tsuji(fne, vn, prm, a, mstar):
    """Tsuji/EDEM form (eq. 10, 17): -2 sqrt(5/6) beta sqrt(S m*) with the tangent
    stiffnesses S_n = 2 E* a and S_t = 8 G* a."""
    fn = fne - prm[P_DAMP] * math.sqrt(2.0 * prm[P_ESTAR] * a * mstar) * vn
    return fn, prm[P_DAMP] * math.sqrt(8.0 * prm[P_GSTAR] * a * mstar)


TSUJI = register(
    SubModel(
        "damping",
        "tsuji",
        tsuji,
        params=("P_DAMP", "P_ESTAR", "P_GSTAR"),
        inactive=lambda i: i.c_res == 1.0,
        test="tests/test_dem_contacts.py::test_restitution_matches_input",
        doc="Tsuji (eq. 10, 17), S_n = 2E*a, S_t = 8G*a; restitution c_res",
    )
)


@njit(cache=True, inline="always")
def viscoelastic(fne, vn, prm, a, mstar):
    """LAMMPS ``damping viscoelastic``: -eta_n v_n with eta_n = eta_n0 a m*; the tangential
    coefficient is eta_n too (LAMMPS's tangential damping prefactor x_gamma,t = 1)."""
    eta = prm[P_ETA_N0] * a * mstar
    return fne - eta * vn, eta


VISCOELASTIC = register(
    SubModel(
        "damping",
        "viscoelastic",
        viscoelastic,
        params=("P_ETA_N0",),
        inactive=lambda i: i.eta_n0 == 0.0,
        test="tests/test_submodels.py::test_viscoelastic_restitution_matches_the_ode",
        doc="LAMMPS viscoelastic, eta_n = eta_n0 a m* (Interaction.eta_n0)",
    )
)
