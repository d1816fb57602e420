"""Small dedicated set-ups for the stability matrix: a deposited bed in a walled box, a tall
column, the AlSi10Mg solid at an E scale. SI units throughout (metres, seconds, kg).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..materials import Interaction, MaterialSet
from ..packing import deposit
from ..particles import Particles
from ..scenes.powder import WALL, powder_spec
from ..simulation import Simulation
from ..timestep import rayleigh_time
from ..walls import Plane

#: the powder whose solid the set-ups use
POWDER = "AlSi10Mg"


@dataclass(frozen=True)
class BedSpec:
    """One set-up of the matrix.

    Attributes
    ----------
    n : particles; width : footprint [m] (square box); e_scale : E_sim / E_real;
    dt_fraction : f = T_sim / T_r of the smallest particle; mu_s, mu_r, c_res : the
    particle-particle and particle-wall coefficients; w_jkr : surface energy [J/m^2];
    d_range : (d_min, d_max) diameters [m] of a log-uniform PSD, or None for the powder's
    log-normal PSD; rolling : rolling model keyword; wall_mu_s : sliding friction of the
    side walls (None: mu_s); seed : of the PSD draw and the deposition.
    """

    n: int = 200
    width: float = 0.3e-3
    e_scale: float = 1e-3
    dt_fraction: float = 0.4
    mu_s: float = 0.2
    mu_r: float = 0.05
    c_res: float = 0.54
    w_jkr: float = 1e-3
    d_range: tuple | None = None
    rolling: str = "cdt"
    wall_mu_s: float | None = None
    seed: int = 0
    pour_speed: float = 0.3
    lift: bool = True


def diameters(spec: BedSpec, rng) -> np.ndarray:
    """The set-up's diameters [m]: the powder's PSD, or log-uniform over ``d_range``."""
    if spec.d_range is None:
        return powder_spec(POWDER).psd.sample(spec.n, rng)
    lo, hi = np.log(spec.d_range[0]), np.log(spec.d_range[1])
    return np.exp(rng.uniform(lo, hi, spec.n))


def materials(spec: BedSpec) -> MaterialSet:
    """The powder and wall materials at ``spec.e_scale``, one interaction for both pairs
    (the side walls may have their own sliding friction)."""
    ps = powder_spec(POWDER)
    solid = ps.material.scaled(spec.e_scale)
    inter = Interaction(spec.mu_s, spec.mu_r, spec.c_res, spec.w_jkr)
    wall_mu = spec.mu_s if spec.wall_mu_s is None else spec.wall_mu_s
    walls = Interaction(wall_mu, spec.mu_r, spec.c_res, spec.w_jkr)
    p = type(solid)(POWDER, solid.youngs_modulus, solid.poisson_ratio, solid.density)
    w = type(solid)(WALL, solid.youngs_modulus, solid.poisson_ratio, solid.density)
    return MaterialSet([p, w], {(POWDER, POWDER): inter, (POWDER, WALL): walls})


def box_walls(width: float, side: str = WALL) -> list:
    """Floor z = 0 and four side planes of a ``width`` x ``width`` [m] box."""
    return [
        Plane((0, 0, 0), (0, 0, 1), WALL),
        Plane((0, 0, 0), (1, 0, 0), side),
        Plane((width, 0, 0), (-1, 0, 0), side),
        Plane((0, 0, 0), (0, 1, 0), side),
        Plane((0, width, 0), (0, -1, 0), side),
    ]


def time_step(spec: BedSpec, r_min: float, ms: MaterialSet) -> float:
    """f T_r [s] of the smallest radius ``r_min`` [m] (f may exceed 1 here; the
    simulation refuses it unless forced)."""
    return spec.dt_fraction * rayleigh_time(r_min, ms.materials[0])


def bed(spec: BedSpec, specialise: bool | None = None, force_dt: bool = False) -> Simulation:
    """A loose bed deposited into the box (:func:`dem.packing.deposit`), lifted by one
    largest diameter and poured down at ``spec.pour_speed``, to settle under gravity. The
    domain reaches 3 x the bed's top above the floor, or 1.5 x the rebound height of the
    pour speed if that is higher."""
    rng = np.random.default_rng(spec.seed)
    d = diameters(spec, rng)
    x = deposit(d / 2, spec.width, rng, gap=1e-3 * float(d.min()))
    margin = float(d.max())
    if spec.lift:
        x[:, 2] += margin
    ms = materials(spec)
    v = np.zeros_like(x)
    v[:, 2] = -spec.pour_speed
    p = Particles.spheres(x, d / 2, 0, ms, v=v)
    top = float((x[:, 2] + d / 2).max())
    dt = time_step(spec, float(d.min()) / 2, ms)
    # room for an elastic rebound of the pour: v^2 / 2g above the top, 1.5 x
    ceiling = top + max(2 * top, 1.5 * spec.pour_speed**2 / (2 * 9.81))
    return Simulation(
        p,
        ms,
        dt,
        ((-margin, -margin, -margin), (spec.width + margin, spec.width + margin, ceiling)),
        box_walls(spec.width),
        model=_model(spec),
        specialise=specialise,
        force_dt=force_dt,
    )


def _model(spec: BedSpec):
    from ..models import ContactModel

    return ContactModel(cohesion="jkr-thornton", rolling=spec.rolling)


def drop_particle(sim: Simulation, speed: float, seed: int = 0) -> int:
    """Add one particle of the bed's median size above the bed's centre, moving down at
    ``speed`` [m/s], one diameter above the top surface; returns its index."""
    p = sim.particles
    r = float(np.median(p.r))
    cx, cy = 0.5 * (sim.lo[:2] + sim.hi[:2])
    near = np.hypot(p.x[:, 0] - cx, p.x[:, 1] - cy) < 3 * r
    top = float((p.x[near, 2] + p.r[near]).max()) if near.any() else 0.0
    z = top + 2 * r
    new = Particles.spheres([[cx, cy, z]], [r], 0, sim.materials, v=[[0.0, 0.0, -speed]])
    sim.add(new)
    return sim.particles.n - 1
