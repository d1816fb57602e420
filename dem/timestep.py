"""Time-step helpers: the Rayleigh time (eq. 22), Hertz contact duration, and the step f T_r."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

from .errors import DemInputError
from .units import check_range

if TYPE_CHECKING:
    from .materials import Material


def rayleigh_time(r_min: float, material: Material) -> float:
    """Rayleigh time T_r = pi r_min sqrt(rho/G) / (0.163 nu + 0.8766) [s] (eq. 22).

    ``r_min`` [m] is the smallest radius in the scene (the PSD's lower cap / 2).
    """
    check_range(r_min, "r_min [m]", 0.0, low_open=True)
    if not all(hasattr(material, a) for a in ("poisson_ratio", "density", "shear_modulus")):
        raise DemInputError(f"material must be a dem.Material, got {type(material).__name__}")
    nu = material.poisson_ratio
    return (
        math.pi
        * r_min
        * math.sqrt(material.density / material.shear_modulus)
        / (0.163 * nu + 0.8766)
    )


def hertz_contact_time(r_star: float, m_star: float, e_star: float, v_impact: float) -> float:
    """Duration [s] of an elastic Hertz impact at normal speed ``v_impact`` [m/s]:
    2.868 (m*^2 / (r* E*^2 v))^(1/5), for F = 4/3 E* sqrt(r*) delta^(3/2)."""
    return 2.868 * (m_star**2 / (r_star * e_star**2 * v_impact)) ** 0.2


def hertz_peak_overlap(r_star: float, m_star: float, e_star: float, v_impact: float) -> float:
    """Largest overlap [m] of an elastic Hertz impact: (15 m* v^2 / (16 E* sqrt(r*)))^(2/5)."""
    return (15.0 * m_star * v_impact**2 / (16.0 * e_star * math.sqrt(r_star))) ** 0.4


def time_step(
    fraction: float,
    r_min: float,
    materials: Material | Sequence[Material],
    force: bool = False,
) -> float:
    """T_sim = f T_r [s] with T_r the smallest Rayleigh time among ``materials`` at ``r_min``.

    ``fraction`` f must satisfy 0 < f <= 1; larger values are refused unless ``force``.
    The paper finds the angle of repose invariant for f <= 0.4.
    """
    check_range(fraction, "dt_fraction f = T_sim/T_r", 0.0, low_open=True)
    if fraction > 1.0 and not force:
        raise DemInputError(
            f"dt_fraction f = T_sim/T_r = {fraction} > 1 is refused: allowed 0 < f <= 1 "
            "(the paper uses 0.4); pass force=True (CLI: --force) to run above the Rayleigh "
            "time anyway"
        )
    mats = list(materials) if isinstance(materials, (list, tuple)) else [materials]
    if not mats:
        raise DemInputError("materials: give at least one dem.Material for the time step")
    return fraction * min(rayleigh_time(r_min, m) for m in mats)
