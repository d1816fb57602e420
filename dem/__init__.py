"""dem: a compact numba discrete element engine for spheres.

Hertz normal force, Tsuji damping, Mindlin tangential spring with Coulomb cap, JKR cohesion,
rolling friction (CDT, relative, elastic-plastic spring-dashpot), analytic walls, a cell +
Verlet neighbour list, leapfrog integration on all cores, stability guards and checkpoints.
The physics and its corrections of Girnth et al. 2024 are in ``shared/SPEC.md``.

``dem`` knows nothing of Π groups: it simulates and measures.
"""

from .errors import DemInputError, InstabilityError
from .materials import Interaction, Material, MaterialSet, effective_modulus, \
    effective_shear_modulus
from .models import ContactModel
from .particles import Particles, insert_random
from .psd import LogNormalPSD
from .simulation import Simulation
from .timestep import hertz_contact_time, hertz_peak_overlap, rayleigh_time, time_step
from .walls import Cone, Cylinder, Disc, Plane

__version__ = "0.1.0"

__all__ = [
    "Cone", "ContactModel", "Cylinder", "DemInputError", "Disc", "InstabilityError",
    "Interaction", "LogNormalPSD", "Material", "MaterialSet", "Particles", "Plane",
    "Simulation", "effective_modulus", "effective_shear_modulus", "hertz_contact_time",
    "hertz_peak_overlap", "insert_random", "rayleigh_time", "time_step",
]
