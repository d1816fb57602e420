"""The angle-of-repose virtual experiment (paper 3.2; docs/physics.md, "The virtual experiments").

A table disc of diameter 2 mm; above it, at 4 mm, an orifice of diameter 0.5 mm at the foot
of a funnel. Powder is created in the funnel just above the orifice at a mass rate (the
feeder) and falls onto the table; what rolls past the table's edge falls out of the scene
and is deleted. Feeding stops when the heap stops growing (its mass grew by less than
``growth_tol`` over ``growth_window`` of simulated time) or when ``max_feed_mass`` has been
fed. The heap then settles (largest speed on the table below ``settle_speed``) and its
angle is measured from the free surface by :func:`dem.scenes.measure.heap_profile`.

Phases (:meth:`Repose.phase_list`):

* ``feed``: the feeder inserts powder; done when the heap stopped growing, the feed budget is
  spent, or the heap reached the orifice (the feeder is blocked), in this order of
  precedence; the reason is the record's ``feed_stop_reason``;
* ``settle``: done when every particle on the table is slower than ``settle_speed``;

then the heap is measured.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..simulation import Simulation
from ..units import check_range
from ..walls import Cone, Cylinder, Disc
from .config import SceneConfig, setting
from .feeder import Feeder
from .measure import heap_profile, heap_status, plot_heap_profile
from .phases import DONE, Phase, Stop
from .scene import Scene

#: the feed's stop reason when the heap has grown up to the orifice (a column, not a heap)
REACHED_ORIFICE = "heap reached the orifice"


@dataclass
class ReposeConfig(SceneConfig):
    """Angle-of-repose inputs (sizes in m at scale 1, scaled by ``scale``).

    Attributes
    ----------
    table_diameter, orifice_diameter, orifice_height : float
        The paper's 2 mm, 0.5 mm and 4 mm.
    funnel_top_diameter, funnel_height : float
        An optional funnel wall above the orifice. ``funnel_height = 0``, the default,
        leaves it out: the feeder then creates the powder in the orifice's cross-section,
        as a DEM "particle factory" (cohesive powder arches in a 0.5 mm funnel and stops
        the feed).
    feed_rate : float
        Mass rate of the feeder [kg/s] at scale 1 (see :meth:`SceneConfig.scaled_feed_rate`):
        1e-5, what Beverloo's law gives for a 0.5 mm orifice and the paper's AlSi10Mg
        (0.58 rho_b sqrt(g) (D - 1.5 d)^2.5, rho_b its Table 4 bulk density). The exit speed
        follows from it (about 0.12 m/s at scale 1); a faster feed throws the particles
        harder onto the heap.
    max_feed_mass_factor : float
        Stop feeding after this many times the mass of a 75 degree cone on the table.
    rim_height : float
        Height of a lip round the table's edge, in largest particle diameters (0: none). It
        stands in for the roughness that holds the first layer of grains on a real table: on
        a smooth disc the first particles of a weakly cohesive powder roll off, and no heap
        can start.
    """

    table_diameter: float = setting(2e-3, "diameter of the table disc at scale 1", "m")
    orifice_diameter: float = setting(0.5e-3, "diameter of the orifice at scale 1", "m")
    orifice_height: float = setting(4e-3, "height of the orifice over the table at scale 1", "m")
    funnel_top_diameter: float = setting(
        1.5e-3, "top diameter of the optional funnel at scale 1", "m"
    )
    funnel_height: float = setting(
        0.0, "height of the funnel over the orifice at scale 1 (0: no funnel)", "m"
    )
    feed_rate: float = setting(1e-5, "feeder mass rate at scale 1 (x scale^2.5)", "kg/s")
    max_feed_mass_factor: float = setting(
        2.0, "feed at most this many times the mass of a 75 degree cone on the table", "-"
    )
    rim_height: float = setting(0.5, "lip round the table's edge (0: none)", "largest diameters")

    _positive = (
        "table_diameter",
        "orifice_diameter",
        "orifice_height",
        "funnel_top_diameter",
        "feed_rate",
        "max_feed_mass_factor",
    )

    def validate(self) -> ReposeConfig:
        super().validate()
        check_range(self.funnel_height, "funnel_height", 0.0)
        check_range(self.rim_height, "rim_height", 0.0)
        return self


class Repose(Scene):
    """Angle of repose: heap on a table fed through an orifice."""

    name = "repose"

    def __init__(self, config: ReposeConfig):
        super().__init__(config)
        c = self.config
        s = c.scale
        self.table_radius = 0.5 * c.table_diameter * s
        self.orifice_radius = 0.5 * c.orifice_diameter * s
        self.orifice_z = c.orifice_height * s
        self.funnel_top_radius = 0.5 * c.funnel_top_diameter * s
        self.funnel_height = c.funnel_height * s
        dmax = c.psd.d_max
        # a small scene keeps the orifice at least 5 of the largest particles wide under a
        # funnel, so the powder still flows, and 3 wide without one, so the feeder still has
        # room to create it (recorded as orifice_diameter_used)
        self.orifice_radius = max(
            self.orifice_radius, (2.5 if self.funnel_height > 0 else 1.5) * dmax
        )
        self.funnel_top_radius = max(self.funnel_top_radius, 2 * self.orifice_radius)
        self.walls = (Disc((0.0, 0.0, 0.0), self.table_radius, "wall"),)
        if c.rim_height > 0:
            self.walls += (
                Cylinder((0.0, 0.0, 0.0), self.table_radius, c.rim_height * dmax, "wall"),
            )
        if self.funnel_height > 0:
            self.walls += (
                Cone(
                    (0.0, 0.0, self.orifice_z),
                    self.orifice_radius,
                    self.funnel_top_radius,
                    self.funnel_height,
                    "wall",
                ),
            )
        # the feeder creates powder in the orifice's cross-section, just above it
        self.feeder = Feeder(
            (0.0, 0.0),
            self.orifice_radius - 0.5 * dmax,
            self.orifice_z + 0.5 * dmax,
            self.orifice_z + 6 * dmax,
            c.scaled_feed_rate(),
            speed=0.05,
        )
        cone75 = math.pi * self.table_radius**3 * math.tan(math.radians(75)) / 3
        self.max_feed_mass = c.max_feed_mass_factor * 0.6 * cone75 * c.powder.material.density
        self.feed_budget = self.max_feed_mass

    def phase_list(self) -> list[Phase]:
        return [
            Phase(
                "feed",
                self.feed_step,
                done=(
                    Stop("heap stopped growing", self.stopped_growing),
                    Stop("fed mass reached", self.budget_spent),
                    Stop(REACHED_ORIFICE, self.feeder_blocked),
                ),
                next="settle",
                reason_key="feed_stop_reason",
            ),
            Phase("settle", self.settle_step, done=(Stop("settled", self.settled),), next=DONE),
        ]

    def build(self) -> Simulation:
        c = self.config
        dmax = c.psd.d_max
        # what falls past the table's edge leaves the scene as soon as its centre is below
        # the table's top (adhesive particles would otherwise creep round the rim and hang
        # under the disc)
        lo = (-self.funnel_top_radius - 4 * dmax,) * 2 + (-0.25 * c.psd.d_min,)
        hi = (self.funnel_top_radius + 4 * dmax,) * 2 + (
            self.orifice_z + max(self.funnel_height, 6 * dmax) + 4 * dmax,
        )
        lo = (min(lo[0], -self.table_radius - 4 * dmax),) * 2 + lo[2:]
        hi = (max(hi[0], self.table_radius + 4 * dmax),) * 2 + hi[2:]
        return self.empty_simulation(lo, hi)

    def measured(self, sim: Simulation) -> np.ndarray:
        return self.on_table(sim)

    def on_table(self, sim: Simulation) -> np.ndarray:
        """Mask of the particles resting on the table (centre over it, below the orifice)."""
        p = sim.p
        return (
            (np.hypot(p.x[:, 0], p.x[:, 1]) <= self.table_radius)
            & (p.x[:, 2] > 0.0)
            & (p.x[:, 2] < self.orifice_z)
        )

    def reaches_orifice(self, sim: Simulation, state: dict) -> bool:
        """True when the powder has piled up to the orifice: the feed stopped for it, or a
        resting particle over the table stands within a largest diameter of its height."""
        if state.get("feed_stop_reason") == REACHED_ORIFICE:
            return True
        p = sim.p
        speed = np.sqrt((p.v**2).sum(axis=1))
        high = (
            (np.hypot(p.x[:, 0], p.x[:, 1]) <= self.table_radius)
            & (p.x[:, 2] + p.r >= self.orifice_z - self.config.psd.d_max)
            & (speed < self.config.settle_speed)
        )
        return bool(high.any())

    def heap_mass(self, sim: Simulation) -> float:
        """Mass [kg] of the particles on the table."""
        return float(sim.p.m[self.on_table(sim)].sum())

    growth_mass = heap_mass

    def estimate_end_time(self, state: dict) -> float:
        c = self.config
        fill = self.max_feed_mass / max(c.scaled_feed_rate(), 1e-30)
        fall = math.sqrt(2 * self.orifice_z / 9.81)
        return min(c.max_time, fill + fall + 2 * c.growth_window)

    def measure(self, sim: Simulation, state: dict, out_dir: Path) -> dict:
        p = sim.p
        prof = heap_profile(p.x, p.r, (0.0, 0.0), self.table_radius, 0.0)
        png = out_dir / "repose_profile.png"
        plot_heap_profile(png, p.x, p.r, (0.0, 0.0), self.table_radius, 0.0, prof)
        heap = self.on_table(sim)
        status, reason = heap_status(
            prof, self.orifice_z, reached_orifice=self.reaches_orifice(sim, state)
        )
        return dict(
            angle_of_repose_deg=prof["mean_deg"],
            angle_std_deg=prof["std_deg"],
            status=status,
            status_reason=reason,
            angle_per_sector_deg=prof["angles_deg"],
            sectors_used=prof["sectors_used"],
            heap_particles=int(heap.sum()),
            heap_mass_kg=float(p.m[heap].sum()),
            fed_mass_kg=float(state.get("fed_mass", 0.0)),
            feed_stop_reason=state.get("feed_stop_reason"),
            settled_max_speed=state.get("settled_speed"),
            orifice_diameter_used=2 * self.orifice_radius,
            method="outer envelope in 12 radial bins between 0.2 and 0.8 of the table "
            "radius, 8 azimuthal sectors, least-squares line per sector",
            profile_png=png.name,
        )
