"""The time step: pair forces, per-particle gather + walls + leapfrog integration, and the
loop that advances many steps with neighbour-list rebuilds and stability checks.

Scheme (leapfrog / kick-drift): velocities live at half steps. Each step computes contact
forces from x_n and v_{n-1/2}, then v_{n+1/2} = v_{n-1/2} + dt F/m and x_{n+1} = x_n + dt
v_{n+1/2}; the same for the angular velocity (spheres need no orientation).

Pair forces are written per pair (``pf``, ``pti``, ``ptj``, ``pm``) and summed per particle
in a fixed order, so results are bitwise identical for any number of threads.

Nothing here knows a sub-model: the contact law and the rolling model's hooks (its body
inertia, its per-particle cap and whether it needs the per-pair arrays ``pm``) are reached
through the slot dispatchers of :mod:`.contact`, resolved from the literal ``code``.
"""

import math

import numpy as np
from numba import literally, njit, prange, typeof
from numba.core import types

from .contact import (
    capped,
    clear_history,
    contact_law,
    in_contact,
    pair_params,
    rolling_inertia,
    spin_cap,
)
from .freeze import (
    ACTIVE,
    F_EVERY,
    FROZEN,
    JUST,
    TOUCHED,
    calm_now,
    carry_frozen_pairs,
    check_frozen,
    compact,
    freezing,
    list_woken,
    wake_pass,
)
from .ids import (
    NONFINITE,
    OK,
    OVERLAP,
    PARALLEL,
    SHIFT_WALLS,
    W_KIND,
    W_MAT,
    WALL_BITS,
    WALL_PLANE,
    WALL_REVOLVED,
)
from .neighbours import build_pairs, carry_history, reverse_index
from .walls import plane_distance, revolved_distance


@njit(cache=True)
def wall_kinds(code):
    """The wall-kind mask of a specialisation code."""
    return (code >> SHIFT_WALLS) & ((1 << WALL_BITS) - 1)


@njit(cache=True, parallel=PARALLEL)
def pair_forces(
    x,
    v,
    w,
    r,
    m,
    inertia,
    mat,
    params,
    pi,
    pj,
    hist,
    active,
    pf,
    pti,
    ptj,
    pm,
    frozen,
    full,
    klist,
    nk,
    dt,
    nchunks,
    code,
):
    """Contact forces of every listed pair; returns the largest overlap / smaller radius.
    ``code`` is the literal specialisation code (:func:`dem.kernels.ids.encode`).

    With freezing (:mod:`.freeze`), only the pairs ``klist[:nk]`` are visited (every pair
    with a member not frozen, or all with ``full``: :func:`.freeze.compact`); a pair of two
    frozen particles keeps its forces and history unless ``full`` (when the force arrays do
    not hold them: a checkpoint written without them); a pair with one frozen member flags
    that member as touched."""
    freeze = freezing(code)
    npair = nk if freeze else pj.shape[0]
    worst = np.zeros(nchunks)
    for c in prange(nchunks):
        cap = capped(code)
        omax = 0.0
        for kk in range(c * npair // nchunks, (c + 1) * npair // nchunks):
            k = klist[kk] if freeze else kk
            i = pi[k]
            j = pj[k]
            if freeze:
                fi = frozen[i, 0] == FROZEN
                fj = frozen[j, 0] == FROZEN
                if fi and fj:
                    if not full:
                        continue
                elif fi or fj:
                    # the force on the frozen member may change: it checks it this step
                    # (every thread writes the same 1)
                    frozen[i if fi else j, TOUCHED] = 1
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            dz = x[i, 2] - x[j, 2]
            dist = math.sqrt(dx * dx + dy * dy + dz * dz)
            rsum = r[i] + r[j]
            delta = rsum - dist
            if delta < 0.0 and not active[k]:
                continue  # apart and not held (what in_contact says, without its inputs)
            rstar = r[i] * r[j] / rsum
            prm = pair_params(params, mat[i], mat[j])
            if not in_contact(code, delta, active[k], rstar, prm):
                if active[k]:
                    active[k] = 0
                    clear_history(hist, k)
                    # the gather adds every pair's slots: an inactive pair's must be +0.0
                    # (adding +0.0 to a sum that starts at +0.0 changes no bit)
                    for d in range(3):
                        pf[k, d] = 0.0
                        pti[k, d] = 0.0
                        ptj[k, d] = 0.0
                    if cap:
                        pm[k, 0] = 0.0
                        pm[k, 1] = 0.0
                continue
            active[k] = 1
            nx = dx / dist
            ny = dy / dist
            nz = dz / dist
            ri = r[i] - 0.5 * delta  # centre-to-contact-point arms
            rj = r[j] - 0.5 * delta
            sx = ri * w[i, 0] + rj * w[j, 0]
            sy = ri * w[i, 1] + rj * w[j, 1]
            sz = ri * w[i, 2] + rj * w[j, 2]
            vx = v[i, 0] - v[j, 0] - (sy * nz - sz * ny)
            vy = v[i, 1] - v[j, 1] - (sz * nx - sx * nz)
            vz = v[i, 2] - v[j, 2] - (sx * ny - sy * nx)
            mstar = m[i] * m[j] / (m[i] + m[j])
            ii = rolling_inertia(code, inertia[i], m[i], r[i])
            ij = rolling_inertia(code, inertia[j], m[j], r[j])
            irot = ii * ij / (ii + ij)
            fx, fy, fz, cx, cy, cz, mx, my, mz, fmu = contact_law(
                code,
                nx,
                ny,
                nz,
                delta,
                rstar,
                mstar,
                irot,
                vx,
                vy,
                vz,
                w[i, 0] - w[j, 0],
                w[i, 1] - w[j, 1],
                w[i, 2] - w[j, 2],
                hist,
                k,
                prm,
                dt,
            )
            pf[k, 0] = fx
            pf[k, 1] = fy
            pf[k, 2] = fz
            pti[k, 0] = -ri * cx + mx
            pti[k, 1] = -ri * cy + my
            pti[k, 2] = -ri * cz + mz
            ptj[k, 0] = -rj * cx - mx
            ptj[k, 1] = -rj * cy - my
            ptj[k, 2] = -rj * cz - mz
            if cap:
                pm[k, 0] = fmu * ri
                pm[k, 1] = fmu * rj
            o = delta / min(r[i], r[j])
            if o > omax:
                omax = o
        worst[c] = omax
    return worst.max()


@njit(cache=True, parallel=PARALLEL)
def integrate(
    x,
    v,
    w,
    r,
    m,
    inertia,
    mat,
    params,
    walls,
    whist,
    wactive,
    row,
    pj,
    pi,
    rev_row,
    rev,
    active,
    pf,
    pti,
    ptj,
    pm,
    frozen,
    calm,
    fstate,
    fprm,
    plist,
    npart,
    gravity,
    dt,
    x_ref,
    nchunks,
    code,
):
    """Sum forces per particle, add gravity and walls, advance one leapfrog step.

    With freezing (:mod:`.freeze`) only the particles ``plist[:npart]`` are visited (the
    others are frozen and untouched: :func:`.freeze.compact`); a frozen particle is
    skipped, or only checked when a pair flagged it as touched
    (:func:`.freeze.check_frozen`); an integrated particle updates its calm count (the
    wakes by a moving partner are applied after it, in :func:`.freeze.wake_and_freeze`).

    Returns (largest squared displacement since ``x_ref`` [m^2], largest wall overlap /
    radius, whether any value became non-finite, particles integrated, particles frozen
    after the step, particles woken, particles that were just frozen and are now frozen).
    """
    freeze = freezing(code)
    n = npart if freeze else x.shape[0]
    nwall = walls.shape[0]
    disp = np.zeros(nchunks)
    worst = np.zeros(nchunks)
    bad = np.zeros(nchunks, dtype=np.uint8)
    moved = np.zeros(nchunks, dtype=np.int64)
    still = np.zeros(nchunks, dtype=np.int64)
    woke = np.zeros(nchunks, dtype=np.int64)
    settled = np.zeros(nchunks, dtype=np.int64)
    for c in prange(nchunks):
        cap = capped(code)
        wall_mask = wall_kinds(code)
        dmax = 0.0
        omax = 0.0
        nmoved = 0
        nstill = 0
        for pp in range(c * n // nchunks, (c + 1) * n // nchunks):
            p = plist[pp] if freeze else pp
            if freeze and frozen[p, 0] == FROZEN and not frozen[p, TOUCHED]:
                nstill += 1
                continue  # nothing acting on it changed
            fx = m[p] * gravity[0]
            fy = m[p] * gravity[1]
            fz = m[p] * gravity[2]
            tx = 0.0
            ty = 0.0
            tz = 0.0
            mroll = 0.0
            # every listed pair is added: the slots of a pair out of contact hold +0.0
            # (zeroed when it leaves contact, zero since the list was built otherwise)
            for k in range(row[p], row[p + 1]):
                fx += pf[k, 0]
                fy += pf[k, 1]
                fz += pf[k, 2]
                tx += pti[k, 0]
                ty += pti[k, 1]
                tz += pti[k, 2]
                if cap:
                    mroll += pm[k, 0]
            for q in range(rev_row[p], rev_row[p + 1]):
                k = rev[q]
                fx -= pf[k, 0]
                fy -= pf[k, 1]
                fz -= pf[k, 2]
                tx += ptj[k, 0]
                ty += ptj[k, 1]
                tz += ptj[k, 2]
                if cap:
                    mroll += pm[k, 1]
            if wall_mask != 0:
                for wi in range(nwall):
                    # only the wall kinds in the (literal) mask are compiled in
                    if walls[wi, W_KIND] == WALL_PLANE:
                        if not (wall_mask & WALL_PLANE):
                            continue
                        dist, nx, ny, nz = plane_distance(walls, wi, x[p, 0], x[p, 1], x[p, 2])
                    else:
                        if not (wall_mask & WALL_REVOLVED):
                            continue
                        dist, nx, ny, nz = revolved_distance(walls, wi, x[p, 0], x[p, 1], x[p, 2])
                    delta = r[p] - dist
                    if delta < 0.0 and not wactive[p, wi]:
                        continue  # apart and not held
                    prm = pair_params(params, mat[p], int(walls[wi, W_MAT]))
                    hw = whist[p]
                    if not in_contact(code, delta, wactive[p, wi], r[p], prm):
                        if wactive[p, wi]:
                            wactive[p, wi] = 0
                            clear_history(hw, wi)
                        continue
                    wactive[p, wi] = 1
                    ri = r[p] - 0.5 * delta
                    vx = v[p, 0] - ri * (w[p, 1] * nz - w[p, 2] * ny)
                    vy = v[p, 1] - ri * (w[p, 2] * nx - w[p, 0] * nz)
                    vz = v[p, 2] - ri * (w[p, 0] * ny - w[p, 1] * nx)
                    irot = rolling_inertia(code, inertia[p], m[p], r[p])
                    wfx, wfy, wfz, cx, cy, cz, mx, my, mz, fmu = contact_law(
                        code,
                        nx,
                        ny,
                        nz,
                        delta,
                        r[p],
                        m[p],
                        irot,
                        vx,
                        vy,
                        vz,
                        w[p, 0],
                        w[p, 1],
                        w[p, 2],
                        hw,
                        wi,
                        prm,
                        dt,
                    )
                    fx += wfx
                    fy += wfy
                    fz += wfz
                    tx += -ri * cx + mx
                    ty += -ri * cy + my
                    tz += -ri * cz + mz
                    if cap:
                        mroll += fmu * ri
                    o = delta / r[p]
                    if o > omax:
                        omax = o
            if freeze and frozen[p, 0] != ACTIVE:
                just = frozen[p, 0] == JUST
                if check_frozen(p, fx, fy, fz, m, frozen, calm, fstate, fprm, dt):
                    nstill += 1
                    if just:
                        settled[c] += 1
                    continue
                woke[c] += 1
            nmoved += 1
            # --- leapfrog update
            h = dt / m[p]
            v[p, 0] += h * fx
            v[p, 1] += h * fy
            v[p, 2] += h * fz
            wx0 = w[p, 0]
            wy0 = w[p, 1]
            wz0 = w[p, 2]
            g = dt / inertia[p]
            w[p, 0] += g * tx
            w[p, 1] += g * ty
            w[p, 2] += g * tz
            if cap:
                spin_cap(code, w, p, wx0, wy0, wz0, g, mroll)
            x[p, 0] += dt * v[p, 0]
            x[p, 1] += dt * v[p, 1]
            x[p, 2] += dt * v[p, 2]
            ddx = x[p, 0] - x_ref[p, 0]
            ddy = x[p, 1] - x_ref[p, 1]
            ddz = x[p, 2] - x_ref[p, 2]
            d2 = ddx * ddx + ddy * ddy + ddz * ddz
            if not (
                d2 < 1e300
                and abs(w[p, 0]) + abs(w[p, 1]) + abs(w[p, 2]) < 1e300
                and abs(v[p, 0]) + abs(v[p, 1]) + abs(v[p, 2]) < 1e300
            ):
                bad[c] = 1
            if d2 > dmax:
                dmax = d2
            if freeze:
                if calm_now(v, w, r, m, p, fx, fy, fz, fprm):
                    calm[p] += 1
                else:
                    calm[p] = 0
        disp[c] = dmax
        worst[c] = omax
        moved[c] = nmoved
        still[c] = nstill
    unlisted = x.shape[0] - n  # all frozen (none without freezing)
    return (
        disp.max(),
        worst.max(),
        bad.max() > 0,
        moved.sum(),
        still.sum() + unlisted,
        woke.sum(),
        settled.sum(),
    )


@njit(cache=True)
def new_lists(npair, n, freeze):
    """The arrays of the compacted lists (:func:`.freeze.compact`) for ``npair`` pairs and
    ``n`` particles: pair indices and flags, particle indices and marks (empty without
    freezing)."""
    npair = npair if freeze else 0
    n = n if freeze else 0
    return (
        np.empty(npair, dtype=np.int64),
        np.zeros(npair, dtype=np.uint8),
        np.empty(n, dtype=np.int64),
        np.zeros(n, dtype=np.uint8),
    )


@njit(cache=True)
def rebuild(x, r, reach, lo, cell, dims, row, pj, hist, active):
    """New pair list for positions x, carrying history over from the old list."""
    nrow, npj = build_pairs(x, r, reach, lo, cell, dims)
    n = x.shape[0]
    npi = np.empty(npj.shape[0], dtype=np.int64)
    for i in range(n):
        for k in range(nrow[i], nrow[i + 1]):
            npi[k] = i
    nhist = np.zeros((npj.shape[0], hist.shape[1]))
    nact = np.zeros(npj.shape[0], dtype=np.uint8)
    carry_history(row, pj, hist, active, nrow, npj, nhist, nact)
    rev_row, rev = reverse_index(nrow, npj, n)
    return nrow, npj, npi, rev_row, rev, nhist, nact


@njit(cache=True)
def advance(
    n_steps,
    x,
    v,
    w,
    r,
    m,
    inertia,
    mat,
    params,
    walls,
    whist,
    wactive,
    row,
    pj,
    pi,
    rev_row,
    rev,
    hist,
    active,
    pf,
    pti,
    ptj,
    pm,
    x_ref,
    frozen,
    calm,
    fstate,
    fprm,
    step0,
    gravity,
    dt,
    reach,
    trigger2,
    lo,
    cell,
    dims,
    max_overlap,
    nchunks,
    threads,
    code,
    force_rebuild,
):
    """Advance up to ``n_steps`` steps. Rebuilds the pair list when a particle has moved more
    than sqrt(trigger2) since the last build. Stops early on a stability violation.

    ``frozen``, ``calm``, ``fstate`` and ``fprm`` are the state and parameters of freezing
    (:mod:`.freeze`), used when ``code`` has its bit set; ``nchunks`` the work chunks of a
    parallel loop, ``threads`` the numba threads it runs on; ``step0`` is the step count at
    the start (a freeze pass runs on the steps that are multiples of ``F_EVERY``). With
    freezing the per-pair forces ``pf``, ``pti``, ``ptj``, ``pm`` of the last step are kept
    between calls and carried over rebuilds (the forces of pairs of two frozen particles
    are not computed again); without it, or when their length is not the list's, they are
    recomputed from zero.

    Returns (steps done, status, worst value, rebuild count, whether a rebuild is due,
    particle-steps integrated, pair-steps visited, the pair-list arrays and the per-pair
    force arrays).
    """
    npair = pj.shape[0]
    cap = capped(code)
    freeze = freezing(code)
    integrated = 0
    visits = 0
    full = True
    if freeze and pf.shape[0] == npair and (pm.shape[0] == npair or not cap):
        full = False  # the forces of the last step are known
    else:
        pf = np.zeros((npair, 3))
        pti = np.zeros((npair, 3))
        ptj = np.zeros((npair, 3))
        pm = np.zeros((npair if cap else 1, 2))
    # with freezing the pair loop and the integrator visit compacted lists only
    klist, kin, plist, pin = new_lists(npair, x.shape[0], freeze)
    nk, npart = 0, 0
    if freeze:
        nk, npart = compact(row, pj, frozen, full, klist, kin, plist, pin)
    every = int(fprm[F_EVERY])
    one_thread = threads == 1
    rebuilds = 0
    need = force_rebuild
    status = OK
    value = 0.0
    done = 0
    for s in range(n_steps):
        if need:
            orow = row
            opj = pj
            row, pj, pi, rev_row, rev, hist, active = rebuild(
                x, r, reach, lo, cell, dims, row, pj, hist, active
            )
            for q in range(x.shape[0]):
                for d in range(3):
                    x_ref[q, d] = x[q, d]
            npair = pj.shape[0]
            opf = pf
            opti = pti
            optj = ptj
            opm = pm
            pf = np.zeros((npair, 3))
            pti = np.zeros((npair, 3))
            ptj = np.zeros((npair, 3))
            pm = np.zeros((npair if cap else 1, 2))
            if freeze and not full:
                # only pairs of two frozen particles are not computed in the next step
                carry_frozen_pairs(orow, opj, opf, row, pj, pf, frozen)
                carry_frozen_pairs(orow, opj, opti, row, pj, pti, frozen)
                carry_frozen_pairs(orow, opj, optj, row, pj, ptj, frozen)
                if cap:
                    carry_frozen_pairs(orow, opj, opm, row, pj, pm, frozen)
            if freeze:
                klist, kin, plist, pin = new_lists(npair, x.shape[0], freeze)
                nk, npart = compact(row, pj, frozen, full, klist, kin, plist, pin)
            rebuilds += 1
        over = pair_forces(
            x,
            v,
            w,
            r,
            m,
            inertia,
            mat,
            params,
            pi,
            pj,
            hist,
            active,
            pf,
            pti,
            ptj,
            pm,
            frozen,
            full,
            klist,
            nk,
            dt,
            nchunks,
            code,
        )
        disp2, wover, bad, moved, nfrozen, woke, settled = integrate(
            x,
            v,
            w,
            r,
            m,
            inertia,
            mat,
            params,
            walls,
            whist,
            wactive,
            row,
            pj,
            pi,
            rev_row,
            rev,
            active,
            pf,
            pti,
            ptj,
            pm,
            frozen,
            calm,
            fstate,
            fprm,
            plist,
            npart,
            gravity,
            dt,
            x_ref,
            nchunks,
            code,
        )
        integrated += moved
        visits += nk if freeze else npair
        freeze_now = (step0 + s + 1) % every == 0
        # with nothing frozen the wake pass has nothing to do: skip its parallel region
        if freeze and (nfrozen > 0 or freeze_now):
            # on one thread without the launch of a parallel region (the same results)
            passed = wake_pass(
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
            )
            woke += passed[0]
        if freeze:
            # a freeze shrinks what the next step computes once it holds (just frozen ->
            # frozen), as does the end of a full step; a wake grows it at once
            if settled > 0 or full:
                nk, npart = compact(row, pj, frozen, False, klist, kin, plist, pin)
            elif woke > 0:
                nk, npart = list_woken(
                    row, pj, pi, rev_row, rev, frozen, klist, kin, nk, plist, pin, npart
                )
        done = s + 1
        if bad:
            status = NONFINITE
            break
        worst = max(over, wover)
        if worst > max_overlap:
            status = OVERLAP
            value = worst
            break
        need = disp2 > trigger2
        full = False  # every pair's forces are in the arrays now
    return (
        done,
        status,
        value,
        rebuilds,
        need,
        integrated,
        visits,
        row,
        pj,
        pi,
        rev_row,
        rev,
        hist,
        active,
        pf,
        pti,
        ptj,
        pm,
    )


@njit(cache=True)
def advance_specialised(
    n_steps,
    x,
    v,
    w,
    r,
    m,
    inertia,
    mat,
    params,
    walls,
    whist,
    wactive,
    row,
    pj,
    pi,
    rev_row,
    rev,
    hist,
    active,
    pf,
    pti,
    ptj,
    pm,
    x_ref,
    frozen,
    calm,
    fstate,
    fprm,
    step0,
    gravity,
    dt,
    reach,
    trigger2,
    lo,
    cell,
    dims,
    max_overlap,
    nchunks,
    threads,
    code,
    force_rebuild,
):
    """:func:`advance` compiled for one combination of sub-models and wall kinds: ``code``
    (:func:`dem.kernels.ids.encode`) becomes a compile-time literal, so the code of every
    unused sub-model and wall kind is left out of the machine code."""
    return advance(
        n_steps,
        x,
        v,
        w,
        r,
        m,
        inertia,
        mat,
        params,
        walls,
        whist,
        wactive,
        row,
        pj,
        pi,
        rev_row,
        rev,
        hist,
        active,
        pf,
        pti,
        ptj,
        pm,
        x_ref,
        frozen,
        calm,
        fstate,
        fprm,
        step0,
        gravity,
        dt,
        reach,
        trigger2,
        lo,
        cell,
        dims,
        max_overlap,
        nchunks,
        threads,
        literally(code),
        force_rebuild,
    )


def call_specialised(*args):
    """Call :func:`advance_specialised` with the arguments of :func:`advance`, without its
    per-call dispatch cost.

    numba resolves ``literally(code)`` on every call by re-interpreting the function's
    bytecode until the literal argument is found, about 0.08 s per call: a third of a small
    scene's wall time at 500 steps a chunk (measured with cProfile on the quick cup). The
    compiled overload for the literal code is looked up here by its exact argument types
    and its entry point called directly; the first call of a new combination goes through
    the dispatcher, which compiles it or loads it from the disk cache."""
    key = tuple(typeof(a) for a in args)
    key = key[:-2] + (types.literal(args[-2]),) + key[-1:]
    compiled = advance_specialised.overloads.get(key)
    if compiled is None:
        return advance_specialised(*args)
    return compiled.entry_point(*args)
