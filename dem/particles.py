"""Particle state as flat float64 arrays (spheres only), and seeded insertion from a PSD."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from .errors import DemInputError

if TYPE_CHECKING:
    from .materials import MaterialSet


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
        masses and inertias follow from each material's density.

        Every array is checked (:meth:`check`): shapes, finite values, radii > 0 and material
        ids in range; a failure raises :class:`DemInputError` naming the array and the first
        bad index."""
        from .materials import MaterialSet

        if not isinstance(materials, MaterialSet):
            raise DemInputError("materials must be a dem.MaterialSet")
        x = _array(x, "x", (-1, 3))
        n = x.shape[0]
        r = _array(r, "r", (n,))
        mat = _ids(mat, "mat", n)
        v = np.zeros((n, 3)) if v is None else _array(v, "v", (n, 3))
        w = np.zeros((n, 3)) if w is None else _array(w, "w", (n, 3))
        ids = np.arange(n, dtype=np.int64) if ids is None else _ids(ids, "ids", n, False)
        for name, arr in (("x", x), ("r", r), ("v", v), ("w", w)):
            _check_finite(arr, name)
        _check_positive(r, "r", "radii must be > 0 [m]")
        materials.check_ids(mat)
        rho = np.array([materials.materials[k].density for k in mat]) if n else np.zeros(0)
        m = rho * 4.0 / 3.0 * np.pi * r**3
        inertia = 0.4 * m * r**2
        return cls(x, v.copy(), w.copy(), r, m, inertia, mat, ids)

    def check(self, materials: MaterialSet | None = None) -> Particles:
        """Raise :class:`DemInputError` unless the state is usable: consistent shapes,
        finite positions, velocities, angular velocities, radii, masses and inertias,
        positive radii, masses and inertias, and (with ``materials``) material ids in
        range. The message names the array and the first bad index."""
        n = np.shape(self.x)[0] if np.ndim(self.x) == 2 else -1
        if n < 0 or np.shape(self.x) != (n, 3):
            raise DemInputError(f"particles: x must have shape (N, 3), got {np.shape(self.x)}")
        for name in FIELDS:
            arr = getattr(self, name)
            want = (n, 3) if name in ("x", "v", "w") else (n,)
            if np.shape(arr) != want:
                raise DemInputError(
                    f"particles: {name} has shape {np.shape(arr)}, expected "
                    f"{want} for {n} particles"
                )
        for name in ("x", "v", "w", "r", "m", "inertia"):
            _check_finite(getattr(self, name), name)
        _check_positive(self.r, "r", "radii must be > 0 [m]")
        _check_positive(self.m, "m", "masses must be > 0 [kg]")
        _check_positive(self.inertia, "inertia", "moments of inertia must be > 0 [kg m^2]")
        if materials is not None:
            materials.check_ids(self.mat)
        return self

    @property
    def n(self):
        return self.x.shape[0]

    def take(self, index: np.ndarray) -> Particles:
        """The particles at ``index`` (boolean mask or integer array), as new arrays."""
        return Particles(*(np.ascontiguousarray(getattr(self, f)[index]) for f in FIELDS))

    def concat(self, other: Particles) -> Particles:
        """These particles followed by ``other``'s."""
        return Particles(
            *(
                np.ascontiguousarray(np.concatenate([getattr(self, f), getattr(other, f)]))
                for f in FIELDS
            )
        )

    def kinetic_energy(self) -> float:
        """Translational + rotational kinetic energy [J]."""
        return 0.5 * float(
            np.sum(self.m * np.sum(self.v**2, axis=1))
            + np.sum(self.inertia * np.sum(self.w**2, axis=1))
        )


FIELDS = ("x", "v", "w", "r", "m", "inertia", "mat", "ids")

_UNITS = {"x": "m", "v": "m/s", "w": "rad/s", "r": "m", "m": "kg", "inertia": "kg m^2"}


def _array(value, name, shape):
    """``value`` as a contiguous float array of ``shape`` (-1: any length), or a
    :class:`DemInputError` naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise DemInputError(f"particles: {name} must be numbers, got {value!r:.60}") from None
    try:
        arr = arr.reshape(shape)
    except ValueError:
        want = "(N, 3)" if shape == (-1, 3) else str(shape)
        raise DemInputError(
            f"particles: {name} has shape {np.shape(value)}, expected {want}"
        ) from None
    return np.ascontiguousarray(arr)


def _ids(value, name, n, broadcast=True):
    """Integer ids of length ``n`` (a scalar is broadcast); refuses non-integral values."""
    arr = np.asarray(value)
    if arr.dtype == bool or not (
        np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)
    ):
        raise DemInputError(f"particles: {name} must be integers, got {value!r:.60}")
    if np.issubdtype(arr.dtype, np.floating):
        bad = np.flatnonzero(~np.isfinite(arr) | (arr != np.round(arr)))
        if bad.size:
            raise DemInputError(
                f"particles: {name}[{int(bad[0])}] = {float(arr.flat[bad[0]])!r} is not an integer"
            )
    try:
        arr = np.broadcast_to(arr, (n,)) if broadcast else arr.reshape(n)
    except ValueError:
        raise DemInputError(f"particles: {name} has shape {arr.shape}, expected ({n},)") from None
    return np.ascontiguousarray(arr, dtype=np.int64).copy()


def _check_finite(arr, name):
    bad = ~np.isfinite(arr)
    if bad.any():
        k = int(np.argwhere(bad)[0][0])
        value = arr[k].tolist()
        raise DemInputError(
            f"particles: {name}[{k}] = {value} [{_UNITS.get(name, '')}] is not finite (first bad "
            f"index {k}); every particle's {name} must be finite"
        )


def _check_positive(arr, name, rule):
    bad = ~(arr > 0)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise DemInputError(f"particles: {name}[{k}] = {float(arr[k])!r} is out of range: {rule}")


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
                            dd = (
                                (p[0] - px[q, 0]) ** 2
                                + (p[1] - px[q, 1]) ** 2
                                + (p[2] - px[q, 2]) ** 2
                            )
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
    return px[old_r.size : old_r.size + placed].copy(), placed


def insert_random(
    lo: np.ndarray | Sequence[float],
    hi: np.ndarray | Sequence[float],
    diameters: np.ndarray | Sequence[float],
    rng: np.random.Generator,
    existing_x: np.ndarray | None = None,
    existing_r: np.ndarray | None = None,
    gap: float = 0.0,
    cylinder: bool = False,
    max_tries: int = 2000,
    require_all: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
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
    seed = int(rng.integers(0, 2**31 - 1))
    x, placed = _place(lo, hi, r, ox, orr, float(gap), bool(cylinder), int(max_tries), seed)
    if require_all and placed < r.size:
        raise DemInputError(
            f"insertion region {lo}..{hi} [m] holds only {placed} of {r.size} particles; "
            "enlarge the region or insert fewer"
        )
    return x, r[:placed].copy()
