"""The rolling slot: the rolling-resistance torque.

Contract
    ``kernel(nx, ny, nz, wx, wy, wz, hist, k, o, prm, a, rstar, irot, load, dt)
    -> (mx, my, mz, fmu)``: given the unit normal n, the relative angular velocity
    w = omega_i - omega_j [rad/s], the contact's history ``hist[k, o:]``, the pair's
    parameters, the contact radius a [m], the effective radius [m], the contact's rotational
    inertia ``irot`` [kg m^2] (from the ``inertia`` hook), the friction slot's load L [N] and
    the time step [s]: a torque (mx, my, mz) [N m] on i (the opposite acts on j), and ``fmu``
    [N], a torque per unit lever arm that the step sums per particle (arm R_i, the distance
    from the centre to the contact point) and hands to the row's ``spin_cap`` hook; 0 for
    rows without that hook.

Hooks
    ``inertia(I, m, r) -> I_b``: a body's rotational inertia as the model sees it (default
    its own, I); the step forms ``irot`` as the harmonic combination of the two bodies' (a
    wall: the particle's).
    ``spin_cap(w, p, wx0, wy0, wz0, g, mroll)``: applied by the integrator to particle p
    after its spin update, with its spin before the update (wx0, wy0, wz0), g = dt / I and
    mroll the sum of fmu R_i over its contacts. A row that defines it makes the step keep
    per-pair arrays of fmu R_i and fmu R_j; the default does nothing.
"""

import math

from numba import njit

from .ids import P_ESTAR, P_GAMMA_ROLL, P_K_ROLL, P_MUR, P_ROLL_DAMP
from .registry import SubModel, declare_slot, register
from .springs import advance_in_plane, capped_spring_dashpot, slider


@njit(cache=True, inline="always")
def own_inertia(inertia, m, r):
    return inertia


@njit(cache=True, inline="always")
def no_cap(w, p, wx0, wy0, wz0, g, mroll):
    return None


declare_slot(
    "rolling",
    "nx, ny, nz, wx, wy, wz, hist, k, o, prm, a, rstar, irot, load, dt",
    inertia=own_inertia,
    spin_cap=no_cap,
)


def _no_rolling_friction(i):
    return i.mu_r == 0.0


@njit(cache=True, inline="always")
def no_rolling(nx, ny, nz, wx, wy, wz, hist, k, o, prm, a, rstar, irot, load, dt):
    return 0.0, 0.0, 0.0, 0.0


NONE = register(
    SubModel(
        "rolling",
        "none",
        no_rolling,
        test="tests/test_dem_contacts.py::test_sliding_sphere_ends_rolling_at_five_sevenths",
        doc="no rolling resistance",
    )
)


# --------------------------------------------------------------------------- CDT (eq. 20)
@njit(cache=True, inline="always")
def cdt(nx, ny, nz, wx, wy, wz, hist, k, o, prm, a, rstar, irot, load, dt):
    """eq. 20: mu_r L R_i against omega_i, summed and capped per particle (``cdt_cap``)."""
    return 0.0, 0.0, 0.0, prm[P_MUR] * load


@njit(cache=True, inline="always")
def cdt_cap(w, p, wx0, wy0, wz0, g, mroll):
    """The summed CDT torque against the spin it was computed for, never reversing it: the
    change of spin along the old spin direction is capped at the spin itself."""
    if mroll > 0.0:
        w0 = math.sqrt(wx0 * wx0 + wy0 * wy0 + wz0 * wz0)
        if w0 > 0.0:
            ux = wx0 / w0
            uy = wy0 / w0
            uz = wz0 / w0
            along = w[p, 0] * ux + w[p, 1] * uy + w[p, 2] * uz
            dw = min(g * mroll, max(along, 0.0))
            w[p, 0] -= dw * ux
            w[p, 1] -= dw * uy
            w[p, 2] -= dw * uz


CDT = register(
    SubModel(
        "rolling",
        "cdt",
        cdt,
        params=("P_MUR",),
        hooks=dict(spin_cap=cdt_cap),
        inactive=_no_rolling_friction,
        test="tests/test_dem_contacts.py::test_rolling_resistance_decelerates_at_five_sevenths_"
        "mu_r_g[cdt]",
        doc="constant directional torque mu_r L R_i against omega_i (eq. 20, model 1)",
    )
)


# --------------------------------------------------------------------------- relative (eq. 21)
@njit(cache=True, inline="always")
def relative(nx, ny, nz, wx, wy, wz, hist, k, o, prm, a, rstar, irot, load, dt):
    """eq. 21: mu_r L r* against the relative angular velocity, never reversing it."""
    mx = 0.0
    my = 0.0
    mz = 0.0
    w = math.sqrt(wx * wx + wy * wy + wz * wz)
    if w > 0.0:
        mag = min(prm[P_MUR] * load * rstar, irot * w / dt)
        mx = -mag * wx / w
        my = -mag * wy / w
        mz = -mag * wz / w
    return mx, my, mz, 0.0


RELATIVE = register(
    SubModel(
        "rolling",
        "relative",
        relative,
        params=("P_MUR",),
        inactive=_no_rolling_friction,
        test="tests/test_dem_contacts.py::test_rolling_resistance_decelerates_at_five_sevenths_"
        "mu_r_g[relative]",
        doc="mu_r L r* against omega_i - omega_j (eq. 21, model 2)",
    )
)


# --------------------------------------------------------------------------- EPSD
@njit(cache=True, inline="always")
def contact_point_inertia(inertia, m, r):
    """The body's inertia about its contact point, I + m r^2 (Ai et al. 2011)."""
    return inertia + m * r * r


@njit(cache=True, inline="always")
def epsd(nx, ny, nz, wx, wy, wz, hist, k, o, prm, a, rstar, irot, load, dt):
    """Ai et al. 2011 type C: spring k_r = 2.25 S_n mu_r^2 r*^2 on the rolling angle
    (history o:o+3), slider at mu_r r* L, viscous damping 2 eta_r sqrt(I_r k_r) switched off
    while sliding."""
    dn = wx * nx + wy * ny + wz * nz
    rwx, rwy, rwz, hx, hy, hz = advance_in_plane(hist, k, o, nx, ny, nz, wx, wy, wz, dn, dt)
    mur = prm[P_MUR]
    kr = 2.25 * (2.0 * prm[P_ESTAR] * a) * mur * mur * rstar * rstar
    mx = -kr * hx
    my = -kr * hy
    mz = -kr * hz
    mx, my, mz, slides = slider(mx, my, mz, mur * rstar * load)
    if slides:
        if kr > 0.0:
            hx = -mx / kr
            hy = -my / kr
            hz = -mz / kr
    else:
        cr = 2.0 * prm[P_ROLL_DAMP] * math.sqrt(irot * kr)
        mx -= cr * rwx
        my -= cr * rwy
        mz -= cr * rwz
    hist[k, o] = hx
    hist[k, o + 1] = hy
    hist[k, o + 2] = hz
    return mx, my, mz, 0.0


EPSD = register(
    SubModel(
        "rolling",
        "epsd",
        epsd,
        history=3,
        params=("P_ESTAR", "P_MUR", "P_ROLL_DAMP"),
        hooks=dict(inertia=contact_point_inertia),
        inactive=_no_rolling_friction,
        test="tests/test_dem_contacts.py::test_rolling_resistance_decelerates_at_five_sevenths_"
        "mu_r_g[epsd]",
        doc="elastic-plastic spring-dashpot (Ai et al. 2011, type C)",
    )
)


# --------------------------------------------------------------------------- SDS
@njit(cache=True, inline="always")
def sds(nx, ny, nz, wx, wy, wz, hist, k, o, prm, a, rstar, irot, load, dt):
    """LAMMPS's ``rolling sds``: a spring k_roll r*^2 and a dashpot gamma_roll r*^2, both
    the same at any contact radius, on the rolling angle (history o:o+3), spring and dashpot
    together capped at mu_r r* L; on slip the angle is reset so that spring plus dashpot
    equals the cap (the damping stays on while sliding, where EPSD switches it off)."""
    dn = wx * nx + wy * ny + wz * nz
    rwx, rwy, rwz, hx, hy, hz = advance_in_plane(hist, k, o, nx, ny, nz, wx, wy, wz, dn, dt)
    r2 = rstar * rstar
    mx, my, mz, hx, hy, hz = capped_spring_dashpot(
        rwx, rwy, rwz, hx, hy, hz, prm[P_K_ROLL] * r2, prm[P_GAMMA_ROLL] * r2,
        prm[P_MUR] * rstar * load,
    )  # fmt: skip
    hist[k, o] = hx
    hist[k, o + 1] = hy
    hist[k, o + 2] = hz
    return mx, my, mz, 0.0


def _sds_needs_a_spring(i):
    """The sds model's spring must be set wherever it acts (a scene derives it from the
    reference contact, ``--rolling sds``)."""
    if i.mu_r > 0.0 and i.k_roll <= 0.0:
        return (
            f"rolling sds with mu_r = {i.mu_r:g} needs k_roll > 0 [N/m] (and gamma_roll >= 0 "
            "[kg/s]): set Interaction(k_roll=..., gamma_roll=...), e.g. from "
            "dem.materials.sds_like_epsd, or run a scene, which derives them"
        )
    return None


SDS = register(
    SubModel(
        "rolling",
        "sds",
        sds,
        history=3,
        params=("P_MUR", "P_K_ROLL", "P_GAMMA_ROLL"),
        inactive=_no_rolling_friction,
        requires=_sds_needs_a_spring,
        test="tests/test_dem_contacts.py::test_rolling_resistance_decelerates_at_five_sevenths_"
        "mu_r_g[sds]",
        doc="LAMMPS's spring-dashpot-slider: constant spring k_roll r*^2 and dashpot "
        "gamma_roll r*^2, capped at mu_r r* L (for comparisons with LAMMPS)",
    )
)
