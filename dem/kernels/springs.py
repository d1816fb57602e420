"""What the history springs share: the tangential spring (``tangential.mindlin``) and the
rolling springs (``rolling.epsd``, ``rolling.sds``) all keep a vector in the contact plane
that must follow the contact as it turns and advances with the in-plane rate
(:func:`advance_in_plane`), and all end in a slider that caps the spring's force or torque
(:func:`slider`; spring and dashpot capped together: :func:`capped_spring_dashpot`).
"""

import math

from numba import njit


@njit(cache=True, inline="always")
def rotate_into_plane(h, k, o, nx, ny, nz):
    """The history vector h[k, o:o+3] projected onto the plane normal to n, its length kept
    (units of the history: m for a displacement, rad for a rolling angle)."""
    hx = h[k, o]
    hy = h[k, o + 1]
    hz = h[k, o + 2]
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
def slider(x, y, z, cap):
    """The slider of a spring: (x, y, z) scaled down to length ``cap`` where it is longer,
    and whether it was (the contact slides). Units those of the vector (N or N m)."""
    m2 = x * x + y * y + z * z
    if m2 > cap * cap:
        s = cap / math.sqrt(m2)
        return x * s, y * s, z * s, True
    return x, y, z, False


@njit(cache=True, inline="always")
def advance_in_plane(h, k, o, nx, ny, nz, ux, uy, uz, un, dt):
    """The in-plane rate t = u - un n of a rate u whose normal part is ``un`` (a relative
    velocity [m/s] or angular velocity [rad/s]), and the history vector h[k, o:o+3] rotated
    into the plane (:func:`rotate_into_plane`) and advanced by t dt: (tx, ty, tz, hx, hy,
    hz). The history is not written back."""
    tx = ux - un * nx
    ty = uy - un * ny
    tz = uz - un * nz
    hx, hy, hz = rotate_into_plane(h, k, o, nx, ny, nz)
    return tx, ty, tz, hx + tx * dt, hy + ty * dt, hz + tz * dt


@njit(cache=True, inline="always")
def capped_spring_dashpot(tx, ty, tz, hx, hy, hz, stiff, damp, cap):
    """The spring ``stiff`` on the history h and the dashpot ``damp`` on the rate t,
    together capped at ``cap``; on slip h is reset so that spring plus dashpot equal the
    capped vector (LAMMPS's rule, and Mindlin's, eq. 16). Returns (fx, fy, fz, hx, hy, hz)."""
    fx, fy, fz, slides = slider(
        -stiff * hx - damp * tx, -stiff * hy - damp * ty, -stiff * hz - damp * tz, cap
    )
    if slides and stiff > 0.0:
        hx = -(fx + damp * tx) / stiff
        hy = -(fy + damp * ty) / stiff
        hz = -(fz + damp * tz) / stiff
    return fx, fy, fz, hx, hy, hz
