"""Freezing: particles at rest are not integrated (see ``docs/dem_engine.md``, "Freezing").

Per particle the step keeps ``frozen[p, :]`` (uint8): its state (:data:`ACTIVE`,
:data:`JUST` frozen this step, :data:`FROZEN`), a *touched* flag (it has an active partner
in the pair list, whose pair may have changed a force on it this step) and a third column
kept for the checkpoint layout (once a wake flag); ``calm[p]``, the steps its
translational and rim speeds have stayed below the freeze speed and its net force below
the freeze force; and ``fstate[p, :]`` (float): the net force at freezing ``F0`` [N]
(columns 0..2), the impulse absorbed since [N s] (3..5) and the kinetic energy removed by
freezing [J] (6). The parameters ``fprm`` are :data:`F_SPEED` [m/s], :data:`F_WAKE`
(fraction of the weight), :data:`F_GAP` [m], :data:`F_STEPS` [steps], :data:`F_GRAVITY`
(|g| [m/s^2]), :data:`F_FORCE` (fraction of the weight), :data:`F_WAKE_SPEED` [m/s] and
:data:`F_EVERY` [steps].

The step calls :func:`wake_and_freeze` after the integration; the pair loop and the
integrator of :mod:`.step` skip what is frozen. They run over compacted lists only
(:func:`compact`): the pairs with a member not frozen, and the particles not frozen or
frozen with such a pair (the only ones a step can touch). The lists are a superset of what
the step computes (the frozen checks stay in the loops), so they change no result; a
freeze only shrinks what is needed (the lists are compacted again once it holds), a wake
grows it (:func:`list_woken` adds the woken particles' pairs and partners at once).

Every write another thread could read in the same parallel region is either of one value
(the flags) or not read there, so results stay bitwise identical for any number of threads.
"""

import math
import types

import numpy as np
from numba import njit, prange

from .ids import PARALLEL, SHIFT_FREEZE
from .neighbours import find_in_row

#: particle states (column 0 of ``frozen``)
ACTIVE = 0
JUST = 1  # frozen this step: v = w = 0, its pairs still computed once, F0 taken next
FROZEN = 2
#: columns of ``frozen``
TOUCHED = 1
#: the compacted particle list's marks (``pin``): not listed (frozen, every partner frozen),
#: listed while not frozen (all its pairs and partners are listed), listed while frozen
#: (it has a listed pair; if it wakes, its other pairs and partners are added)
UNLISTED = 0
LISTED = 1
BORDER = 2
#: columns of ``fstate``
F_IMPULSE = 3
F_EREMOVED = 6
NFSTATE = 7
#: entries of ``fprm``
F_SPEED = 0
F_WAKE = 1
F_GAP = 2
F_STEPS = 3
F_GRAVITY = 4
F_FORCE = 5
F_WAKE_SPEED = 6
F_EVERY = 7


@njit(cache=True)
def freezing(code):
    """Whether the specialisation code has freezing on."""
    return (code >> SHIFT_FREEZE) & 1


@njit(cache=True, inline="always")
def gap(x, r, i, j):
    """Surface gap of particles i and j [m] (negative: overlap)."""
    dx = x[i, 0] - x[j, 0]
    dy = x[i, 1] - x[j, 1]
    dz = x[i, 2] - x[j, 2]
    return math.sqrt(dx * dx + dy * dy + dz * dz) - r[i] - r[j]


@njit(cache=True, inline="always")
def calm_now(v, w, r, m, p, fx, fy, fz, fprm):
    """p is at rest, not merely slow: its speed and rim speed |w| r are below ``F_SPEED``
    [m/s] and its net force (fx, fy, fz) [N] is at most ``F_FORCE`` of its weight (so a
    particle at the top of its flight, or vibrating in a contact, is not calm)."""
    speed = fprm[F_SPEED]
    lim = fprm[F_FORCE] * m[p] * fprm[F_GRAVITY]
    s2 = v[p, 0] * v[p, 0] + v[p, 1] * v[p, 1] + v[p, 2] * v[p, 2]
    w2 = w[p, 0] * w[p, 0] + w[p, 1] * w[p, 1] + w[p, 2] * w[p, 2]
    f2 = fx * fx + fy * fy + fz * fz
    return s2 < speed * speed and w2 * r[p] * r[p] < speed * speed and f2 <= lim * lim


@njit(cache=True, inline="always")
def moving(v, w, r, p, fprm):
    """p moves clearly: its speed or its rim speed |w| r [m/s] is at least ``F_WAKE_SPEED``
    (it then wakes the frozen particles within the skin)."""
    lim = fprm[F_WAKE_SPEED] * fprm[F_WAKE_SPEED]
    s2 = v[p, 0] * v[p, 0] + v[p, 1] * v[p, 1] + v[p, 2] * v[p, 2]
    w2 = w[p, 0] * w[p, 0] + w[p, 1] * w[p, 1] + w[p, 2] * w[p, 2]
    return s2 >= lim or w2 * r[p] * r[p] >= lim


@njit(cache=True, inline="always")
def near_mover(p, x, v, w, r, row, pj, rev_row, rev, pi, fprm):
    """A partner of p within the skin ``F_GAP`` [m] moves clearly (:func:`moving`). Only
    velocities are read (a frozen partner is at rest), so the scan may run while other
    particles wake."""
    skin = fprm[F_GAP]
    for k in range(row[p], row[p + 1]):
        j = pj[k]
        if moving(v, w, r, j, fprm) and gap(x, r, p, j) < skin:
            return True
    for q in range(rev_row[p], rev_row[p + 1]):
        i = pi[rev[q]]
        if moving(v, w, r, i, fprm) and gap(x, r, i, p) < skin:
            return True
    return False


@njit(cache=True, inline="always")
def check_frozen(p, fx, fy, fz, m, frozen, calm, fstate, fprm, dt):
    """A frozen (or just frozen) particle after its forces were summed: True when it stays
    frozen (the integrator skips it), False when it wakes (and is integrated now).

    Just frozen: its net force (at v = w = 0) is kept as ``F0`` [N]. Frozen: it wakes when
    its net force differs from ``F0`` by more than ``F_WAKE`` of its weight, or when the
    impulse absorbed since freezing [N s], the integral of that difference, would have
    given it more than the wake speed ``F_WAKE_SPEED``."""
    lim = fprm[F_WAKE] * m[p] * fprm[F_GRAVITY]
    if frozen[p, 0] == JUST:
        fstate[p, 0] = fx
        fstate[p, 1] = fy
        fstate[p, 2] = fz
        frozen[p, 0] = FROZEN
        return True
    dfx = fx - fstate[p, 0]
    dfy = fy - fstate[p, 1]
    dfz = fz - fstate[p, 2]
    jx = fstate[p, F_IMPULSE] + dfx * dt
    jy = fstate[p, F_IMPULSE + 1] + dfy * dt
    jz = fstate[p, F_IMPULSE + 2] + dfz * dt
    jlim = m[p] * fprm[F_WAKE_SPEED]
    if dfx * dfx + dfy * dfy + dfz * dfz > lim * lim or jx * jx + jy * jy + jz * jz > jlim * jlim:
        frozen[p, 0] = ACTIVE
        frozen[p, TOUCHED] = 0  # only frozen particles carry the flag
        calm[p] = 0
        for d in range(3):
            fstate[p, F_IMPULSE + d] = 0.0
        return False
    fstate[p, F_IMPULSE] = jx
    fstate[p, F_IMPULSE + 1] = jy
    fstate[p, F_IMPULSE + 2] = jz
    return True


@njit(cache=True)
def compact(row, pj, frozen, full, klist, kin, plist, pin):
    """The compacted lists of a step with freezing: into ``klist`` (flags ``kin``) the
    pairs the pair loop computes, those with a member not :data:`FROZEN` (every pair if
    ``full``), in pair order; into ``plist`` (marks ``pin``: :data:`LISTED`,
    :data:`BORDER`) the particles the integrator visits, those not frozen and the frozen
    members of such pairs, in particle order. Returns (pairs listed, particles listed)."""
    n = row.shape[0] - 1
    for i in range(n):
        pin[i] = LISTED if frozen[i, 0] != FROZEN else UNLISTED
    nk = 0
    for i in range(n):
        fi = frozen[i, 0] == FROZEN
        for k in range(row[i], row[i + 1]):
            j = pj[k]
            fj = frozen[j, 0] == FROZEN
            kin[k] = 0
            if fi and fj and not full:
                continue
            if fi and not fj:
                pin[i] = BORDER
            elif fj and not fi:
                pin[j] = BORDER
            kin[k] = 1
            klist[nk] = k
            nk += 1
    npart = 0
    for i in range(n):
        if pin[i] != UNLISTED:
            plist[npart] = i
            npart += 1
    return nk, npart


@njit(cache=True)
def list_woken(row, pj, pi, rev_row, rev, frozen, klist, kin, nk, plist, pin, npart):
    """After a step in which frozen particles woke: every :data:`BORDER` particle of the
    lists that is no longer frozen has its pairs added to ``klist`` and its unlisted
    partners to ``plist`` (as :data:`BORDER`), so the lists again hold every pair with a
    member not frozen. A woken particle is listed already (only a listed one can wake).
    Returns (pairs listed, particles listed)."""
    for idx in range(npart):
        p = plist[idx]
        if pin[p] != BORDER or frozen[p, 0] == FROZEN:
            continue
        pin[p] = LISTED
        for k in range(row[p], row[p + 1]):
            nk, npart = _list_pair(k, pj[k], klist, kin, nk, plist, pin, npart)
        for q in range(rev_row[p], rev_row[p + 1]):
            nk, npart = _list_pair(rev[q], pi[rev[q]], klist, kin, nk, plist, pin, npart)
    return nk, npart


@njit(cache=True, inline="always")
def _list_pair(k, j, klist, kin, nk, plist, pin, npart):
    """Add pair k to ``klist`` and its member j to ``plist`` unless they are listed."""
    if not kin[k]:
        kin[k] = 1
        klist[nk] = k
        nk += 1
    if pin[j] == UNLISTED:
        pin[j] = BORDER
        plist[npart] = j
        npart += 1
    return nk, npart


@njit(cache=True, parallel=PARALLEL)
def carry_frozen_pairs(old_row, old_pj, old_vals, row, pj, vals, frozen):
    """After a rebuild: copy the per-pair values ``old_vals`` (forces) of every pair of two
    :data:`FROZEN` particles from the old list to ``vals`` of the new one (found by binary
    search in the old, sorted row). Every other pair is computed in the next step anyway;
    its ``vals`` rows stay as they are (zero)."""
    n = min(row.shape[0], old_row.shape[0]) - 1
    for i in prange(n):
        if frozen[i, 0] != FROZEN:
            continue
        lo0 = old_row[i]
        hi0 = old_row[i + 1]
        for p in range(row[i], row[i + 1]):
            j = pj[p]
            if frozen[j, 0] != FROZEN:
                continue
            k = find_in_row(old_pj, lo0, hi0, j)
            if k >= 0:
                for c in range(vals.shape[1]):
                    vals[p, c] = old_vals[k, c]


@njit(cache=True, parallel=PARALLEL)
def wake_and_freeze(
    x,
    v,
    w,
    r,
    m,
    inertia,
    row,
    pj,
    pi,
    rev_row,
    rev,
    frozen,
    calm,
    fstate,
    fprm,
    plist,
    npart,
    nchunks,
    freeze_now,
):
    """Over the listed particles ``plist[:npart]`` (:func:`compact`: every particle not
    frozen or touched is listed) after the integration: wake every touched frozen particle
    that has a clearly
    moving partner within the skin (:func:`near_mover`), then (if ``freeze_now``, every
    ``F_EVERY`` steps) freeze every active particle that has been calm (:func:`calm_now`)
    for ``F_STEPS`` steps and has no partner within ``F_GAP`` that is not calm (calm count
    0). Freezing sets v = w = 0 and adds the kinetic energy removed [J] to
    ``fstate[p, F_EREMOVED]``.

    Two parallel loops: the first reads velocities and writes only its particle's state
    and ``calm``; the second reads ``calm`` and writes only its particle's state and
    velocities. The first costs a pair scan only for frozen particles with an active
    partner, so a step with nothing frozen pays no pair work for freezing.

    Returns (particles woken, particles frozen)."""
    woke = np.zeros(nchunks, dtype=np.int64)
    froze = np.zeros(nchunks, dtype=np.int64)
    for c in prange(nchunks):
        for idx in range(c * npart // nchunks, (c + 1) * npart // nchunks):
            p = plist[idx]
            if frozen[p, TOUCHED]:
                frozen[p, TOUCHED] = 0
                if frozen[p, 0] != ACTIVE and near_mover(
                    p, x, v, w, r, row, pj, rev_row, rev, pi, fprm
                ):
                    frozen[p, 0] = ACTIVE
                    calm[p] = 0
                    for d in range(3):
                        fstate[p, F_IMPULSE + d] = 0.0
                    woke[c] += 1
    if not freeze_now:
        return woke.sum(), 0
    steps = fprm[F_STEPS]
    skin = fprm[F_GAP]
    for c in prange(nchunks):
        for idx in range(c * npart // nchunks, (c + 1) * npart // nchunks):
            p = plist[idx]
            if frozen[p, 0] != ACTIVE or calm[p] < steps:
                continue
            ok = True
            for k in range(row[p], row[p + 1]):
                if calm[pj[k]] == 0 and gap(x, r, p, pj[k]) < skin:
                    ok = False
                    break
            if ok:
                for q in range(rev_row[p], rev_row[p + 1]):
                    i = pi[rev[q]]
                    if calm[i] == 0 and gap(x, r, i, p) < skin:
                        ok = False
                        break
            if ok:
                e = 0.0
                for d in range(3):
                    e += 0.5 * m[p] * v[p, d] * v[p, d] + 0.5 * inertia[p] * w[p, d] * w[p, d]
                    v[p, d] = 0.0
                    w[p, d] = 0.0
                fstate[p, F_EREMOVED] += e
                frozen[p, 0] = JUST
                froze[c] += 1
    return woke.sum(), froze.sum()


def _serial_twin(kernel, name):
    """``kernel`` compiled again as ``name`` without parallel regions (its ``prange`` loops
    run as plain loops, chunk after chunk, so its results are bitwise those of the parallel
    kernel). On one thread a parallel region's launch costs several microseconds (~6.5 us
    for :func:`wake_and_freeze` on the quick cup's 452 particles, against ~0.3 us for the
    whole loop over a compacted list): a frozen-heavy step then costs mostly launches."""
    f = kernel.py_func
    twin = types.FunctionType(f.__code__, f.__globals__, name, f.__defaults__, f.__closure__)
    twin.__qualname__ = name  # its own entry in numba's disk cache
    twin.__doc__ = f.__doc__
    return njit(cache=True)(twin)


#: :func:`wake_and_freeze` for a step on one thread
wake_and_freeze_serial = _serial_twin(wake_and_freeze, "wake_and_freeze_serial")


@njit(cache=True)
def wake_pass(
    one_thread,
    x,
    v,
    w,
    r,
    m,
    inertia,
    row,
    pj,
    pi,
    rev_row,
    rev,
    frozen,
    calm,
    fstate,
    fprm,
    plist,
    npart,
    nchunks,
    freeze_now,
):
    """:func:`wake_and_freeze`, without a parallel region when ``one_thread``."""
    if one_thread:
        return wake_and_freeze_serial(
            x,
            v,
            w,
            r,
            m,
            inertia,
            row,
            pj,
            pi,
            rev_row,
            rev,
            frozen,
            calm,
            fstate,
            fprm,
            plist,
            npart,
            nchunks,
            freeze_now,
        )
    return wake_and_freeze(
        x,
        v,
        w,
        r,
        m,
        inertia,
        row,
        pj,
        pi,
        rev_row,
        rev,
        frozen,
        calm,
        fstate,
        fprm,
        plist,
        npart,
        nchunks,
        freeze_now,
    )
