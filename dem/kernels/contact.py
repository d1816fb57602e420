"""Contact sub-models: normal (Hertz), cohesion (JKR), damping (Tsuji), tangential (Mindlin),
rolling (CDT, relative, EPSD), and the contact law that composes them.

Equation numbers are those of Girnth et al. 2024 (``shared/SPEC.md`` section 2 states the
corrections used here). SI units throughout. All functions are ``@njit`` and inlined into the
pair and wall loops; the ``*_model`` arguments are integer ids from :mod:`dem.kernels.ids` that
arrive as compile-time literals, so the branches of unused sub-models are compiled out.
"""

import math

from numba import njit

from .ids import (CDT, EPSD, JKR_OVERLAP, JKR_THORNTON, MINDLIN, NONE, P_DAMP, P_ESTAR,
                  P_GAMMA, P_GSTAR, P_MUR, P_MUS, P_ROLL_DAMP, RELATIVE, TSUJI)

#: Newton iterations allowed for the JKR contact radius (converges in ~5 from the start used)
_JKR_MAX_ITER = 60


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
def _rotate_into_plane(h, k, nx, ny, nz):
    """Project the history vector h[k, 0:3] onto the plane normal to n, keeping its length."""
    hx = h[k, 0]
    hy = h[k, 1]
    hz = h[k, 2]
    old2 = hx * hx + hy * hy + hz * hz
    if old2 == 0.0:
        return 0.0, 0.0, 0.0
    dn = hx * nx + hy * ny + hz * nz
    hx -= dn * nx
    hy -= dn * ny
    hz -= dn * nz
    new2 = hx * hx + hy * hy + hz * hz
    if new2 == 0.0:
        return 0.0, 0.0, 0.0
    s = math.sqrt(old2 / new2)
    return hx * s, hy * s, hz * s


@njit(cache=True, inline="always")
def contact_law(nx, ny, nz, delta, rstar, mstar, irot, vx, vy, vz, wx, wy, wz,
                hist, k, prm, dt, normal_model, damping_model, tangential_model,
                cohesion_model, rolling_model):
    """Forces of one contact, body i against body j (or a wall).

    Parameters
    ----------
    nx, ny, nz : unit normal pointing from j (or the wall) to i.
    delta : overlap [m]; negative values are meaningful only for a JKR contact in tension.
    rstar, mstar : effective radius [m] and mass [kg] (eq. 5, 12).
    irot : effective rotational inertia [kg m^2] for rolling damping and caps.
    vx, vy, vz : relative velocity of i's contact point against j's [m/s].
    wx, wy, wz : relative angular velocity omega_i - omega_j [rad/s].
    hist, k : per-contact history array and this contact's row; columns 0:3 the tangential
        spring [m] (Mindlin), then 1 for the JKR warm start (sqrt of the last contact
        radius, 0 = none), then 3 for the EPSD rolling angle [rad], each when present.
    prm : the pair's parameters (a row of the table or :func:`pair_params`; see
        :mod:`dem.kernels.ids`, ``P_*``).
    dt : time step [s].

    Returns
    -------
    (fx, fy, fz, cx, cy, cz, mx, my, mz, fn_mu_r)
        Total force on i [N]; ``c = n x F_t`` [N] from which the tangential torques follow
        (``T_i = -R_i c``, ``T_j = -R_j c``); a rolling torque on i [N m] (the opposite acts
        on j); and ``mu_r |F_n|`` [N] for the CDT model (torque magnitude per unit arm).
    """
    estar = prm[P_ESTAR]
    # history columns: Mindlin 0:3, then the JKR warm start (1), then EPSD (3); a history
    # without the JKR column (a checkpoint of an older layout) runs without warm starts
    oj = 3 if tangential_model == MINDLIN else 0
    warm = cohesion_model != NONE and hist.shape[1] >= oj + (4 if rolling_model == EPSD else 1)
    # --- normal: Hertz (eq. 7) or JKR (eq. 18); a is the contact radius (eq. 6)
    if cohesion_model != NONE:
        gamma = prm[P_GAMMA]
        if warm:
            xa = jkr_sqrt_radius(delta, rstar, estar, gamma, hist[k, oj])
            hist[k, oj] = xa
        else:
            xa = jkr_sqrt_radius(delta, rstar, estar, gamma, 0.0)
        a = xa * xa
        fne = 4.0 * estar * a * a * a / (3.0 * rstar) - 4.0 * math.sqrt(
            math.pi * gamma * estar * a * a * a)
    else:
        a = math.sqrt(rstar * delta)
        fne = 4.0 / 3.0 * estar * a * delta  # = 4/3 E* sqrt(r*) delta^(3/2)
    vn = vx * nx + vy * ny + vz * nz
    fn = fne
    # --- normal damping (eq. 10 with the tangent stiffness S_n = 2 E* a)
    if damping_model == TSUJI:
        fn -= prm[P_DAMP] * math.sqrt(2.0 * estar * a * mstar) * vn
    fx = fn * nx
    fy = fn * ny
    fz = fn * nz
    # load of the sliding and rolling limits: the elastic normal force; for JKR the net
    # JKR force (eq. 16 as printed), for JKR_THORNTON |F_n + 2 F_c| with the pull-off force
    # F_c = 3 pi gamma r*, so that a contact held by adhesion alone still resists sliding
    # and rolling (docs/dem_engine.md compares the two)
    if cohesion_model == JKR_THORNTON:
        fn_abs = abs(fne + 6.0 * math.pi * prm[P_GAMMA] * rstar)
    elif cohesion_model == JKR_OVERLAP:
        fn_abs = 4.0 / 3.0 * estar * math.sqrt(rstar) * delta ** 1.5 if delta > 0.0 else 0.0
    else:
        fn_abs = abs(fne)
    cx = 0.0
    cy = 0.0
    cz = 0.0
    # --- tangential: Mindlin spring S_t = 8 G* a with history, Coulomb cap (eq. 13-17)
    if tangential_model == MINDLIN:
        tvx = vx - vn * nx
        tvy = vy - vn * ny
        tvz = vz - vn * nz
        sx, sy, sz = _rotate_into_plane(hist, k, nx, ny, nz)
        sx += tvx * dt
        sy += tvy * dt
        sz += tvz * dt
        st = 8.0 * prm[P_GSTAR] * a
        eta_t = 0.0
        if damping_model == TSUJI:
            eta_t = prm[P_DAMP] * math.sqrt(st * mstar)
        ftx = -st * sx - eta_t * tvx
        fty = -st * sy - eta_t * tvy
        ftz = -st * sz - eta_t * tvz
        ft2 = ftx * ftx + fty * fty + ftz * ftz
        fmax = prm[P_MUS] * fn_abs
        if ft2 > fmax * fmax:
            # slip: cap at mu_s |F_n|; reset the spring so that spring + damping = the cap
            sc = fmax / math.sqrt(ft2)
            ftx *= sc
            fty *= sc
            ftz *= sc
            if st > 0.0:
                sx = -(ftx + eta_t * tvx) / st
                sy = -(fty + eta_t * tvy) / st
                sz = -(ftz + eta_t * tvz) / st
        hist[k, 0] = sx
        hist[k, 1] = sy
        hist[k, 2] = sz
        fx += ftx
        fy += fty
        fz += ftz
        cx = ny * ftz - nz * fty
        cy = nz * ftx - nx * ftz
        cz = nx * fty - ny * ftx
    # --- rolling resistance
    mx = 0.0
    my = 0.0
    mz = 0.0
    fn_mu_r = 0.0
    if rolling_model == CDT:
        # eq. 20: mu_r |F_n| R_i against omega_i; applied (and capped) by the integrator
        fn_mu_r = prm[P_MUR] * fn_abs
    elif rolling_model == RELATIVE:
        # eq. 21: mu_r |F_n| r* against the relative angular velocity, never reversing it
        w = math.sqrt(wx * wx + wy * wy + wz * wz)
        if w > 0.0:
            mag = min(prm[P_MUR] * fn_abs * rstar, irot * w / dt)
            mx = -mag * wx / w
            my = -mag * wy / w
            mz = -mag * wz / w
    elif rolling_model == EPSD:
        # Ai et al. 2011 type C: spring k_r = 2.25 S_n mu_r^2 r*^2, slider at mu_r r* |F_n|,
        # viscous damping 2 eta_r sqrt(I_r k_r) switched off while sliding
        o = oj + 1 if warm else oj
        dn = wx * nx + wy * ny + wz * nz
        rwx = wx - dn * nx
        rwy = wy - dn * ny
        rwz = wz - dn * nz
        hx = hist[k, o]
        hy = hist[k, o + 1]
        hz = hist[k, o + 2]
        old2 = hx * hx + hy * hy + hz * hz
        if old2 > 0.0:
            d = hx * nx + hy * ny + hz * nz
            hx -= d * nx
            hy -= d * ny
            hz -= d * nz
            new2 = hx * hx + hy * hy + hz * hz
            s = math.sqrt(old2 / new2) if new2 > 0.0 else 0.0
            hx *= s
            hy *= s
            hz *= s
        hx += rwx * dt
        hy += rwy * dt
        hz += rwz * dt
        mur = prm[P_MUR]
        kr = 2.25 * (2.0 * estar * a) * mur * mur * rstar * rstar
        mx = -kr * hx
        my = -kr * hy
        mz = -kr * hz
        mmax = mur * rstar * fn_abs
        m2 = mx * mx + my * my + mz * mz
        if m2 > mmax * mmax:
            sc = mmax / math.sqrt(m2)
            mx *= sc
            my *= sc
            mz *= sc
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
    return fx, fy, fz, cx, cy, cz, mx, my, mz, fn_mu_r


@njit(cache=True, inline="always")
def pair_params(params, a, b):
    """The parameters of material pair (a, b) as a tuple of scalars (no array view in the
    hot loops); indexed like a row of ``params`` by the ``P_*`` ids."""
    return (params[a, b, 0], params[a, b, 1], params[a, b, 2], params[a, b, 3],
            params[a, b, 4], params[a, b, 5], params[a, b, 6])


@njit(cache=True, inline="always")
def in_contact(delta, was_active, rstar, prm, cohesion_model):
    """Whether a contact is active: touching (delta > 0), or for JKR touching once and still
    above the critical (negative) overlap delta_c."""
    if cohesion_model != NONE:
        if delta >= 0.0:
            return True
        if was_active:
            return delta > jkr_critical_overlap(rstar, prm[P_ESTAR], prm[P_GAMMA])
        return False
    return delta > 0.0


@njit(cache=True, inline="always")
def clear_history(hist, k):
    """Zero a contact's history row when the contact has ended."""
    for c in range(hist.shape[1]):
        hist[k, c] = 0.0


__all__ = ["jkr_contact_radius", "jkr_sqrt_radius", "pair_params", "jkr_critical_overlap",
           "contact_law", "in_contact", "clear_history", "NONE"]
