"""The bulk-density virtual experiment (paper 3.2; docs/physics.md, "The virtual experiments").

A cup of diameter 1.95 mm and height 2.3 mm (6.5 % of the 25 cm^3 ISO 3923-1 cup) is filled
from above by a feeder over its opening until it overflows: until ``overfill`` times the mass
the cup would hold at random close packing has been fed, the mass below the rim has stopped
growing, or the pile over the cup has grown into the feeder. What spills over the rim falls
out of the scene. After settling, the cup is struck off at the rim: particles whose centres
lie above the rim plane are deleted, and rho_s = (solid mass below the rim plane, counting the
cut spheres as caps) / cup volume (:func:`dem.scenes.measure.cup_density`).

Phases (:meth:`BulkDensity.phase_list`), each step first deleting what spilled over the rim:

* ``pour``: the feeder inserts powder; done when the feed budget is spent, the pile reached
  the feeder, or the mass below the rim stopped growing ("cup full"), in this order of
  precedence; the reason is the record's ``feed_stop_reason``;
* ``settle``: done when every particle inside the cup is slower than ``settle_speed``;

then the cup is struck off and measured.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..simulation import Simulation
from ..units import check_range
from ..walls import Cylinder, Disc
from .config import SceneConfig, redefault, setting
from .feeder import Feeder
from .measure import FEEDER_BLOCKED, cup_density, cup_status
from .phases import DONE, Phase, Stop
from .scene import Scene


@dataclass
class BulkDensityConfig(SceneConfig):
    """Bulk-density inputs (sizes in m at scale 1, scaled by ``scale``).

    Attributes
    ----------
    cup_diameter, cup_height : float
        The paper's 1.95 mm and 2.3 mm.
    pour_height : float
        Height of the feeder region above the rim.
    feed_rate : float
        Feeder mass rate [kg/s] at scale 1 (scaled by scale^2.5).
    overfill : float
        Fed mass / (cup volume x 0.64 x solid density), > 1 to overflow: the most that is
        fed.
    growth_window : float
        The cup is full, and the pour stops, when the solid mass below its rim grew by less
        than ``growth_tol`` over this much simulated time [s].
    """

    cup_diameter: float = setting(1.95e-3, "cup diameter at scale 1", "m")
    cup_height: float = setting(2.3e-3, "cup height at scale 1", "m")
    pour_height: float = setting(0.5e-3, "height of the feeder region over the rim at scale 1", "m")
    feed_rate: float = setting(2e-4, "feeder mass rate at scale 1 (x scale^2.5)", "kg/s")
    overfill: float = setting(
        1.3, "feed at most this many times the cup's mass at random close packing (> 1)", "-"
    )
    growth_window: float = redefault(SceneConfig, "growth_window", 0.005)

    _positive = ("cup_diameter", "cup_height", "pour_height", "feed_rate")

    def validate(self) -> BulkDensityConfig:
        super().validate()
        check_range(self.overfill, "overfill", 1.0, low_open=True)
        return self


class BulkDensity(Scene):
    """Bulk density: a cup filled to overflowing, settled, struck off at the rim."""

    name = "bulk-density"

    def __init__(self, config: BulkDensityConfig):
        super().__init__(config)
        c = self.config
        self.cup_radius = 0.5 * c.cup_diameter * c.scale
        self.rim_z = c.cup_height * c.scale
        dmax = c.psd.d_max
        self.walls = (
            Disc((0.0, 0.0, 0.0), self.cup_radius, "wall"),
            Cylinder((0.0, 0.0, 0.0), self.cup_radius, self.rim_z, "wall"),
        )
        z0 = self.rim_z + dmax
        self.feeder = Feeder(
            (0.0, 0.0),
            0.8 * self.cup_radius,
            z0,
            z0 + max(c.pour_height * c.scale, 8 * dmax),
            c.scaled_feed_rate(),
            speed=0.0,
        )
        volume = math.pi * self.cup_radius**2 * self.rim_z
        self.feed_mass = c.overfill * 0.64 * volume * c.powder.material.density
        self.feed_budget = self.feed_mass

    def phase_list(self) -> list[Phase]:
        return [
            Phase(
                "pour",
                self.pour_step,
                done=(
                    Stop("fed mass reached", self.budget_spent),
                    Stop(FEEDER_BLOCKED, self.feeder_blocked),
                    Stop("cup full", self.stopped_growing),
                ),
                next="settle",
                reason_key="feed_stop_reason",
            ),
            Phase("settle", self.cup_settle_step, done=(Stop("settled", self.settled),), next=DONE),
        ]

    def pour_step(self, sim: Simulation, state: dict, rng: np.random.Generator) -> None:
        """Delete what spilled, feed, sample the mass below the rim."""
        self.remove_spilled(sim)
        self.feed_step(sim, state, rng)

    def cup_settle_step(self, sim: Simulation, state: dict, rng: np.random.Generator) -> None:
        """Delete what spilled, then the settling step."""
        self.remove_spilled(sim)
        self.settle_step(sim, state, rng)

    def build(self) -> Simulation:
        c = self.config
        dmax = c.psd.d_max
        side = self.cup_radius + 6 * dmax
        lo = (-side, -side, -6 * dmax)
        hi = (side, side, self.feeder.z1 + 4 * dmax)
        return self.empty_simulation(lo, hi)

    def mass_below_rim(self, sim: Simulation) -> float:
        """Solid mass [kg] inside the cup and below its rim (whole spheres by centre)."""
        p = sim.p
        return float(p.m[self.in_cup(sim) & (p.x[:, 2] < self.rim_z)].sum())

    growth_mass = mass_below_rim

    def measured(self, sim: Simulation) -> np.ndarray:
        return self.in_cup(sim)

    def in_cup(self, sim: Simulation) -> np.ndarray:
        """Mask of the particles inside the cup's radius and above its floor."""
        p = sim.p
        return (np.hypot(p.x[:, 0], p.x[:, 1]) < self.cup_radius) & (p.x[:, 2] > 0.0)

    def remove_spilled(self, sim: Simulation) -> None:
        """Delete what spilled over the rim: outside the cup's wall and below the rim (it
        would otherwise stick to the outer wall)."""
        p = sim.p
        out = (np.hypot(p.x[:, 0], p.x[:, 1]) > self.cup_radius) & (p.x[:, 2] < self.rim_z)
        if out.any():
            sim.remove(out)

    def estimate_end_time(self, state: dict) -> float:
        c = self.config
        fill = self.feed_mass / max(c.scaled_feed_rate(), 1e-30)
        fall = math.sqrt(2 * (self.feeder.z1) / 9.81)
        return min(c.max_time, fill + 2 * fall)

    def measure(self, sim: Simulation, state: dict, out_dir: Path) -> dict:
        p = sim.p
        above = p.x[:, 2] > self.rim_z
        sim.remove(above)  # strike-off: the excess above the rim is scraped away
        state["struck_off"] = int(above.sum())
        dens = np.array([sim.materials.materials[k].density for k in sim.p.mat])
        res = cup_density(sim.p.x, sim.p.r, dens, (0.0, 0.0), self.cup_radius, 0.0, self.rim_z)
        status, reason = cup_status(state.get("feed_stop_reason"), state["struck_off"])
        return dict(
            status=status,
            status_reason=reason,
            bulk_density_kg_m3=res["bulk_density"],
            bulk_density_g_cm3=res["bulk_density"] / 1000.0,
            bulk_density_spread_kg_m3=res.get("spread"),
            solid_fraction=res["solid_fraction"],
            particles_in_cup=res["particles_in_cup"],
            struck_off=state["struck_off"],
            fed_mass_kg=float(state.get("fed_mass", 0.0)),
            feed_stop_reason=state.get("feed_stop_reason"),
            settled_max_speed=state.get("settled_speed"),
            method="solid volume below the rim plane (caps for cut spheres) of the "
            "particles inside the cup, over pi R^2 H; spread: std over four "
            "quadrants",
        )
