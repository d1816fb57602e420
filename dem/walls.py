"""Walls: an infinite plane and the revolved-segment family (disc, cylinder, cone/funnel).

Each wall has a material (a name in the scene's :class:`~dem.materials.MaterialSet`) and is
packed into one row of the kernels' wall table. Sizes in metres.
"""

from dataclasses import dataclass

import numpy as np

from .errors import DemInputError
from .kernels import ids


def _unit(v, name):
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    if v.shape != (3,) or not np.isfinite(n) or n == 0.0:
        raise DemInputError(f"{name} must be a non-zero 3-vector, got {v!r}")
    return v / n


def _positive(value, name):
    if not value > 0.0:
        raise DemInputError(f"{name} = {value!r} must be > 0 [m]")
    return float(value)


@dataclass(frozen=True)
class Plane:
    """Infinite one-sided plane through ``point`` with unit ``normal`` pointing into the
    domain (particles behind it are pushed out)."""

    point: tuple
    normal: tuple
    material: str

    kind = ids.WALL_PLANE

    def row(self, mat_id):
        r = np.zeros(ids.NWALL)
        r[ids.W_KIND] = ids.WALL_PLANE
        r[ids.W_MAT] = mat_id
        r[ids.W_P:ids.W_P + 3] = self.point
        r[ids.W_A:ids.W_A + 3] = _unit(self.normal, "Plane.normal")
        return r


@dataclass(frozen=True)
class _Revolved:
    """A segment (s0, r0)-(s1, r1) in the meridian half-plane of the axis through ``centre``
    along ``axis`` (s: axial coordinate from ``centre``, r: radius), revolved about the axis."""

    kind = ids.WALL_REVOLVED

    def segment(self):
        raise NotImplementedError

    def row(self, mat_id):
        s0, r0, s1, r1 = self.segment()
        r = np.zeros(ids.NWALL)
        r[ids.W_KIND] = ids.WALL_REVOLVED
        r[ids.W_MAT] = mat_id
        r[ids.W_P:ids.W_P + 3] = self.centre
        r[ids.W_A:ids.W_A + 3] = _unit(self.axis, f"{type(self).__name__}.axis")
        r[ids.W_S0:ids.W_S0 + 4] = (s0, r0, s1, r1)
        return r


@dataclass(frozen=True)
class Disc(_Revolved):
    """Finite flat disc (the table of the angle-of-repose test), both faces and its rim."""

    centre: tuple
    radius: float
    material: str
    axis: tuple = (0.0, 0.0, 1.0)

    def segment(self):
        return 0.0, 0.0, 0.0, _positive(self.radius, "Disc.radius")


@dataclass(frozen=True)
class Cylinder(_Revolved):
    """Cylindrical shell of ``radius`` from the ``centre`` plane up to ``height`` along the
    axis (the cup wall); contacted inside, outside and at the rims."""

    centre: tuple
    radius: float
    height: float
    material: str
    axis: tuple = (0.0, 0.0, 1.0)

    def segment(self):
        r = _positive(self.radius, "Cylinder.radius")
        return 0.0, r, _positive(self.height, "Cylinder.height"), r


@dataclass(frozen=True)
class Cone(_Revolved):
    """Conical shell (a funnel or hopper): radius ``bottom_radius`` at the ``centre`` plane
    (the orifice), ``top_radius`` at ``height`` along the axis."""

    centre: tuple
    bottom_radius: float
    top_radius: float
    height: float
    material: str
    axis: tuple = (0.0, 0.0, 1.0)

    def segment(self):
        if self.bottom_radius < 0 or self.top_radius < 0 or (
                self.bottom_radius == self.top_radius == 0):
            raise DemInputError("Cone radii must be >= 0 and not both 0")
        return 0.0, float(self.bottom_radius), _positive(self.height, "Cone.height"), float(
            self.top_radius)


def wall_table(walls, materials):
    """Pack walls into the kernels' (n_walls, NWALL) table; returns (table, kind mask)."""
    rows = [w.row(materials.index(w.material)) for w in walls]
    table = np.array(rows) if rows else np.zeros((0, ids.NWALL))
    mask = 0
    for w in walls:
        mask |= w.kind
    return table, mask


def wall_from_dict(d):
    """Rebuild a wall from ``{"type": name, **fields}`` (checkpoints)."""
    kinds = {"Plane": Plane, "Disc": Disc, "Cylinder": Cylinder, "Cone": Cone}
    d = dict(d)
    cls = kinds[d.pop("type")]
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


def wall_to_dict(w):
    return {"type": type(w).__name__, **{k: (list(v) if isinstance(v, tuple) else v)
                                         for k, v in w.__dict__.items()}}
