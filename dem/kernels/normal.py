"""The normal slot: the elastic normal force and the contact radius.

Contract
    ``kernel(delta, rstar, prm, hist, k, o) -> (a, fne, fc)``: at overlap ``delta`` [m]
    (negative only for a model that holds in tension) and effective radius ``rstar`` [m],
    with the pair's parameters ``prm`` and the contact's history row ``hist[k, o:]``, the
    contact radius ``a`` [m], the elastic normal force ``fne`` [N] (positive repulsive) and the
    pull-off force ``fc`` [N] (0 without adhesion), which the ``friction_load`` slot may use.

Hooks
    ``holds(delta, was_active, rstar, prm) -> bool``: whether the contact is active (default:
    touching, ``delta > 0``).

The JKR break point
    Both JKR rows share the force law and differ only in where a contact in tension breaks
    (their ``holds`` hook): ``jkr`` holds it down to delta_c = -3 a_c^2 / r*, where the
    stable branch ends (JKR under displacement control, the tension there is 5/9 F_c);
    ``jkr-fmin`` releases it at the force minimum, delta_f = -3^(1/3) a_c^2 / r* (tension
    F_c = 3 pi gamma r*, JKR under load control), as LAMMPS's ``jkr`` does. With
    a_c = (pi gamma r*^2 / (4 E*))^(1/3). The break point sets the energy an adhesive impact
    loses and so the sticking speed (``docs/lammps.md``).

Equation numbers are those of Girnth et al. 2024 (``docs/physics.md``, "Contact model").
"""

import math

from numba import njit

from .ids import P_ESTAR, P_GAMMA
from .registry import SubModel, declare_slot, register

#: Newton iterations allowed for the JKR contact radius (converges in ~5 from the start used)
_JKR_MAX_ITER = 60


@njit(cache=True, inline="always")
def touching(delta, was_active, rstar, prm):
    """Active while the bodies overlap."""
    return delta > 0.0


declare_slot("normal", "delta, rstar, prm, hist, k, o", holds=touching)


# --------------------------------------------------------------------------- Hertz (eq. 7)
@njit(cache=True, inline="always")
def hertz(delta, rstar, prm, hist, k, o):
    """Hertz: a = sqrt(r* delta) (eq. 6), F = 4/3 E* sqrt(r*) delta^(3/2) (eq. 7)."""
    a = math.sqrt(rstar * delta)
    return a, 4.0 / 3.0 * prm[P_ESTAR] * a * delta, 0.0


HERTZ = register(
    SubModel(
        "normal",
        "hertz",
        hertz,
        history=0,
        params=("P_ESTAR",),
        test="tests/test_dem_contacts.py::test_elastic_pair_duration_peak_overlap_momentum",
        doc="Hertz, F = 4/3 E* sqrt(r*) delta^(3/2) (eq. 7)",
    )
)


# --------------------------------------------------------------------------- JKR (eq. 18)
@njit(cache=True, inline="always")
def _jkr_upper_start(c, q):
    """A start of Newton's method to the right of the largest root of x**4 - c x - q."""
    if q > 0.0:
        # x**4 = c x + q <= 2 max(c x, q) bounds the root from above
        return max((2.0 * c) ** (1.0 / 3.0), (2.0 * q) ** 0.25)
    # in tension x**4 < c x, so x < c**(1/3)
    return c ** (1.0 / 3.0)


@njit(cache=True, inline="always")
def jkr_sqrt_radius(delta, rstar, estar, gamma, x0):
    """sqrt(a) of the stable (largest) JKR contact radius a [m] at overlap ``delta`` [m].

    Solves ``delta = a**2/r* - 2 sqrt(pi gamma a / E*)`` (eq. 18 of the paper, with gamma the
    surface energy) as the quartic ``f(x) = x**4 - c x - r* delta = 0`` in ``x = sqrt(a)``,
    ``c = 2 r* sqrt(pi gamma / E*)``, by Newton's method. f is convex, so Newton started to the
    right of the largest root converges to it monotonically. ``x0 > 0`` is a warm start (the
    contact's root of the previous step): where f is increasing there (f'(x0) > 0) the first
    step lands to the right of the root (convexity) and the rest converges monotonically; a
    warm start where f' <= 0, or an iteration that fails to decrease after the first step,
    falls back to the safe upper-bound start. ``x0 <= 0``: no warm start. Valid for
    ``delta >= delta_c``.
    """
    c = 2.0 * rstar * math.sqrt(math.pi * gamma / estar)
    q = rstar * delta
    x = x0
    if x0 > 0.0 and 4.0 * x0 * x0 * x0 > c:
        for it in range(_JKR_MAX_ITER):
            x3 = x * x * x
            dx = (x3 * x - c * x - q) / (4.0 * x3 - c)
            if abs(dx) <= 1e-12 * x:
                x -= dx
                return x
            if it > 0 and dx < 0.0:
                break  # not monotone: fall back
            x -= dx
            if not 4.0 * x * x * x > c:
                break
    x = _jkr_upper_start(c, q)
    for _ in range(_JKR_MAX_ITER):
        x3 = x * x * x
        dx = (x3 * x - c * x - q) / (4.0 * x3 - c)
        x -= dx
        if dx <= 1e-12 * x:
            break
    return x


@njit(cache=True, inline="always")
def jkr_contact_radius(delta, rstar, estar, gamma):
    """Stable (largest) contact radius a [m] of a JKR contact at overlap ``delta`` [m], from
    the safe upper-bound start (no warm start); see :func:`jkr_sqrt_radius`."""
    x = jkr_sqrt_radius(delta, rstar, estar, gamma, 0.0)
    return x * x


@njit(cache=True, inline="always")
def jkr_critical_overlap(rstar, estar, gamma):
    """Overlap delta_c = -3 a_c**2 / r* [m] (negative) at which a JKR contact breaks."""
    ac = (math.pi * gamma * rstar * rstar / (4.0 * estar)) ** (1.0 / 3.0)
    return -3.0 * ac * ac / rstar


@njit(cache=True, inline="always")
def jkr(delta, rstar, prm, hist, k, o):
    """JKR (eq. 18): F = 4E* a^3/(3r*) - 4 sqrt(pi gamma E* a^3), a solved from delta and
    warm-started from the contact's last root (history column o: sqrt(a), 0 = none); the
    pull-off force is F_c = 3 pi gamma r*."""
    estar = prm[P_ESTAR]
    gamma = prm[P_GAMMA]
    xa = jkr_sqrt_radius(delta, rstar, estar, gamma, hist[k, o])
    hist[k, o] = xa
    a = xa * xa
    fne = 4.0 * estar * a * a * a / (3.0 * rstar) - 4.0 * math.sqrt(
        math.pi * gamma * estar * a * a * a
    )
    return a, fne, 3.0 * math.pi * gamma * rstar


@njit(cache=True, inline="always")
def jkr_holds(delta, was_active, rstar, prm):
    """Forms on touch (delta >= 0); once formed, holds in tension down to delta_c."""
    if delta >= 0.0:
        return True
    if was_active:
        return delta > jkr_critical_overlap(rstar, prm[P_ESTAR], prm[P_GAMMA])
    return False


@njit(cache=True, inline="always")
def jkr_force_minimum_overlap(rstar, estar, gamma):
    """Overlap delta_f = -3^(1/3) a_c**2 / r* [m] (negative) of the JKR force minimum, where
    the tension is the pull-off force F_c = 3 pi gamma r* (at a = 9^(1/3) a_c)."""
    ac = (math.pi * gamma * rstar * rstar / (4.0 * estar)) ** (1.0 / 3.0)
    return -(3.0 ** (1.0 / 3.0)) * ac * ac / rstar


@njit(cache=True, inline="always")
def jkr_fmin_holds(delta, was_active, rstar, prm):
    """Forms on touch (delta >= 0); once formed, holds in tension down to the force minimum
    delta_f (LAMMPS's break point)."""
    if delta >= 0.0:
        return True
    if was_active:
        return delta > jkr_force_minimum_overlap(rstar, prm[P_ESTAR], prm[P_GAMMA])
    return False


def jkr_reach(r_max, pairs):
    """|delta_c| [m] at the largest r* and surface energy and the smallest E* of ``pairs``
    (rows of the pair table): the widest gap at which a JKR contact still holds."""
    return -jkr_critical_overlap(
        r_max, float(pairs[:, P_ESTAR].min()), float(pairs[:, P_GAMMA].max())
    )


JKR = register(
    SubModel(
        "normal",
        "jkr",
        jkr,
        history=1,
        params=("P_ESTAR", "P_GAMMA"),
        hooks=dict(holds=jkr_holds),
        inactive=lambda i: i.w_jkr == 0.0,
        fallback="hertz",
        adhesive=True,
        reach=jkr_reach,
        energy_guard=False,
        test="tests/test_dem_contacts.py::test_jkr_pull_off_under_load_control",
        doc="JKR (eq. 18), hysteresis down to delta_c, pull-off 3 pi gamma r*",
    )
)


def jkr_fmin_reach(r_max, pairs):
    """|delta_f| [m] at the largest r* and surface energy and the smallest E* of ``pairs``."""
    return -jkr_force_minimum_overlap(
        r_max, float(pairs[:, P_ESTAR].min()), float(pairs[:, P_GAMMA].max())
    )


JKR_FMIN = register(
    SubModel(
        "normal",
        "jkr-fmin",
        jkr,
        history=1,
        params=("P_ESTAR", "P_GAMMA"),
        hooks=dict(holds=jkr_fmin_holds),
        inactive=lambda i: i.w_jkr == 0.0,
        fallback="hertz",
        adhesive=True,
        reach=jkr_fmin_reach,
        energy_guard=False,
        test="tests/test_dem_contacts.py::test_jkr_sticking_speed_matches_the_energy_balance"
        "[jkr-fmin]",
        doc="JKR (eq. 18) breaking at the force minimum delta_f (pull-off F_c), as LAMMPS",
    )
)
