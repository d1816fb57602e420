"""Initial packings: sequential ballistic deposition of polydisperse spheres onto a floor.

Units: SI throughout (lengths in metres).
"""

import numpy as np
from numba import njit

from .errors import DemInputError


@njit(cache=True)
def _deposit(r, order, u, width, depth, gap):
    """Drop the spheres ``order[0], order[1], ...``; candidate ``c`` of the k-th sphere is at
    (r + u[k, c, 0] (width - 2r), r + u[k, c, 1] (depth - 2r)). Returns positions by index."""
    n = r.shape[0]
    ncand = u.shape[1]
    pos = np.zeros((n, 3))
    cell = 2.0 * r.max() + gap  # any sphere a new one can touch is in the 3 x 3 columns
    nx = max(1, int(width // cell))
    ny = max(1, int(depth // cell))
    csx = width / nx
    csy = depth / ny
    head = np.full(nx * ny, -1, dtype=np.int64)  # linked list of placed spheres per column
    nxt = np.full(n, -1, dtype=np.int64)
    for k in range(n):
        i = order[k]
        ri = r[i]
        best_z = np.inf
        best_x = 0.0
        best_y = 0.0
        for c in range(ncand):
            x = ri + u[k, c, 0] * (width - 2.0 * ri)
            y = ri + u[k, c, 1] * (depth - 2.0 * ri)
            cx = min(max(int(x / csx), 0), nx - 1)
            cy = min(max(int(y / csy), 0), ny - 1)
            z = ri  # resting on the floor
            for gx in range(max(cx - 1, 0), min(cx + 2, nx)):
                for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
                    j = head[gx * ny + gy]
                    while j >= 0:
                        rs = r[j] + ri + gap
                        dx = pos[j, 0] - x
                        dy = pos[j, 1] - y
                        dxy2 = dx * dx + dy * dy
                        if dxy2 < rs * rs:
                            zj = pos[j, 2] + np.sqrt(rs * rs - dxy2)
                            if zj > z:
                                z = zj
                        j = nxt[j]
                    if z >= best_z:  # this candidate cannot win any more
                        break
                if z >= best_z:
                    break
            if z < best_z:
                best_z = z
                best_x = x
                best_y = y
        pos[i, 0] = best_x
        pos[i, 1] = best_y
        pos[i, 2] = best_z
        col = min(int(best_x / csx), nx - 1) * ny + min(int(best_y / csy), ny - 1)
        nxt[i] = head[col]
        head[col] = i
    return pos


def deposit(radii, width, rng, candidates=24, gap=1e-9, depth=None):
    """Sequential ballistic deposition of spheres into an open-topped box.

    The spheres are dropped one at a time, in a random order. For each, ``candidates``
    random (x, y) positions are drawn uniformly with the sphere inside the footprint; at
    each the sphere falls vertically until it touches the floor (z = r) or an already placed
    sphere (then it stops with its surface ``gap`` from that sphere's); it is kept at the
    candidate where it stops lowest. Nothing overlaps (every pair of surfaces is at least
    ``gap`` apart, floor contacts excepted), but nothing is mechanically stable either: the
    result is a loose, nearly touching packing that settles in a few thousand steps.

    Parameters
    ----------
    radii : (n,) array
        Sphere radii [m], > 0.
    width : float
        Footprint size along x [m]: centres lie in [r, width - r].
    rng : numpy.random.Generator or int
        Random source (an int is a seed); the result is a deterministic function of it.
    candidates : int
        Drop positions tried per sphere (more gives a denser, flatter bed).
    gap : float
        Surface separation [m] at which a falling sphere stops on another (>= 0).
    depth : float, optional
        Footprint size along y [m]; default ``width``.

    Returns
    -------
    (n, 3) array of centre positions [m], in the order of ``radii``; the floor is z = 0.
    """
    r = np.ascontiguousarray(radii, dtype=float).reshape(-1)
    width = float(width)
    depth = width if depth is None else float(depth)
    if r.size and not np.all(r > 0):
        raise DemInputError(f"radii must be > 0 [m]; got min(r) = {float(r.min())!r}")
    if int(candidates) < 1:
        raise DemInputError(f"candidates = {candidates!r} must be >= 1")
    if not gap >= 0:
        raise DemInputError(f"gap = {gap!r} must be >= 0 [m]")
    if r.size and not (2.0 * r.max() <= width and 2.0 * r.max() <= depth):
        raise DemInputError(
            f"footprint {width!r} x {depth!r} m is narrower than the largest sphere "
            f"(d = {2.0 * float(r.max())!r} m)"
        )
    if r.size == 0:
        return np.zeros((0, 3))
    rng = np.random.default_rng(rng)
    order = rng.permutation(r.size).astype(np.int64)
    u = rng.random((r.size, int(candidates), 2))
    return _deposit(r, order, u, width, depth, float(gap))
