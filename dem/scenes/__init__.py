"""The virtual experiments of the paper: angle of repose and bulk density.

One job per module:

* :mod:`~dem.scenes.powder`: the scene's record of a shipped powder (:class:`PowderSpec`);
* :mod:`~dem.scenes.config`: the shared settings (:class:`SceneConfig`) and the field
  metadata the command line is built from;
* :mod:`~dem.scenes.feeder`: the particle factory (:class:`Feeder`);
* :mod:`~dem.scenes.phases`: phase lists (:class:`Phase`, :class:`Stop`, :class:`Phases`);
* :mod:`~dem.scenes.conditions`: the stop conditions as plain predicates;
* :mod:`~dem.scenes.scene`: the base class (:class:`Scene`), shared steps and stop tests;
* :mod:`~dem.scenes.runner`: the run loop, checkpoints, VTK and the result record;
* :mod:`~dem.scenes.backend`: the engine of a chunk's dynamics (ours, or LAMMPS);
* :mod:`~dem.scenes.storage`: JSON and checkpoint files; :mod:`~dem.scenes.signals`:
  SIGINT/SIGTERM; :mod:`~dem.scenes.progress`: progress bar and compile notice;
* :mod:`~dem.scenes.inputs`: the input record and key; :mod:`~dem.scenes.measure`: the
  measurements;
* :mod:`~dem.scenes.repose`, :mod:`~dem.scenes.bulk_density`: the two scenes;
  :mod:`~dem.scenes.registry`: :data:`SCENES` and :data:`QUICK`.
"""

from .bulk_density import BulkDensity, BulkDensityConfig
from .config import SceneConfig
from .feeder import Feeder
from .measure import cup_density, heap_profile, volume_below
from .phases import DONE, Phase, Phases, Stop
from .powder import DEFAULT_POWDER, PowderSpec, alsi10mg, powder_spec
from .registry import QUICK, SCENES
from .repose import Repose, ReposeConfig
from .scene import Scene
from .signals import Interrupted

__all__ = [
    "DEFAULT_POWDER",
    "DONE",
    "QUICK",
    "BulkDensity",
    "BulkDensityConfig",
    "Feeder",
    "Interrupted",
    "Phase",
    "Phases",
    "PowderSpec",
    "Repose",
    "ReposeConfig",
    "SCENES",
    "Scene",
    "SceneConfig",
    "Stop",
    "alsi10mg",
    "cup_density",
    "heap_profile",
    "powder_spec",
    "volume_below",
]
