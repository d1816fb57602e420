"""The twisting slot: the torque against the relative spin about the contact normal.

EPSD acts on the relative rotation *in* the contact plane only (it takes the normal part
out; CDT opposes a particle's whole spin and the relative model the whole relative spin,
the twist included). Under EPSD nothing resists a spin about the normal, so a particle
spinning on its only contact, or a cluster pivoting on one contact, keeps its speed for
ever: in a heap under JKR these keep the fastest particle above any settling
speed (``docs/lammps.md``, "The twist that never settles"). A contact of radius a has a
torsional stiffness and a torsional friction limit; this slot supplies them.

Contract
    ``kernel(nx, ny, nz, wx, wy, wz, hist, k, o, prm, a, eta_t, load, dt) -> (mx, my, mz)``:
    given the unit normal n (from j to i), the relative angular velocity w = omega_i -
    omega_j [rad/s], the contact's history ``hist[k, o:]``, the pair's parameters, the
    contact radius a [m], the damping slot's tangential coefficient eta_t [kg/s], the
    friction slot's load L [N] and the time step [s]: the twisting torque (mx, my, mz)
    [N m] on i, along n (the opposite acts on j).
"""

from numba import njit

from .ids import P_GSTAR, P_MUS
from .registry import SubModel, declare_slot, register

declare_slot("twisting", "nx, ny, nz, wx, wy, wz, hist, k, o, prm, a, eta_t, load, dt")


@njit(cache=True, inline="always")
def no_twisting(nx, ny, nz, wx, wy, wz, hist, k, o, prm, a, eta_t, load, dt):
    return 0.0, 0.0, 0.0


NONE = register(
    SubModel(
        "twisting",
        "none",
        no_twisting,
        test="tests/test_twisting.py::test_without_twisting_a_spin_about_the_normal_persists",
        doc="no twisting resistance (CDT and relative rolling oppose the twist themselves)",
    )
)


@njit(cache=True, inline="always")
def _spring_slider(nx, ny, nz, wx, wy, wz, hist, k, o, ktw, ctw, cap, dt, oppose_rate):
    """The twist spring ktw [N m/rad] and dashpot ctw [N m s] on the angle in history column
    o, capped at the slider cap [N m]. On slip the torque is the cap against the spring
    (``oppose_rate`` False, Marshall) or against the twist rate (True, LAMMPS), and the
    angle is reset so that spring plus damping equals it. Returns the torque on i."""
    wn = wx * nx + wy * ny + wz * nz
    psi = hist[k, o] + wn * dt
    m = -ktw * psi - ctw * wn
    if abs(m) > cap:
        if oppose_rate:
            sign = 1.0 if wn > 0.0 else (-1.0 if wn < 0.0 else 0.0)
            psi = (cap * sign - ctw * wn) / ktw if ktw > 0.0 else 0.0
            m = -cap * sign
        else:
            m = cap if m > 0.0 else -cap
            psi = -(m + ctw * wn) / ktw if ktw > 0.0 else 0.0
    hist[k, o] = psi
    return m * nx, m * ny, m * nz


@njit(cache=True, inline="always")
def marshall(nx, ny, nz, wx, wy, wz, hist, k, o, prm, a, eta_t, load, dt):
    """Marshall 2009 (eq. 30, 32, 34, 44): a spring k_tw = S_t a^2 / 2 (S_t = 8 G* a, the
    Mindlin stiffness) on the twist angle (history column o), damping eta_t a^2 / 2 and a
    slider at (2/3) mu_s a L, the torque of a uniform Coulomb traction over the contact
    disc; on slip the angle is reset so that spring plus damping equals the limit."""
    a2 = a * a
    ktw = 4.0 * prm[P_GSTAR] * a * a2
    cap = 2.0 / 3.0 * prm[P_MUS] * a * load
    return _spring_slider(nx, ny, nz, wx, wy, wz, hist, k, o, ktw, 0.5 * eta_t * a2, cap, dt, False)


@njit(cache=True, inline="always")
def marshall_lammps(nx, ny, nz, wx, wy, wz, hist, k, o, prm, a, eta_t, load, dt):
    """Marshall twisting as LAMMPS 22 Jul 2025 builds it (``twisting marshall``): the same
    damping and slider, but the spring 0.5 k_t a^2 from the Mindlin coefficient k_t = 8 G*
    before its factor a, so 4 G* a^2 [N] read as N m/rad in SI units: 1/a times Marshall's
    (about 5e5 times at a 2 um contact). The twist is then rigid-plastic in effect: the
    torque reaches the slider within a step or two and a stuck twist barely turns. For
    comparisons with LAMMPS only (``docs/lammps.md``, "The twist"). On slip the torque
    opposes the twist rate, as LAMMPS's does, where :func:`marshall`'s keeps the spring's
    sign."""
    a2 = a * a
    ktw = 4.0 * prm[P_GSTAR] * a2
    cap = 2.0 / 3.0 * prm[P_MUS] * a * load
    return _spring_slider(nx, ny, nz, wx, wy, wz, hist, k, o, ktw, 0.5 * eta_t * a2, cap, dt, True)


def _frictionless(i):
    return i.mu_s == 0.0


MARSHALL = register(
    SubModel(
        "twisting",
        "marshall",
        marshall,
        history=1,
        params=("P_GSTAR", "P_MUS"),
        inactive=_frictionless,
        test="tests/test_twisting.py::test_marshall_stops_a_spinning_sphere_at_its_friction_limit",
        doc="Marshall 2009 torsion: spring S_t a^2/2, slider (2/3) mu_s a L (LAMMPS "
        "twisting marshall)",
    )
)


MARSHALL_LAMMPS = register(
    SubModel(
        "twisting",
        "marshall-lammps",
        marshall_lammps,
        history=1,
        params=("P_GSTAR", "P_MUS"),
        inactive=_frictionless,
        test="tests/test_twisting.py::test_marshall_lammps_holds_a_stuck_twist_rigidly",
        doc="Marshall torsion with LAMMPS 22 Jul 2025's spring 4 G* a^2 (a factor a short: "
        "rigid-plastic in effect), for comparisons with LAMMPS",
    )
)
