"""Walls: an infinite plane and the revolved-segment family (disc, cylinder, cone/funnel).

Each wall has a material (a name in the scene's :class:`~dem.materials.MaterialSet`) and is
packed into one row of the kernels' wall table. Sizes in metres.
"""

from dataclasses import dataclass

import numpy as np

from .errors import DemInputError
from .kernels import ids


def _unit(v, name):
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        a = np.full(1, np.nan)
    n = np.linalg.norm(a) if a.shape == (3,) else np.nan
    if not np.isfinite(n) or n == 0.0:
        raise DemInputError(f"{name} must be a finite non-zero 3-vector, got {v!r}")
    return a / n


def _positive(value, name):
    if isinstance(value, (bool, str)) or not _finite_number(value) or not value > 0.0:
        raise DemInputError(f"{name} = {value!r} must be a finite number > 0 [m]")
    return float(value)


def _finite_number(value):
    try:
        return bool(np.isfinite(float(value)))
    except (TypeError, ValueError):
        return False


def _point(v, name):
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != (3,) or not np.all(np.isfinite(a)):
        raise DemInputError(f"{name} must be a finite 3-vector [m], got {v!r}")


def _material(m, name):
    if not isinstance(m, str) or not m:
        raise DemInputError(f"{name}.material = {m!r} must be a material name (a string)")


@dataclass(frozen=True)
class Plane:
    """Infinite one-sided plane through ``point`` with unit ``normal`` pointing into the
    domain (particles behind it are pushed out)."""

    point: tuple
    normal: tuple
    material: str

    kind = ids.WALL_PLANE

    def __post_init__(self):
        _point(self.point, "Plane.point")
        _unit(self.normal, "Plane.normal")
        _material(self.material, "Plane")

    def row(self, mat_id: int) -> np.ndarray:
        r = np.zeros(ids.NWALL)
        r[ids.W_KIND] = ids.WALL_PLANE
        r[ids.W_MAT] = mat_id
        r[ids.W_P : ids.W_P + 3] = self.point
        r[ids.W_A : ids.W_A + 3] = _unit(self.normal, "Plane.normal")
        return r


@dataclass(frozen=True)
class _Revolved:
    """A segment (s0, r0)-(s1, r1) in the meridian half-plane of the axis through ``centre``
    along ``axis`` (s: axial coordinate from ``centre``, r: radius), revolved about the axis."""

    kind = ids.WALL_REVOLVED

    def segment(self) -> tuple[float, float, float, float]:
        raise NotImplementedError

    def row(self, mat_id: int) -> np.ndarray:
        s0, r0, s1, r1 = self.segment()
        r = np.zeros(ids.NWALL)
        r[ids.W_KIND] = ids.WALL_REVOLVED
        r[ids.W_MAT] = mat_id
        r[ids.W_P : ids.W_P + 3] = self.centre
        r[ids.W_A : ids.W_A + 3] = _unit(self.axis, f"{type(self).__name__}.axis")
        r[ids.W_S0 : ids.W_S0 + 4] = (s0, r0, s1, r1)
        return r


@dataclass(frozen=True)
class Disc(_Revolved):
    """Finite flat disc (the table of the angle-of-repose test), both faces and its rim."""

    centre: tuple
    radius: float
    material: str
    axis: tuple = (0.0, 0.0, 1.0)

    def __post_init__(self):
        _point(self.centre, "Disc.centre")
        _unit(self.axis, "Disc.axis")
        _material(self.material, "Disc")
        self.segment()

    def segment(self) -> tuple[float, float, float, float]:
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

    def __post_init__(self):
        _point(self.centre, "Cylinder.centre")
        _unit(self.axis, "Cylinder.axis")
        _material(self.material, "Cylinder")
        self.segment()

    def segment(self) -> tuple[float, float, float, float]:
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

    def __post_init__(self):
        _point(self.centre, "Cone.centre")
        _unit(self.axis, "Cone.axis")
        _material(self.material, "Cone")
        self.segment()

    def segment(self) -> tuple[float, float, float, float]:
        for name in ("bottom_radius", "top_radius"):
            value = getattr(self, name)
            if isinstance(value, (bool, str)) or not _finite_number(value) or value < 0:
                raise DemInputError(f"Cone.{name} = {value!r} must be a finite number >= 0 [m]")
        if self.bottom_radius == self.top_radius == 0:
            raise DemInputError(
                "Cone radii must be >= 0 and not both 0: bottom_radius = "
                "top_radius = 0 is a line, not a cone"
            )
        return (
            0.0,
            float(self.bottom_radius),
            _positive(self.height, "Cone.height"),
            float(self.top_radius),
        )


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
    kind = d.pop("type", None)
    if kind not in kinds:
        raise DemInputError(f"wall type {kind!r} is unknown; known: {', '.join(kinds)}")
    cls = kinds[kind]
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


def wall_to_dict(w):
    return {
        "type": type(w).__name__,
        **{k: (list(v) if isinstance(v, tuple) else v) for k, v in w.__dict__.items()},
    }
