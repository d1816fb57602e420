"""The tangential slot: the friction force in the contact plane.

Contract
    ``kernel(fx, fy, fz, nx, ny, nz, vx, vy, vz, vn, hist, k, o, prm, a, mstar, eta_t, load,
    dt) -> (fx, fy, fz, cx, cy, cz)``: adds the tangential force to the force (fx, fy, fz)
    [N] on body i, given the unit normal n (from j to i), the relative velocity v of i's
    contact point against j's and its normal part vn [m/s], the contact's history
    ``hist[k, o:]``, the pair's parameters, the contact radius a [m], the effective mass
    [kg], the damping slot's coefficient eta_t [kg/s], the friction slot's load L [N] and the
    time step [s]; returns the new force and ``c = n x F_t`` [N], from which the step forms
    the torques ``-R_i c`` on i and ``-R_j c`` on j.
"""

from numba import njit

from .ids import P_GSTAR, P_MUS
from .registry import SubModel, declare_slot, register
from .springs import advance_in_plane, capped_spring_dashpot

declare_slot(
    "tangential",
    "fx, fy, fz, nx, ny, nz, vx, vy, vz, vn, hist, k, o, prm, a, mstar, eta_t, load, dt",
)


@njit(cache=True, inline="always")
def no_tangential(
    fx, fy, fz, nx, ny, nz, vx, vy, vz, vn, hist, k, o, prm, a, mstar, eta_t, load, dt
):
    return fx, fy, fz, 0.0, 0.0, 0.0


NONE = register(
    SubModel(
        "tangential",
        "none",
        no_tangential,
        inactive=None,
        test="tests/test_dem_contacts.py::test_elastic_pair_duration_peak_overlap_momentum",
        doc="frictionless",
    )
)


@njit(cache=True, inline="always")
def mindlin(fx, fy, fz, nx, ny, nz, vx, vy, vz, vn, hist, k, o, prm, a, mstar, eta_t, load, dt):
    """Mindlin no-slip spring S_t = 8 G* a (eq. 13-15) on the tangential displacement
    (history o:o+3, rotated into the tangent plane each step), damping -eta_t v_t (eq. 17)
    and the Coulomb cap mu_s L (eq. 16): on slip the spring is reset so that spring plus
    damping equals the cap."""
    tvx, tvy, tvz, sx, sy, sz = advance_in_plane(hist, k, o, nx, ny, nz, vx, vy, vz, vn, dt)
    st = 8.0 * prm[P_GSTAR] * a
    ftx, fty, ftz, sx, sy, sz = capped_spring_dashpot(
        tvx, tvy, tvz, sx, sy, sz, st, eta_t, prm[P_MUS] * load
    )
    hist[k, o] = sx
    hist[k, o + 1] = sy
    hist[k, o + 2] = sz
    return (
        fx + ftx,
        fy + fty,
        fz + ftz,
        ny * ftz - nz * fty,
        nz * ftx - nx * ftz,
        nx * fty - ny * ftx,
    )


MINDLIN = register(
    SubModel(
        "tangential",
        "mindlin",
        mindlin,
        history=3,
        params=("P_GSTAR", "P_MUS"),
        inactive=lambda i: i.mu_s == 0.0,
        test="tests/test_dem_contacts.py::test_oblique_impact_sliding_regime_matches_impulse_"
        "solution",
        doc="Mindlin spring S_t = 8G*a with history, Coulomb cap mu_s L (eq. 13-17)",
    )
)
