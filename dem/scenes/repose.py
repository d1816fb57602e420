"""The angle-of-repose virtual experiment (SPEC section 5; paper section 3.2).

A table disc of diameter 2 mm; above it, at 4 mm, an orifice of diameter 0.5 mm at the foot
of a funnel. Powder is created in the funnel just above the orifice at a mass rate (the
feeder) and falls onto the table; what rolls past the table's edge falls out of the scene
and is deleted. Feeding stops when the heap stops growing (its mass grew by less than
``growth_tol`` over ``growth_window`` of simulated time) or when ``max_feed_mass`` has been
fed. The heap then settles (largest speed on the table below ``settle_speed``) and its
angle is measured from the free surface by :func:`dem.scenes.measure.heap_profile`.

Phases: ``feed`` -> ``settle`` -> ``done``.
"""

import math
from dataclasses import dataclass

import numpy as np

from ..units import check_range
from ..walls import Cone, Cylinder, Disc
from .common import Feeder, Scene, SceneConfig
from .measure import heap_profile, heap_status, plot_heap_profile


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
        1e-5, what Beverloo's law gives for a 0.5 mm orifice and this powder
        (0.58 rho_b sqrt(g) (D - 1.5 d)^2.5 with rho_b = 1330 kg/m^3). The feeder's exit speed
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

    table_diameter: float = 2e-3
    orifice_diameter: float = 0.5e-3
    orifice_height: float = 4e-3
    funnel_top_diameter: float = 1.5e-3
    funnel_height: float = 0.0
    feed_rate: float = 1e-5
    max_feed_mass_factor: float = 2.0
    rim_height: float = 0.5

    _positive = ("table_diameter", "orifice_diameter", "orifice_height",
                 "funnel_top_diameter", "feed_rate", "max_feed_mass_factor")

    def validate(self):
        super().validate()
        check_range(self.funnel_height, "funnel_height", 0.0)
        check_range(self.rim_height, "rim_height", 0.0)
        return self


class Repose(Scene):
    """Angle of repose: heap on a table fed through an orifice."""

    name = "repose"
    phases = ("feed", "settle")

    def __init__(self, config):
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
        self.orifice_radius = max(self.orifice_radius,
                                  (2.5 if self.funnel_height > 0 else 1.5) * dmax)
        self.funnel_top_radius = max(self.funnel_top_radius, 2 * self.orifice_radius)
        self.walls = (Disc((0.0, 0.0, 0.0), self.table_radius, "wall"),)
        if c.rim_height > 0:
            self.walls += (Cylinder((0.0, 0.0, 0.0), self.table_radius, c.rim_height * dmax,
                                    "wall"),)
        if self.funnel_height > 0:
            self.walls += (Cone((0.0, 0.0, self.orifice_z), self.orifice_radius,
                                self.funnel_top_radius, self.funnel_height, "wall"),)
        # the feeder creates powder in the orifice's cross-section, just above it
        self.feeder = Feeder((0.0, 0.0), self.orifice_radius - 0.5 * dmax,
                             self.orifice_z + 0.5 * dmax, self.orifice_z + 6 * dmax,
                             c.scaled_feed_rate(), speed=0.05)
        cone75 = math.pi * self.table_radius ** 3 * math.tan(math.radians(75)) / 3
        self.max_feed_mass = c.max_feed_mass_factor * 0.6 * cone75 * c.powder.material.density

    def build(self):
        c = self.config
        dmax = c.psd.d_max
        # what falls past the table's edge leaves the scene as soon as its centre is below
        # the table's top (adhesive particles would otherwise creep round the rim and hang
        # under the disc)
        lo = (-self.funnel_top_radius - 4 * dmax,) * 2 + (-0.25 * c.psd.d_min,)
        hi = (self.funnel_top_radius + 4 * dmax,) * 2 + (
            self.orifice_z + max(self.funnel_height, 6 * dmax) + 4 * dmax,)
        lo = (min(lo[0], -self.table_radius - 4 * dmax),) * 2 + lo[2:]
        hi = (max(hi[0], self.table_radius + 4 * dmax),) * 2 + hi[2:]
        return self.empty_simulation(lo, hi)

    def measured(self, sim):
        return self.on_table(sim)

    def on_table(self, sim):
        p = sim.p
        return (np.hypot(p.x[:, 0], p.x[:, 1]) <= self.table_radius) & (p.x[:, 2] > 0.0) & (
            p.x[:, 2] < self.orifice_z)

    def reaches_orifice(self, sim, state):
        """True when the powder has piled up to the orifice: the feed stopped for it, or a
        resting particle over the table stands within a largest diameter of its height."""
        if state.get("feed_stop_reason") == "heap reached the orifice":
            return True
        p = sim.p
        speed = np.sqrt((p.v ** 2).sum(axis=1))
        high = ((np.hypot(p.x[:, 0], p.x[:, 1]) <= self.table_radius)
                & (p.x[:, 2] + p.r >= self.orifice_z - self.config.psd.d_max)
                & (speed < self.config.settle_speed))
        return bool(high.any())

    def heap_mass(self, sim):
        return float(sim.p.m[self.on_table(sim)].sum())

    def phase_feed(self, sim, state, rng):
        fed = self.feed(sim, state, rng, self.max_feed_mass - state.get("fed_mass", 0.0))
        stalled = self.stopped_growing(sim, state, lambda: self.heap_mass(sim))
        reason = "heap stopped growing" if stalled else self.feed_stop_reason(
            sim, state, self.max_feed_mass - fed, "heap reached the orifice")
        if reason is None:
            return "feed"
        state["feed_stop_reason"] = reason
        return "settle"

    def estimate_end_time(self, state):
        c = self.config
        fill = self.max_feed_mass / max(c.scaled_feed_rate(), 1e-30)
        fall = math.sqrt(2 * self.orifice_z / 9.81)
        return min(c.max_time, fill + fall + 2 * c.growth_window)

    def measure(self, sim, state, out_dir):
        p = sim.p
        prof = heap_profile(p.x, p.r, (0.0, 0.0), self.table_radius, 0.0)
        png = out_dir / "repose_profile.png"
        plot_heap_profile(png, p.x, p.r, (0.0, 0.0), self.table_radius, 0.0, prof)
        heap = self.on_table(sim)
        status, reason = heap_status(prof, self.orifice_z,
                                     reached_orifice=self.reaches_orifice(sim, state))
        return dict(angle_of_repose_deg=prof["mean_deg"], angle_std_deg=prof["std_deg"],
                    status=status, status_reason=reason,
                    angle_per_sector_deg=prof["angles_deg"], sectors_used=prof["sectors_used"],
                    heap_particles=int(heap.sum()), heap_mass_kg=float(p.m[heap].sum()),
                    fed_mass_kg=float(state.get("fed_mass", 0.0)),
                    feed_stop_reason=state.get("feed_stop_reason"),
                    settled_max_speed=state.get("settled_speed"),
                    orifice_diameter_used=2 * self.orifice_radius,
                    method="outer envelope in 12 radial bins between 0.2 and 0.8 of the table "
                           "radius, 8 azimuthal sectors, least-squares line per sector",
                    profile_png=png.name)
