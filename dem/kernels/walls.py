"""Analytic wall geometry: the distance and contact normal from a wall to a sphere's centre.

Two kernels cover every wall of the scenes:

* ``WALL_PLANE``: an infinite one-sided plane (point, unit normal into the domain);
* ``WALL_REVOLVED``: a line segment in the meridian half-plane (axial coordinate s, radius r)
  revolved about an axis. A disc is the segment (s, 0)-(s, R); a cylinder (cup wall) is
  (s0, R)-(s1, R); a cone or funnel with an orifice is (s0, R0)-(s1, R1). The surface is a
  thin shell, contacted from either side and at its rims.
"""

import math

from numba import njit

from .ids import W_A, W_P, W_R0, W_R1, W_S0, W_S1


@njit(cache=True, inline="always")
def plane_distance(walls, w, x, y, z):
    """Signed distance [m] from plane ``w`` to (x, y, z), and the plane's unit normal."""
    ax = walls[w, W_A]
    ay = walls[w, W_A + 1]
    az = walls[w, W_A + 2]
    d = (x - walls[w, W_P]) * ax + (y - walls[w, W_P + 1]) * ay + (z - walls[w, W_P + 2]) * az
    return d, ax, ay, az


@njit(cache=True, inline="always")
def revolved_distance(walls, w, x, y, z):
    """Distance [m] from the revolved segment ``w`` to (x, y, z) and the unit normal from the
    segment's closest point towards the point."""
    px = walls[w, W_P]
    py = walls[w, W_P + 1]
    pz = walls[w, W_P + 2]
    ax = walls[w, W_A]
    ay = walls[w, W_A + 1]
    az = walls[w, W_A + 2]
    dx = x - px
    dy = y - py
    dz = z - pz
    # meridian coordinates of the point
    s = dx * ax + dy * ay + dz * az
    qx = dx - s * ax
    qy = dy - s * ay
    qz = dz - s * az
    rho = math.sqrt(qx * qx + qy * qy + qz * qz)
    if rho > 0.0:
        ex = qx / rho
        ey = qy / rho
        ez = qz / rho
    else:
        # on the axis: any radial direction serves; pick one normal to the axis
        if abs(ax) < 0.9:
            ex, ey, ez = 0.0, -az, ay
        else:
            ex, ey, ez = -az, 0.0, ax
        nrm = math.sqrt(ex * ex + ey * ey + ez * ez)
        ex /= nrm
        ey /= nrm
        ez /= nrm
    s0 = walls[w, W_S0]
    r0 = walls[w, W_R0]
    ls = walls[w, W_S1] - s0
    lr = walls[w, W_R1] - r0
    t = ((s - s0) * ls + (rho - r0) * lr) / (ls * ls + lr * lr)
    t = min(max(t, 0.0), 1.0)
    ds = s - (s0 + t * ls)
    dr = rho - (r0 + t * lr)
    dist = math.sqrt(ds * ds + dr * dr)
    if dist > 0.0:
        return (
            dist,
            (ds * ax + dr * ex) / dist,
            (ds * ay + dr * ey) / dist,
            (ds * az + dr * ez) / dist,
        )
    # centre exactly on the surface: use the segment's own normal (-lr, ls)
    ln = math.sqrt(ls * ls + lr * lr)
    ns = -lr / ln
    nr = ls / ln
    return 0.0, ns * ax + nr * ex, ns * ay + nr * ey, ns * az + nr * ez
