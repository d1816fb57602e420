"""The feeder of both scenes: a DEM "particle factory" that creates powder from a PSD in a
vertical cylinder region at a mass rate."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..particles import Particles, insert_random
from ..psd import LogNormalPSD
from ..simulation import Simulation


@dataclass
class Feeder:
    """Inserts particles from a PSD into a vertical cylinder region at a mass rate.

    centre : (x, y) of the region's axis [m]; radius [m]; z0, z1 : its height range [m];
    rate : mass per simulated second [kg/s]; speed : least initial downward speed [m/s];
    fill : solid fraction of the stream leaving the region. The particles start at
    :meth:`exit_speed`, fast enough for ``rate`` to pass the region's cross-section at
    ``fill`` (random insertion reaches about 0.3), so the region never clogs.
    """

    centre: tuple
    radius: float
    z0: float
    z1: float
    rate: float
    speed: float = 0.0
    fill: float = 0.2

    def exit_speed(self, density: float) -> float:
        """Initial downward speed [m/s] of the inserted particles (solid ``density`` kg/m^3)."""
        return max(self.speed, self.rate / (self.fill * density * math.pi * self.radius**2))

    @staticmethod
    def mean_particle_mass(sim: Simulation, psd: LogNormalPSD, mat_id: int = 0) -> float:
        """Mean particle mass [kg] of the PSD: a budget below it is complete."""
        return sim.materials.materials[mat_id].density * psd.mean_volume()

    def feed(
        self,
        sim: Simulation,
        state: dict,
        rng: np.random.Generator,
        psd: LogNormalPSD,
        dt_feed: float,
        mat_id: int = 0,
        budget: float = np.inf,
    ) -> float:
        """Insert about ``rate * dt_feed`` kg where there is room, at most ``budget`` kg in
        all (counting what waits); returns the mass inserted [kg].

        Diameters are drawn from the PSD into a queue (``state["feed_pending"]``); those that
        find no room wait for the next call. The inserted sizes thus follow the PSD however
        crowded the region is: keeping only what fits of each draw would favour the large
        particles, which random insertion places first."""
        rho = sim.materials.materials[mat_id].density
        mean_mass = rho * psd.mean_volume()
        pending = np.asarray(state.get("feed_pending", []), dtype=float)
        credit = state.get("feed_credit", 0.0) + self.rate * dt_feed
        room = budget - rho * math.pi / 6.0 * float(np.sum(pending**3))
        n = max(0, int(min(credit, room) / mean_mass))
        state["feed_credit"] = min(credit - n * mean_mass, mean_mass)
        d = np.sort(np.concatenate([pending, psd.sample(n, rng)]))[::-1]
        if d.size == 0:
            state["feed_pending"] = []
            return 0.0
        lo = (self.centre[0] - self.radius, self.centre[1] - self.radius, self.z0)
        hi = (self.centre[0] + self.radius, self.centre[1] + self.radius, self.z1)
        near = (
            np.abs(sim.p.x[:, 2] - 0.5 * (self.z0 + self.z1))
            < 0.5 * (self.z1 - self.z0) + 2 * psd.d_max
        )
        x, r = insert_random(
            lo,
            hi,
            d,
            rng,
            sim.p.x[near],
            sim.p.r[near],
            cylinder=True,
            max_tries=200,
            require_all=False,
        )
        if len(r):
            v = np.zeros((len(r), 3))
            v[:, 2] = -self.exit_speed(rho)
            sim.add(Particles.spheres(x, r, mat_id, sim.materials, v=v))
        # insert_random places the largest first and stops at the first that finds no room
        state["feed_pending"] = d[len(r) :].tolist()
        return float(np.sum(rho * 4.0 / 3.0 * math.pi * r**3))

    @staticmethod
    def pending_mass(sim: Simulation, state: dict, mat_id: int = 0) -> float:
        """Mass [kg] of the drawn particles still waiting for room."""
        rho = sim.materials.materials[mat_id].density
        return rho * math.pi / 6.0 * float(np.sum(np.asarray(state.get("feed_pending", [])) ** 3))
