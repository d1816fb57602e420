"""The thresholds of freezing: particles at rest are not integrated (``docs/dem_engine.md``,
"Freezing"; the kernels are in :mod:`dem.kernels.freeze`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .errors import DemInputError
from .units import check_range


@dataclass(frozen=True)
class Freezing:
    """When a particle freezes and when it wakes; ``Simulation(freeze=Freezing())``.

    Parameters
    ----------
    speed : float
        Freeze speed [m/s]: a particle is *calm* while its speed and its rim speed
        ``|omega| r`` are both below it (default 1e-3) and its net force is at most
        ``wake_force`` of its weight.
    steps : int
        A particle freezes after ``steps`` calm steps [steps] (default 1000) when no
        particle within the skin of it is not calm.
    wake_force : float
        Fraction of its weight [-] (default 3): a frozen particle wakes when its net
        force differs from its net force at freezing by more (with zero gravity: by
        anything).
    """

    speed: float = 1e-3
    steps: int = 1000
    wake_force: float = 3.0

    def __post_init__(self):
        check_range(self.speed, "freeze speed [m/s]", 0.0, low_open=True)
        if (
            isinstance(self.steps, bool)
            or not isinstance(self.steps, (int, np.integer))
            or not 1 <= self.steps <= 10**9
        ):
            raise DemInputError(
                f"freeze steps = {self.steps!r} must be an integer in 1..1e9 [steps]"
            )
        check_range(self.wake_force, "freeze wake_force [-]", 0.0, low_open=True)

    def table(self, skin: float, gravity: float) -> np.ndarray:
        """The kernels' parameter array (:mod:`dem.kernels.freeze`, ``F_*``) for a skin [m]
        and |g| [m/s^2]."""
        return np.array([self.speed, self.wake_force, skin, float(self.steps), gravity])

    def to_dict(self) -> dict:
        return asdict(self)
