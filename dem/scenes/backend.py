"""The engine that advances a scene's dynamics between two chunk boundaries.

The runner (:func:`dem.scenes.runner.run_scene`) owns everything a scene does at a chunk
boundary: the feeder's insertions, the deletions, the stop rules, the checkpoints and the
measurement all act on the :class:`~dem.simulation.Simulation`'s particle arrays. A backend
only advances those arrays by ``n`` steps. The narrow interface:

- ``check(scene)``: refuse, before anything is written, a scene the backend cannot run;
- ``attach(scene, sim, checkpoint)``: start on ``sim``, a new run (``checkpoint`` None) or
  one resumed from the checkpoint file ``checkpoint``;
- ``advance(sim, n, progress)``: ``n`` steps of dynamics; afterwards ``sim.p`` holds the new
  state, ``sim.steps``, ``sim.time`` and ``sim.integrated`` have grown, and the particles
  that left the domain are deleted (as :meth:`dem.Simulation.run` does);
- ``save(checkpoint, sim)``: after the runner wrote the checkpoint file ``checkpoint``, save
  beside it what the backend needs to resume from it (LAMMPS: its restart file);
- ``info()``: what the run record says about the backend (name, version, cost);
- ``close()``;

and for a run on several processes (LAMMPS on MPI ranks, ``config.ranks``: every rank runs
the runner on the same gathered arrays, :mod:`dem_lammps.scene_ranks`):

- ``spawns(scene)``, ``spawn(scene, out, progress, stop_after_chunks)``: whether this
  process launches the ranks instead of running the scene, and the launch (returns the
  record rank 0 wrote);
- ``root``: whether this process writes the run's files (after ``attach``; one process:
  True);
- ``agree(due, signal)``: the checkpoint decision and the stop signal every process takes
  at a chunk boundary (any rank's clock or signal counts).

:data:`BACKENDS` names them: ``"dem"`` is this engine (:class:`EngineBackend`), ``"lammps"``
LAMMPS through its Python module (:class:`dem_lammps.scene_backend.LammpsBackend`, imported
only when asked for, so that ``dem`` never imports ``dem_lammps`` otherwise).
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

from ..errors import DemInputError
from .progress import compile_notice

if TYPE_CHECKING:
    from ..simulation import Simulation
    from .scene import Scene

#: the backend a scene runs on unless its config says otherwise
DEFAULT_BACKEND = "dem"

#: backend name -> "module:class" (imported on first use)
BACKENDS = {
    "dem": "dem.scenes.backend:EngineBackend",
    "lammps": "dem_lammps.scene_backend:LammpsBackend",
}

#: what to install for a backend whose package is missing
INSTALL = {"lammps": 'pip install -e ".[lammps]"  (the lammps and mpich wheels)'}


class EngineBackend:
    """This engine: :meth:`dem.Simulation.run` for one chunk."""

    name = DEFAULT_BACKEND
    #: one process: it writes the run's files
    root = True

    def spawns(self, scene: Scene) -> bool:
        """Never: this engine runs in the calling process."""
        return False

    def spawn(self, scene: Scene, out, progress: bool, stop_after_chunks: int | None) -> dict:
        """Not used (:meth:`spawns` is False)."""
        raise DemInputError("the dem engine runs in one process; ranks > 1 needs lammps")

    def agree(self, due: bool, signal: str | None) -> tuple[bool, str | None]:
        """One process: its own checkpoint decision and signal."""
        return due, signal

    def check(self, scene: Scene) -> None:
        """Every scene runs on this engine."""

    def attach(self, scene: Scene, sim: Simulation, checkpoint=None) -> None:
        """Nothing to set up: the simulation is the engine (its checkpoint holds all)."""

    def save(self, checkpoint, sim: Simulation) -> None:
        """Nothing beyond the checkpoint."""

    def advance(self, sim: Simulation, steps: int, progress: bool = False) -> None:
        """``steps`` steps of :meth:`dem.Simulation.run` (one chunk; the first chunk of a
        kind of step says so when it compiles)."""
        with compile_notice(sim, progress):
            sim.run(steps, chunk=steps)

    def info(self) -> dict:
        """Nothing beyond the record's ``engine``."""
        return {}

    def close(self) -> None:
        """Nothing to release."""


def make_backend(name: str):
    """A new backend object of the name ``name`` (:data:`BACKENDS`).

    Raises :class:`dem.DemInputError` for an unknown name, and for a backend whose package
    is not installed, with the command that installs it."""
    target = BACKENDS.get(name)
    if target is None:
        raise DemInputError(f"backend {name!r} is unknown; allowed: {sorted(BACKENDS)}")
    module, cls = target.split(":")
    try:
        return getattr(import_module(module), cls)()
    except ImportError as exc:
        raise DemInputError(
            f"--backend {name}: {exc}; install it with {INSTALL.get(name, 'pip')}"
        ) from None
