"""A fingerprint of the engine's physics: the SHA-256 of the final state of a small bed.

600 AlSi10Mg-sized spheres (number-based log-normal, median 33.95 um, gsd 1.23, caps 20-60
um; E = 7.5e7 Pa, nu 0.33, 2670 kg/m^3), mu_s 0.4, mu_r 0.15, c_res 0.54, w_jkr 2.5e-4 J/m^2,
deposited into a 0.5 mm box (:func:`dem.packing.deposit`) on a floor and slid for 6,000
steps of 0.4 T_r under a tilted gravity (3, 0, -9.81) m/s^2, so that the tangential and
rolling springs slide and stick. It prints the rolling model, the first 16 hex digits of
the hash of the final positions, velocities and spins, and the largest spin [rad/s].

Use it to check that a refactoring changed no bit of the physics: run it with the old and
the new tree first on ``PYTHONPATH`` and compare the hashes::

    PYTHONPATH=/path/to/old python benchmarks/state_hash.py epsd
    PYTHONPATH=.            python benchmarks/state_hash.py epsd

(15 Dec 2026, before and after ``dem/kernels/springs.py``: epsd 27278b3db03b116f,
cdt c57f249a65b41cb5 in both.)
"""

import argparse
import hashlib

import numpy as np

import dem
from dem import LogNormalPSD
from dem.packing import deposit


def state_hash(rolling: str, steps: int = 6000) -> tuple[str, float]:
    """(hash, largest |omega| [rad/s]) of the bed after ``steps`` steps with ``rolling``."""
    m = dem.Material("m", 7.5e7, 0.33, 2670.0)
    ms = dem.MaterialSet(
        [m], {("m", "m"): dem.Interaction(mu_s=0.4, mu_r=0.15, c_res=0.54, w_jkr=2.5e-4)}
    )
    r = LogNormalPSD(33.95e-6, 1.23, 20e-6, 60e-6).sample(600, np.random.default_rng(1))
    p = dem.Particles.spheres(deposit(r, 0.5e-3, 2), r, 0, ms)
    sim = dem.Simulation(
        p,
        ms,
        dem.time_step(0.4, r.min(), m),
        ((-1e-3,) * 3, (2e-3,) * 3),
        [dem.Plane((0, 0, 0), (0, 0, 1), "m")],
        model=dem.ContactModel(rolling=rolling),
        gravity=(3.0, 0.0, -9.81),
    )
    sim.run(steps)
    q = sim.particles
    h = hashlib.sha256()
    for a in (q.x, q.v, q.w):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16], float(np.abs(q.w).max())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("rolling", nargs="*", default=["cdt", "epsd"], help="rolling models")
    ap.add_argument("--steps", type=int, default=6000)
    for rolling in ap.parse_args().rolling:
        digest, spin = state_hash(rolling, ap.parse_args().steps)
        print(rolling, digest, spin)


if __name__ == "__main__":
    main()
