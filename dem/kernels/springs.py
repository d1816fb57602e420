"""What the history springs share: the tangential spring (``tangential.mindlin``) and the
rolling spring (``rolling.epsd``) both keep a vector in the contact plane that must follow
the contact as it turns, and both end in a slider that caps the spring's force or torque.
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
