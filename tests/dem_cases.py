"""Small analytic DEM set-ups shared by the engine tests (one sphere on a wall, two spheres)."""

import math

import numpy as np

import dem

E = 1e8  # [Pa] soft enough for short contact times in few steps
NU = 0.3
RHO = 2500.0  # [kg/m^3]
R = 50e-6  # [m]
BOX = ((-2e-3,) * 3, (2e-3,) * 3)


def material():
    return dem.Material("m", E, NU, RHO)


def materials(**interaction):
    return dem.MaterialSet([material()], {("m", "m"): dem.Interaction(**interaction)})


def mass(r=R):
    return RHO * 4.0 / 3.0 * math.pi * r**3


def e_star():
    m = material()
    return dem.effective_modulus(m, m)


def sphere_on_floor(
    ms,
    x=(0.0, 0.0),
    z=None,
    v=(0.0, 0.0, 0.0),
    w=(0.0, 0.0, 0.0),
    dt=None,
    gravity=(0.0, 0.0, -9.81),
    model=None,
    r=R,
    **kw,
):
    """One sphere above the floor plane z = 0 (touching it when ``z`` is None)."""
    z = r if z is None else z
    p = dem.Particles.spheres([[x[0], x[1], z]], [r], 0, ms, v=[v], w=[w])
    dt = dt or dem.time_step(0.05, r, material())
    return dem.Simulation(
        p, ms, dt, BOX, [dem.Plane((0, 0, 0), (0, 0, 1), "m")], model=model, gravity=gravity, **kw
    )


def record(sim, steps, fn):
    """Run ``steps`` single steps, returning ``[fn(sim) for each step]``."""
    out = []
    for _ in range(steps):
        sim.run(1, chunk=1)
        out.append(fn(sim))
    return np.array(out)
