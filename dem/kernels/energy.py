"""Conservative (Hertz) potential energy and forces, for diagnostics and the energy guard."""

import math

import numpy as np
from numba import njit, prange

from .ids import P_ESTAR, PARALLEL, W_KIND, W_MAT, WALL_PLANE
from .neighbours import build_pairs
from .walls import plane_distance, revolved_distance


@njit(cache=True, inline="always")
def pair_gap(x, r, i, j):
    """The centre offset x_i - x_j (d0, d1, d2) [m], the distance, the overlap
    r_i + r_j - distance [m] and the reduced radius r* [m] of the pair (i, j)."""
    d0 = x[i, 0] - x[j, 0]
    d1 = x[i, 1] - x[j, 1]
    d2 = x[i, 2] - x[j, 2]
    dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    return d0, d1, d2, dist, r[i] + r[j] - dist, r[i] * r[j] / (r[i] + r[j])


@njit(cache=True, parallel=PARALLEL)
def potential_and_forces(x, r, params, mat, walls, reach, lo, cell, dims):
    """Hertz elastic energy 8/15 E* sqrt(r*) delta^(5/2) [J] summed over particle pairs and
    wall contacts, and the Hertz normal force on each particle [N] (no history touched)."""
    n = x.shape[0]
    row, pj = build_pairs(x, r, reach, lo, cell, dims)
    f = np.zeros((n, 3))
    epart = np.zeros(n)
    for i in prange(n):
        e = 0.0
        # each pair's energy is counted once, by its first member; forces follow serially
        for k in range(row[i], row[i + 1]):
            j = pj[k]
            d0, d1, d2, dist, delta, rs = pair_gap(x, r, i, j)
            if delta > 0.0:
                e += 8.0 / 15.0 * params[mat[i], mat[j], P_ESTAR] * math.sqrt(rs) * delta**2.5
        for wi in range(walls.shape[0]):
            if walls[wi, W_KIND] == WALL_PLANE:
                dist, nx, ny, nz = plane_distance(walls, wi, x[i, 0], x[i, 1], x[i, 2])
            else:
                dist, nx, ny, nz = revolved_distance(walls, wi, x[i, 0], x[i, 1], x[i, 2])
            delta = r[i] - dist
            if delta > 0.0:
                es = params[mat[i], int(walls[wi, W_MAT]), P_ESTAR]
                e += 8.0 / 15.0 * es * math.sqrt(r[i]) * delta**2.5
                fn = 4.0 / 3.0 * es * math.sqrt(r[i]) * delta**1.5
                f[i, 0] += fn * nx
                f[i, 1] += fn * ny
                f[i, 2] += fn * nz
        epart[i] = e
    # pair forces, serially (diagnostic path)
    for i in range(n):
        for k in range(row[i], row[i + 1]):
            j = pj[k]
            d0, d1, d2, dist, delta, rs = pair_gap(x, r, i, j)
            if delta > 0.0:
                fn = 4.0 / 3.0 * params[mat[i], mat[j], P_ESTAR] * math.sqrt(rs) * delta**1.5
                f[i, 0] += fn * d0 / dist
                f[i, 1] += fn * d1 / dist
                f[i, 2] += fn * d2 / dist
                f[j, 0] -= fn * d0 / dist
                f[j, 1] -= fn * d1 / dist
                f[j, 2] -= fn * d2 / dist
    return epart.sum(), f
