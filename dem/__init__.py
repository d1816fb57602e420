"""dem: a compact numba discrete element engine for spheres.

Hertz normal force, Tsuji damping, Mindlin tangential spring with Coulomb cap, JKR cohesion,
rolling friction (CDT, relative, elastic-plastic spring-dashpot), analytic walls, a cell +
Verlet neighbour list, leapfrog integration on all cores, stability guards and checkpoints.
The physics and its corrections of Girnth et al. 2024 are in ``docs/physics.md``.

``dem`` knows nothing of Π groups: it simulates and measures.
"""

import os

# numba's OpenMP threads spin-wait at every parallel region by default; when another
# process holds a core, a 2-thread step then runs ~17x slower than 1 thread. A bounded spin
# costs ~7 % on an idle machine and keeps 2 threads useful under load (benchmarks/bed.py).
# A user's own setting wins.
os.environ.setdefault("GOMP_SPINCOUNT", "10000")

from .errors import DemInputError, InstabilityError  # noqa: E402
from .materials import (  # noqa: E402
    Interaction,
    Material,
    MaterialSet,
    effective_modulus,
    effective_shear_modulus,
)
from .models import ContactModel  # noqa: E402
from .particles import Particles, insert_random  # noqa: E402
from .psd import LogNormalPSD  # noqa: E402
from .simulation import Simulation  # noqa: E402
from .timestep import hertz_contact_time, hertz_peak_overlap, rayleigh_time, time_step  # noqa: E402
from .walls import Cone, Cylinder, Disc, Plane  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "Cone",
    "ContactModel",
    "Cylinder",
    "DemInputError",
    "Disc",
    "InstabilityError",
    "Interaction",
    "LogNormalPSD",
    "Material",
    "MaterialSet",
    "Particles",
    "Plane",
    "Simulation",
    "effective_modulus",
    "effective_shear_modulus",
    "hertz_contact_time",
    "hertz_peak_overlap",
    "insert_random",
    "rayleigh_time",
    "time_step",
]
