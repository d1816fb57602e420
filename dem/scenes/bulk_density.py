"""The bulk-density virtual experiment (SPEC section 5; paper section 3.2).

A cup of diameter 1.95 mm and height 2.3 mm (6.5 % of the 25 cm^3 ISO 3923-1 cup) is filled
from above by a feeder over its opening until it overflows: until ``overfill`` times the mass
the cup would hold at random close packing has been fed, the mass below the rim has stopped
growing, or the pile over the cup has grown into the feeder. What spills over the rim falls
out of the scene. After settling, the cup is struck off at the rim: particles whose centres
lie above the rim plane are deleted, and rho_s = (solid mass below the rim plane, counting the
cut spheres as caps) / cup volume (:func:`dem.scenes.measure.cup_density`).

Phases: ``pour`` -> ``settle`` -> ``done`` (strike-off and measurement at the end).
"""

import math
from dataclasses import dataclass

import numpy as np

from ..units import check_range
from ..walls import Cylinder, Disc
from .common import Feeder, Scene, SceneConfig
from .measure import cup_density, cup_status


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

    cup_diameter: float = 1.95e-3
    cup_height: float = 2.3e-3
    pour_height: float = 0.5e-3
    feed_rate: float = 2e-4
    overfill: float = 1.3
    growth_window: float = 0.005

    _positive = ("cup_diameter", "cup_height", "pour_height", "feed_rate")

    def validate(self):
        super().validate()
        check_range(self.overfill, "overfill", 1.0, low_open=True)
        return self


class BulkDensity(Scene):
    """Bulk density: a cup filled to overflowing, settled, struck off at the rim."""

    name = "bulk-density"
    phases = ("pour", "settle")

    def __init__(self, config):
        super().__init__(config)
        c = self.config
        self.cup_radius = 0.5 * c.cup_diameter * c.scale
        self.rim_z = c.cup_height * c.scale
        dmax = c.psd.d_max
        self.walls = (Disc((0.0, 0.0, 0.0), self.cup_radius, "wall"),
                      Cylinder((0.0, 0.0, 0.0), self.cup_radius, self.rim_z, "wall"))
        z0 = self.rim_z + dmax
        self.feeder = Feeder((0.0, 0.0), 0.8 * self.cup_radius, z0,
                             z0 + max(c.pour_height * c.scale, 8 * dmax),
                             c.scaled_feed_rate(), speed=0.0)
        volume = math.pi * self.cup_radius ** 2 * self.rim_z
        self.feed_mass = c.overfill * 0.64 * volume * c.powder.material.density

    def build(self):
        c = self.config
        dmax = c.psd.d_max
        side = self.cup_radius + 6 * dmax
        lo = (-side, -side, -6 * dmax)
        hi = (side, side, self.feeder.z1 + 4 * dmax)
        return self.empty_simulation(lo, hi)

    def mass_below_rim(self, sim):
        """Solid mass [kg] inside the cup and below its rim (whole spheres by centre)."""
        p = sim.p
        return float(p.m[self.in_cup(sim) & (p.x[:, 2] < self.rim_z)].sum())

    def measured(self, sim):
        return self.in_cup(sim)

    def in_cup(self, sim):
        p = sim.p
        return (np.hypot(p.x[:, 0], p.x[:, 1]) < self.cup_radius) & (p.x[:, 2] > 0.0)

    def remove_spilled(self, sim):
        """Delete what spilled over the rim: outside the cup's wall and below the rim (it
        would otherwise stick to the outer wall)."""
        p = sim.p
        out = (np.hypot(p.x[:, 0], p.x[:, 1]) > self.cup_radius) & (p.x[:, 2] < self.rim_z)
        if out.any():
            sim.remove(out)

    def phase_settle(self, sim, state, rng):
        self.remove_spilled(sim)
        return super().phase_settle(sim, state, rng)

    def phase_pour(self, sim, state, rng):
        self.remove_spilled(sim)
        fed = self.feed(sim, state, rng, self.feed_mass - state.get("fed_mass", 0.0))
        # a pile grown from the cup into the feeder: the cup has overflowed
        reason = self.feed_stop_reason(sim, state, self.feed_mass - fed,
                                       "pile reached the feeder")
        if reason is None and self.stopped_growing(sim, state, lambda: self.mass_below_rim(sim)):
            reason = "cup full"
        if reason is None:
            return "pour"
        state["feed_stop_reason"] = reason
        return "settle"

    def estimate_end_time(self, state):
        c = self.config
        fill = self.feed_mass / max(c.scaled_feed_rate(), 1e-30)
        fall = math.sqrt(2 * (self.feeder.z1) / 9.81)
        return min(c.max_time, fill + 2 * fall)

    def measure(self, sim, state, out_dir):
        p = sim.p
        above = p.x[:, 2] > self.rim_z
        sim.remove(above)  # strike-off: the excess above the rim is scraped away
        state["struck_off"] = int(above.sum())
        dens = np.array([sim.materials.materials[k].density for k in sim.p.mat])
        res = cup_density(sim.p.x, sim.p.r, dens, (0.0, 0.0), self.cup_radius, 0.0, self.rim_z)
        status, reason = cup_status(state.get("feed_stop_reason"), state["struck_off"])
        return dict(status=status, status_reason=reason,bulk_density_kg_m3=res["bulk_density"],
                    bulk_density_g_cm3=res["bulk_density"] / 1000.0,
                    bulk_density_spread_kg_m3=res.get("spread"),
                    solid_fraction=res["solid_fraction"],
                    particles_in_cup=res["particles_in_cup"], struck_off=state["struck_off"],
                    fed_mass_kg=float(state.get("fed_mass", 0.0)),
                    feed_stop_reason=state.get("feed_stop_reason"),
                    settled_max_speed=state.get("settled_speed"),
                    method="solid volume below the rim plane (caps for cut spheres) of the "
                           "particles inside the cup, over pi R^2 H; spread: std over four "
                           "quadrants")
