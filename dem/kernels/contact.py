"""The contact law: the sub-models of the slots composed into the forces of one contact.

The sub-models live in one module per slot (:mod:`.normal`, :mod:`.damping`,
:mod:`.tangential`, :mod:`.friction`, :mod:`.rolling`) and are registered there
(:mod:`.registry`); this module only calls each slot's dispatcher in order. The first
argument of every function here is the specialisation code: a numba literal in the
specialised step, so that the dispatchers compile in only the chosen sub-models.
"""

from numba import njit
from numba.np.unsafe.ndarray import to_fixed_tuple

from . import damping, friction, normal, rolling, tangential, twisting  # noqa: F401 (rows)
from .ids import NPARAM
from .normal import jkr_contact_radius, jkr_critical_overlap, jkr_sqrt_radius
from .registry import dispatcher, has_hook, history_offset

normal_force = dispatcher("normal")
normal_holds = dispatcher("normal", "holds")
damping_force = dispatcher("damping")
friction_load = dispatcher("friction_load")
tangential_force = dispatcher("tangential")
rolling_torque = dispatcher("rolling")
#: a body's rotational inertia as the rolling model sees it: (code, I, m, r) -> I_b
rolling_inertia = dispatcher("rolling", "inertia")
#: the rolling model's per-particle cap: (code, w, p, wx0, wy0, wz0, dt/I, sum fmu R_i)
spin_cap = dispatcher("rolling", "spin_cap")
#: (code) -> whether the rolling model has a per-particle cap (and needs its arrays)
capped = has_hook("rolling", "spin_cap")
normal_offset = history_offset("normal")
tangential_offset = history_offset("tangential")
rolling_offset = history_offset("rolling")
twisting_torque = dispatcher("twisting")
twisting_offset = history_offset("twisting")


@njit(cache=True, inline="always")
def contact_law(
    code, nx, ny, nz, delta, rstar, mstar, irot, vx, vy, vz, wx, wy, wz, hist, k, prm, dt
):
    """Forces of one contact, body i against body j (or a wall).

    Parameters
    ----------
    code : the specialisation code (:func:`dem.kernels.ids.encode`).
    nx, ny, nz : unit normal pointing from j (or the wall) to i.
    delta : overlap [m]; negative values are meaningful only for a contact that holds in
        tension (JKR).
    rstar, mstar : effective radius [m] and mass [kg] (eq. 5, 12).
    irot : effective rotational inertia [kg m^2] for rolling damping and caps.
    vx, vy, vz : relative velocity of i's contact point against j's [m/s].
    wx, wy, wz : relative angular velocity omega_i - omega_j [rad/s].
    hist, k : per-contact history array and this contact's row; each slot's columns start
        at its :func:`~dem.kernels.registry.history_offset`.
    prm : the pair's parameters (a row of the table or :func:`pair_params`; see
        :mod:`dem.kernels.ids`, ``P_*``).
    dt : time step [s].

    Returns
    -------
    (fx, fy, fz, cx, cy, cz, mx, my, mz, fmu)
        Total force on i [N]; ``c = n x F_t`` [N] from which the tangential torques follow
        (``T_i = -R_i c``, ``T_j = -R_j c``); the rolling and twisting torques on i [N m]
        (the opposite acts on j); and the rolling model's torque per unit arm for its
        per-particle cap [N].
    """
    a, fne, fc = normal_force(code, delta, rstar, prm, hist, k, normal_offset(code))
    vn = vx * nx + vy * ny + vz * nz
    fn, eta_t = damping_force(code, fne, vn, prm, a, mstar)
    load = friction_load(code, fne, fc, delta, rstar, prm)
    fx, fy, fz, cx, cy, cz = tangential_force(
        code,
        fn * nx,
        fn * ny,
        fn * nz,
        nx,
        ny,
        nz,
        vx,
        vy,
        vz,
        vn,
        hist,
        k,
        tangential_offset(code),
        prm,
        a,
        mstar,
        eta_t,
        load,
        dt,
    )
    mx, my, mz, fmu = rolling_torque(
        code, nx, ny, nz, wx, wy, wz, hist, k, rolling_offset(code), prm, a, rstar, irot, load, dt
    )
    tx, ty, tz = twisting_torque(
        code, nx, ny, nz, wx, wy, wz, hist, k, twisting_offset(code), prm, a, eta_t, load, dt
    )
    mx += tx
    my += ty
    mz += tz
    return fx, fy, fz, cx, cy, cz, mx, my, mz, fmu


@njit(cache=True, inline="always")
def pair_params(params, a, b):
    """The parameters of material pair (a, b) as a tuple of its ``NPARAM`` scalars, indexed
    like a row of ``params`` by the ``P_*`` ids (a new column needs no change here)."""
    return to_fixed_tuple(params[a, b], NPARAM)


@njit(cache=True, inline="always")
def in_contact(code, delta, was_active, rstar, prm):
    """Whether a contact is active (the normal model's ``holds`` hook)."""
    return normal_holds(code, delta, was_active, rstar, prm)


@njit(cache=True, inline="always")
def clear_history(hist, k):
    """Zero a contact's history row when the contact has ended."""
    for c in range(hist.shape[1]):
        hist[k, c] = 0.0


__all__ = [
    "jkr_contact_radius",
    "jkr_sqrt_radius",
    "pair_params",
    "jkr_critical_overlap",
    "contact_law",
    "in_contact",
    "clear_history",
    "capped",
    "spin_cap",
    "rolling_inertia",
]
