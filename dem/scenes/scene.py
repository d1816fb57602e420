"""The base class of the virtual experiments: what a scene is made of (geometry, a phase
list, a measurement) and the phase steps and stop conditions both scenes share.

A subclass defines ``name``, :meth:`Scene.build` (the walls and an empty simulation),
:meth:`Scene.phase_list` (its :class:`~dem.scenes.phases.Phase` objects in order),
:meth:`Scene.measure` and, for a feeding phase, ``feeder``, ``feed_budget`` and
:meth:`Scene.growth_mass`. :meth:`Scene.run` hands the scene to the runner
(:func:`dem.scenes.runner.run_scene`).
"""

from __future__ import annotations

from functools import cached_property
from pathlib import Path

import numpy as np

from ..particles import Particles
from ..simulation import Simulation
from . import conditions
from .config import SceneConfig
from .feeder import Feeder
from .inputs import input_key, input_record
from .phases import Phase, Phases


class Scene:
    """Base class of the virtual experiments (see the module's docstring)."""

    name = "scene"
    #: the scene's feeder (a feeding scene sets it in ``__init__``)
    feeder: Feeder
    #: the most mass the feeder inserts in all [kg]
    feed_budget: float
    #: the scene's walls
    walls: tuple = ()

    def __init__(self, config: SceneConfig):
        self.config = config.validate()

    # --- to be provided by subclasses
    def build(self) -> Simulation:
        """The scene's geometry and an empty simulation (the feeder adds the particles)."""
        raise NotImplementedError

    def phase_list(self) -> list[Phase]:
        """The scene's phases in order (see :mod:`dem.scenes.phases`)."""
        raise NotImplementedError

    def measure(self, sim: Simulation, state: dict, out_dir: Path) -> dict:
        """The measurement of the final state: the ``result`` of the run's record."""
        raise NotImplementedError

    def growth_mass(self, sim: Simulation) -> float:
        """The mass [kg] whose growth the feeding phase watches (the heap, the cup)."""
        raise NotImplementedError

    def measured(self, sim: Simulation) -> np.ndarray:
        """Mask of the particles the measurement uses (all, unless a scene says less)."""
        return np.ones(sim.p.n, dtype=bool)

    def estimate_end_time(self, state: dict) -> float:
        """A guess of the simulated time at the end [s], for the progress bar's ETA."""
        return self.config.max_time

    @cached_property
    def phases(self) -> Phases:
        """The checked phase list of :meth:`phase_list`."""
        return Phases(self.phase_list())

    def empty_simulation(self, lo: tuple, hi: tuple) -> Simulation:
        """A simulation of the scene's walls and materials in the box [lo, hi] [m], with no
        particles yet (the feeder adds them)."""
        c = self.config
        ms = c.materials()
        empty = Particles.spheres(np.zeros((0, 3)), np.zeros(0), 0, ms)
        return Simulation(
            empty,
            ms,
            c.time_step(),
            (lo, hi),
            self.walls,
            model=c.contact_model(),
            skin=0.2 * c.psd.d_min / 2,
            freeze=c.freezing(),
        )

    # --- shared phase steps
    def feed(self, sim: Simulation, state: dict, rng: np.random.Generator, budget: float) -> float:
        """Run the scene's feeder for one chunk, at most ``budget`` kg; keeps the fed mass
        and the insertion count in ``state``; returns the total fed mass [kg]."""
        n0 = sim.p.n
        fed = state.get("fed_mass", 0.0) + self.feeder.feed(
            sim, state, rng, self.config.psd, self.config.chunk * sim.dt, budget=budget
        )
        state["inserted"] += sim.p.n - n0
        state["fed_mass"] = fed
        return fed

    def sample_growth(self, sim: Simulation, state: dict) -> None:
        """Sample :meth:`growth_mass` into ``state["growth_samples"]`` once per
        ``growth_window`` of simulated time."""
        if sim.time >= state.get("next_sample", 0.0):
            state.setdefault("growth_samples", []).append([sim.time, self.growth_mass(sim)])
            state["next_sample"] = sim.time + self.config.growth_window

    def feed_step(self, sim: Simulation, state: dict, rng: np.random.Generator) -> None:
        """A feeding phase's step: feed what is left of ``feed_budget``, then sample the
        growth."""
        self.feed(sim, state, rng, self.feed_budget - state.get("fed_mass", 0.0))
        self.sample_growth(sim, state)

    def settle_step(self, sim: Simulation, state: dict, rng: np.random.Generator) -> None:
        """A settling phase's step: the largest speed of the particles the measurement uses
        (:meth:`measured`) into ``state["settled_speed"]``, then :meth:`watch_free_twists`."""
        sel = self.measured(sim)
        state["settled_speed"] = conditions.max_speed(sim.p.v[sel])
        self.watch_free_twists(sim, state, sel)

    def watch_free_twists(self, sim: Simulation, state: dict, sel: np.ndarray) -> None:
        """Stop a settle that cannot end. Under EPSD rolling without a twisting model a
        particle on one contact that spins about its normal never slows down
        (:func:`~dem.scenes.conditions.free_twisters`). When at every chunk boundary for
        :data:`~dem.scenes.conditions.TWIST_STALL` of simulated time every particle of
        ``sel`` faster than ``settle_speed`` has been a free twister, and the fastest twist
        has kept at least half its rate, ``state["stalled"]`` gets the reason and the flag
        to change (the runner stops the run with it). Which particles are the fast ones may
        change: a pair pivoting on one contact crosses ``settle_speed`` back and forth. The
        watch lives in ``state["twist_watch"]`` (start time, first rate, persistent ids
        seen)."""
        limit = self.config.settle_speed
        if not conditions.twist_is_free(sim.model) or state["settled_speed"] < limit:
            state.pop("twist_watch", None)  # a model that resists the twist costs nothing
            return
        p = sim.p
        fast, idx, rates = conditions.free_twisters(p.x[sel], p.r[sel], p.v[sel], p.w[sel], limit)
        if not 0 < fast <= conditions.TWIST_LOOK or len(idx) < fast:
            state.pop("twist_watch", None)
            return
        ids, rate = [int(i) for i in p.ids[sel][idx]], float(rates.max())
        watch = state.get("twist_watch")
        if watch is None or rate < 0.5 * watch["rate"]:
            state["twist_watch"] = dict(since=sim.time, rate=rate, ids=sorted(ids))
            return
        watch["ids"] = sorted(set(watch["ids"]) | set(ids))
        held = sim.time - watch["since"]
        if held >= conditions.TWIST_STALL:
            state["stalled"] = (
                f"{self.name}: the settle cannot end (free twists); for {1e3 * held:.3g} ms "
                f"of simulated time (to t = {sim.time:.4g} s) the only particles faster than "
                f"settle_speed = {limit:g} m/s have been free twisters ({len(watch['ids'])} "
                "in all), each hanging on one contact and turning only about its normal (up "
                f"to {rate:.3g} rad/s), a twist that nothing resists under --rolling epsd: "
                "add --twisting marshall"
            )

    # --- stop conditions: named predicates of (sim, state)
    def stopped_growing(self, sim: Simulation, state: dict) -> bool:
        """The watched mass grew by less than ``growth_tol`` over the last
        ``growth_window`` (:func:`dem.scenes.conditions.stopped_growing`)."""
        return conditions.stopped_growing(state.get("growth_samples", []), self.config.growth_tol)

    def budget_spent(self, sim: Simulation, state: dict) -> bool:
        """What is left of ``feed_budget`` is less than a mean particle."""
        return conditions.budget_spent(
            self.feed_budget - state.get("fed_mass", 0.0),
            Feeder.mean_particle_mass(sim, self.config.psd),
        )

    def feeder_blocked(self, sim: Simulation, state: dict) -> bool:
        """The powder has piled up into the feeder: what it could not insert has grown
        beyond five chunks of its rate and twenty mean particles."""
        return conditions.feeder_blocked(
            Feeder.pending_mass(sim, state),
            self.feeder.rate,
            self.config.chunk,
            sim.dt,
            Feeder.mean_particle_mass(sim, self.config.psd),
        )

    def settled(self, sim: Simulation, state: dict) -> bool:
        """Every particle the measurement uses is slower than ``settle_speed``."""
        return conditions.slower_than(state["settled_speed"], self.config.settle_speed)

    # --- identity and running
    def input_record(self) -> dict:
        """The full input record of this run (:func:`dem.scenes.inputs.input_record`)."""
        return input_record(self.name, self.config)

    def key(self) -> str:
        """Short hash of the input record: names the default run folder, keys sweep rows."""
        return input_key(self.input_record())

    def run(
        self,
        out_dir: str | Path,
        resume: bool = True,
        progress: bool = True,
        stop_after_chunks: int | None = None,
    ) -> dict:
        """Run the scene to the end in ``out_dir`` and return the result record
        (:func:`dem.scenes.runner.run_scene`, which documents the files, resuming and
        interrupts)."""
        from .runner import run_scene

        return run_scene(
            self, out_dir, resume=resume, progress=progress, stop_after_chunks=stop_after_chunks
        )
