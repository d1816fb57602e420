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


#: particles slower than this [m/s] count as resting in :func:`spin_noise`
RESTING = 1e-3


def spin_noise(sim, steps: int, samples: int = 20) -> dict:
    """Run ``steps`` more steps of a settled bed and return, over ``samples`` evenly spaced
    snapshots and the particles resting in each (speed < :data:`RESTING`), the rms angular
    velocity [rad/s], its median, the rms rolling speed |w| r [m/s], the rms speed [m/s],
    the mean fraction of particles resting and the fraction of the resting ones that spin
    (|w| r above :data:`RESTING`: turning in place, e.g. about a contact normal)."""
    w2, wr2, v2, share, med, spin = [], [], [], [], [], []
    chunk = max(1, steps // samples)
    for _ in range(samples):
        sim.run(chunk, chunk=chunk)
        p = sim.particles
        v = np.sum(p.v**2, axis=1)
        rest = v < RESTING**2
        share.append(float(rest.mean()))
        if not rest.any():
            continue
        w = np.sum(p.w[rest] ** 2, axis=1)
        med.append(float(np.sqrt(np.median(w))))
        spin.append(float(np.mean(w * p.r[rest] ** 2 > RESTING**2)))
        w2.append(float(np.mean(w)))
        wr2.append(float(np.mean(w * p.r[rest] ** 2)))
        v2.append(float(np.mean(v[rest])))
    nan = float("nan")
    return dict(
        spin_rms_rad_s=float(np.sqrt(np.mean(w2))) if w2 else nan,
        rolling_speed_rms_m_s=float(np.sqrt(np.mean(wr2))) if wr2 else nan,
        speed_rms_m_s=float(np.sqrt(np.mean(v2))) if v2 else nan,
        resting_share=float(np.mean(share)),
        spin_median_rad_s=float(np.mean(med)) if med else nan,
        spinning_share=float(np.mean(spin)) if spin else nan,
    )
