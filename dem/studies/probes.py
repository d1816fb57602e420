"""Measurements taken between chunks of a run: the largest overlap, the energy account and
the angular-velocity noise of a resting bed. SI units (J, m, rad/s)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..walls import Plane


def max_overlap_ratio(sim) -> float:
    """Largest overlap / smaller radius over every particle pair and every plane wall
    (0 when nothing touches)."""
    p = sim.particles
    worst = 0.0
    if p.n >= 2:
        pairs = cKDTree(p.x).query_pairs(2.0 * float(p.r.max()), output_type="ndarray")
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            d = np.sqrt(np.sum((p.x[i] - p.x[j]) ** 2, axis=1))
            worst = float(np.max((p.r[i] + p.r[j] - d) / np.minimum(p.r[i], p.r[j])))
    for wall in sim.walls:
        if isinstance(wall, Plane) and p.n:
            n = np.asarray(wall.normal, float)
            n = n / np.linalg.norm(n)
            gap = (p.x - np.asarray(wall.point, float)) @ n
            worst = max(worst, float(np.max((p.r - gap) / p.r)))
    return max(worst, 0.0)


class EnergyLog:
    """The energy account of a run from :meth:`dem.Simulation.energy` [J].

    ``work_in``: the energy given to motion, E_total(start) - (gravitational + elastic)(now);
    ``kinetic``: translational + rotational now; ``dissipated``: work_in - kinetic, i.e.
    E_total(start) - E_total(now); ``growth``: the largest rise of E_total above its running
    minimum (energy the integration created; for JKR contacts it also holds the surface energy
    released, which :meth:`~dem.Simulation.energy` does not count)."""

    def __init__(self, sim):
        e = sim.energy()
        self.start = e["total"]
        self.low = e["total"]
        self.growth = 0.0
        self.last = e

    def sample(self, sim) -> None:
        e = sim.energy()
        self.low = min(self.low, e["total"])
        self.growth = max(self.growth, e["total"] - self.low)
        self.last = e

    def account(self) -> dict:
        e = self.last
        work_in = self.start - e["gravitational"] - e["elastic"]
        kinetic = e["kinetic"] + e["rotational"]
        return dict(
            work_in_J=work_in,
            dissipated_J=work_in - kinetic,
            kinetic_end_J=kinetic,
            energy_growth_J=self.growth,
            energy_residual=self.growth / work_in if work_in > 0 else float("nan"),
        )


def spin_noise(sim, steps: int, samples: int = 20) -> dict:
    """Run ``steps`` more steps of a resting bed and return the rms angular velocity
    [rad/s], its rolling speed rms(|w| r) [m/s] and the rms translational speed [m/s] over
    ``samples`` evenly spaced snapshots."""
    w2, wr2, v2 = [], [], []
    chunk = max(1, steps // samples)
    for _ in range(samples):
        sim.run(chunk, chunk=chunk)
        p = sim.particles
        w = np.sum(p.w**2, axis=1)
        w2.append(float(np.mean(w)))
        wr2.append(float(np.mean(w * p.r**2)))
        v2.append(float(np.mean(np.sum(p.v**2, axis=1))))
    return dict(
        spin_rms_rad_s=float(np.sqrt(np.mean(w2))),
        rolling_speed_rms_m_s=float(np.sqrt(np.mean(wr2))),
        speed_rms_m_s=float(np.sqrt(np.mean(v2))),
    )
