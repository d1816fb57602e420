"""The thresholds of freezing: particles at rest are not integrated (``docs/dem_engine.md``,
"Freezing"; the kernels are in :mod:`dem.kernels.freeze`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .errors import DemInputError
from .units import check_range


def _steps(value, name, high):
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, np.integer))
        or not 1 <= value <= high
    ):
        raise DemInputError(f"freeze {name} = {value!r} must be an integer in 1..{high:g} [steps]")


@dataclass(frozen=True)
class Freezing:
    """When a particle freezes and when it wakes; ``Simulation(freeze=Freezing())``.

    Two thresholds on each side (hysteresis), so that a particle near the limit does not
    flip between frozen and active: it freezes only near rest and force balance, and wakes
    only on a clearly larger disturbance.

    Parameters
    ----------
    speed : float
        Freeze speed [m/s] (default 1e-3): a particle is *calm* while its speed and its
        rim speed ``|omega| r`` are both below it and its net force is at most ``force``
        of its weight.
    steps : int
        A particle freezes after ``steps`` calm steps [steps] (default 1000) when no
        particle within the skin of it is not calm.
    wake_force : float
        Fraction of its weight [-] (default 3): a frozen particle wakes when its net
        force differs from its net force at freezing by more (with zero gravity: by
        anything).
    force : float
        Fraction of its weight [-] (default 0.3): the largest net force of a calm
        particle. It is also the largest force a frozen particle holds without acting on
        it (released when it wakes). At most ``wake_force``.
    wake_speed : float or None
        Speed [m/s] (default None: 5 ``speed``; at least ``speed``): a particle at least
        this fast, or with a rim speed at least this, wakes every frozen particle within
        the skin.
    every : int
        Steps between two freeze passes [steps] (default 10); calm steps are counted
        every step, and wakes are applied every step.
    """

    speed: float = 1e-3
    steps: int = 1000
    wake_force: float = 3.0
    force: float = 0.3
    wake_speed: float | None = None
    every: int = 10

    def __post_init__(self):
        check_range(self.speed, "freeze speed [m/s]", 0.0, low_open=True)
        _steps(self.steps, "steps", 10**9)
        _steps(self.every, "every", 10**6)
        check_range(self.wake_force, "freeze wake_force [-]", 0.0, low_open=True)
        check_range(self.force, "freeze force [-]", 0.0, self.wake_force, low_open=True)
        if self.wake_speed is None:
            object.__setattr__(self, "wake_speed", 5.0 * float(self.speed))
        check_range(self.wake_speed, "freeze wake_speed [m/s]", self.speed)

    def table(self, skin: float, gravity: float) -> np.ndarray:
        """The kernels' parameter array (:mod:`dem.kernels.freeze`, ``F_*``) for a skin [m]
        and |g| [m/s^2]."""
        return np.array(
            [
                self.speed,
                self.wake_force,
                skin,
                float(self.steps),
                gravity,
                self.force,
                self.wake_speed,
                float(self.every),
            ]
        )

    def to_dict(self) -> dict:
        return asdict(self)
