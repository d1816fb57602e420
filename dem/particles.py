"""Particle state as flat float64 arrays (spheres only), and seeded insertion from a PSD."""

from dataclasses import dataclass

import numpy as np
from numba import njit

from .errors import DemInputError


@dataclass
class Particles:
    """State of N spheres (SI units).

    Attributes
    ----------
    x, v, w : ndarray (N, 3)
        Positions [m], velocities [m/s] (at the half step), angular velocities [rad/s].
    r, m, inertia : ndarray (N,)
        Radii [m], masses [kg], moments of inertia [kg m^2].
    mat : ndarray (N,)
        Material ids (int64) into the scene's :class:`~dem.materials.MaterialSet`.
    ids : ndarray (N,)
        Persistent integer ids (kept through deletions).
    """

    x: np.ndarray
    v: np.ndarray
    w: np.ndarray
    r: np.ndarray
    m: np.ndarray
    inertia: np.ndarray
    mat: np.ndarray
    ids: np.ndarray

    @classmethod
    def spheres(cls, x, r, mat, materials, v=None, w=None, ids=None):
        """Build solid spheres of radii ``r`` [m] at ``x`` [m] with material ids ``mat``;
        masses and inertias follow from each material's density."""
        x = np.ascontiguousarray(x, dtype=float).reshape(-1, 3)
        n = x.shape[0]
        r = np.ascontiguousarray(r, dtype=float).reshape(n)
        if n and not np.all(r > 0):
            raise DemInputError("radii must be > 0 [m]; got min(r) = %r" % float(r.min()))
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(r))):
            raise DemInputError("particle positions and radii must be finite")
        mat = np.broadcast_to(np.asarray(mat, dtype=np.int64), (n,)).copy()
        rho = np.array([materials.materials[k].density for k in mat]) if n else np.zeros(0)
        m = rho * 4.0 / 3.0 * np.pi * r ** 3
        inertia = 0.4 * m * r ** 2
        v = np.zeros((n, 3)) if v is None else np.ascontiguousarray(v, dtype=float).reshape(n, 3)
        w = np.zeros((n, 3)) if w is None else np.ascontiguousarray(w, dtype=float).reshape(n, 3)
        ids = np.arange(n, dtype=np.int64) if ids is None else np.asarray(ids, dtype=np.int64)
        return cls(x, v.copy(), w.copy(), r, m, inertia, mat, ids)

    @property
    def n(self):
        return self.x.shape[0]

    def take(self, index):
        """The particles at ``index`` (boolean mask or integer array), as new arrays."""
        return Particles(*(np.ascontiguousarray(getattr(self, f)[index]) for f in FIELDS))

    def concat(self, other):
        """These particles followed by ``other``'s."""
        return Particles(*(np.ascontiguousarray(np.concatenate([getattr(self, f),
                                                                getattr(other, f)]))
                           for f in FIELDS))

    def kinetic_energy(self):
        """Translational + rotational kinetic energy [J]."""
        return 0.5 * float(np.sum(self.m * np.sum(self.v ** 2, axis=1))
                           + np.sum(self.inertia * np.sum(self.w ** 2, axis=1)))


FIELDS = ("x", "v", "w", "r", "m", "inertia", "mat", "ids")


@njit(cache=True)
def _place(lo, hi, radii, old_x, old_r, gap, cylinder, max_tries, seed):
    """Random sequential addition of spheres of ``radii`` (largest first is best) in the box
    [lo, hi] (or the cylinder inscribed in it, axis z, when ``cylinder``), not overlapping the
    ``old`` spheres nor each other (surfaces at least ``gap`` apart). Returns positions and the
    number placed (placement stops at the first sphere that finds no room)."""
    np.random.seed(seed)
    rmax = max(radii.max(), old_r.max() if old_r.size else 0.0)
    cell = 2.0 * rmax + gap
    dims = np.empty(3, dtype=np.int64)
    for d in range(3):
        dims[d] = max(1, int(np.ceil((hi[d] - lo[d]) / cell)))
    ncell = dims[0] * dims[1] * dims[2]
    total = old_r.size + radii.size
    head = -np.ones(ncell, dtype=np.int64)
    nxt = -np.ones(total, dtype=np.int64)
    px = np.empty((total, 3))
    pr = np.empty(total)

    def cell_of(p):
        c = np.empty(3, dtype=np.int64)
        for d in range(3):
            c[d] = min(max(int((p[d] - lo[d]) / cell), 0), dims[d] - 1)
        return c

    count = 0
    for i in range(old_r.size):
        px[count] = old_x[i]
        pr[count] = old_r[i]
        c = cell_of(old_x[i])
        lin = (c[0] * dims[1] + c[1]) * dims[2] + c[2]
        nxt[count] = head[lin]
        head[lin] = count
        count += 1
    cx = 0.5 * (lo[0] + hi[0])
    cy = 0.5 * (lo[1] + hi[1])
    rc = 0.5 * min(hi[0] - lo[0], hi[1] - lo[1])
    placed = 0
    p = np.empty(3)
    for k in range(radii.size):
        rk = radii[k]
        ok = False
        for _ in range(max_tries):
            for d in range(3):
                p[d] = lo[d] + rk + np.random.random() * (hi[d] - lo[d] - 2 * rk)
            if cylinder:
                if (p[0] - cx) ** 2 + (p[1] - cy) ** 2 > (rc - rk) ** 2:
                    continue
            c = cell_of(p)
            ok = True
            for a in range(max(c[0] - 1, 0), min(c[0] + 2, dims[0])):
                for b in range(max(c[1] - 1, 0), min(c[1] + 2, dims[1])):
                    for e in range(max(c[2] - 1, 0), min(c[2] + 2, dims[2])):
                        q = head[(a * dims[1] + b) * dims[2] + e]
                        while q >= 0 and ok:
                            dd = ((p[0] - px[q, 0]) ** 2 + (p[1] - px[q, 1]) ** 2
                                  + (p[2] - px[q, 2]) ** 2)
                            if dd < (rk + pr[q] + gap) ** 2:
                                ok = False
                            q = nxt[q]
            if ok:
                break
        if not ok:
            break
        px[count] = p
        pr[count] = rk
        lin = (c[0] * dims[1] + c[1]) * dims[2] + c[2]
        nxt[count] = head[lin]
        head[lin] = count
        count += 1
        placed += 1
    return px[old_r.size:old_r.size + placed].copy(), placed


def insert_random(lo, hi, diameters, rng, existing_x=None, existing_r=None, gap=0.0,
                  cylinder=False, max_tries=2000, require_all=True):
    """Positions for spheres of ``diameters`` [m] placed at random, non-overlapping, in the
    box ``[lo, hi]`` [m] (or its inscribed z-cylinder), away from existing spheres.

    Larger spheres are placed first. Returns ``(x, r)`` of the placed spheres, in placement
    order. With ``require_all`` a region too small raises :class:`DemInputError`.
    """
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    r = np.sort(np.asarray(diameters, dtype=float) / 2.0)[::-1].copy()
    if np.any(hi - lo <= 2 * r.max(initial=0.0)):
        raise DemInputError(f"insertion region {lo}..{hi} [m] is smaller than a particle")
    ox = np.zeros((0, 3)) if existing_x is None else np.ascontiguousarray(existing_x, float)
    orr = np.zeros(0) if existing_r is None else np.ascontiguousarray(existing_r, float)
    seed = int(rng.integers(0, 2 ** 31 - 1))
    x, placed = _place(lo, hi, r, ox, orr, float(gap), bool(cylinder), int(max_tries), seed)
    if require_all and placed < r.size:
        raise DemInputError(
            f"insertion region {lo}..{hi} [m] holds only {placed} of {r.size} particles; "
            "enlarge the region or insert fewer")
    return x, r[:placed].copy()
