"""A scene is a list of phases (MercuryDPM's calibration drivers do the same).

A :class:`Phase` has a name, a ``step`` that runs after every chunk of simulation steps
(it may insert or delete particles and update the scene's state), its stop conditions
(``done``: named predicates, :class:`Stop`, tried in order) and the name of the phase that
follows it (``next``, or :data:`DONE`). :class:`Phases` checks a list of them and walks it:
:meth:`Phases.advance` runs the current phase's step and, when one of its stop conditions
holds, records why (under the phase's ``reason_key``) and when, and moves to the next
phase. The state is a JSON-able dict saved in every checkpoint; the current phase is kept
by name, so a resumed run continues where it stopped.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import DemInputError
from ..simulation import Simulation

#: the name that ends a scene's phase list
DONE = "done"

#: a phase's step: ``step(sim, state, rng)``, after each chunk
Step = Callable[[Simulation, dict, np.random.Generator], None]

#: a stop condition: ``test(sim, state)``, true when the phase is over
Test = Callable[[Simulation, dict], bool]


@dataclass(frozen=True)
class Stop:
    """A named stop condition: the phase ends when ``test(sim, state)`` holds, and
    ``reason`` says why (it lands in the state and the result record)."""

    reason: str
    test: Test


@dataclass(frozen=True)
class Phase:
    """One phase of a scene (see the module's docstring)."""

    name: str
    step: Step
    done: tuple[Stop, ...]
    next: str
    reason_key: str | None = None

    def stop_reason(self, sim: Simulation, state: dict) -> str | None:
        """The reason of the first stop condition that holds now, or None."""
        for stop in self.done:
            if stop.test(sim, state):
                return stop.reason
        return None


class Phases:
    """A checked phase list: names unique and not :data:`DONE`, every phase with at least one
    stop condition, every ``next`` a phase of the list or :data:`DONE`, and :data:`DONE`
    reached by following ``next`` from the first phase."""

    def __init__(self, phases: Sequence[Phase]):
        self.list = tuple(phases)
        self.by_name = {p.name: p for p in self.list}
        if not self.list:
            raise ValueError("a scene needs at least one phase")
        if len(self.by_name) != len(self.list) or DONE in self.by_name:
            raise ValueError(
                f"phase names must be unique and not {DONE!r}: {[p.name for p in self.list]}"
            )
        for p in self.list:
            if not p.done:
                raise ValueError(f"phase {p.name!r} has no stop condition")
            if p.next != DONE and p.next not in self.by_name:
                raise ValueError(f"phase {p.name!r} is followed by unknown {p.next!r}")
        seen, name = set(), self.list[0].name
        while name != DONE:
            if name in seen:
                raise ValueError(f"the phases loop without reaching {DONE!r}: {sorted(seen)}")
            seen.add(name)
            name = self.by_name[name].next

    @property
    def first(self) -> str:
        return self.list[0].name

    def __iter__(self) -> Iterator[Phase]:
        return iter(self.list)

    def __len__(self) -> int:
        return len(self.list)

    def __getitem__(self, name: str) -> Phase:
        try:
            return self.by_name[name]
        except KeyError:
            raise DemInputError(
                f"unknown phase {name!r}; this scene's phases: {list(self.by_name)}"
            ) from None

    def names(self) -> list[str]:
        return [p.name for p in self.list]

    def advance(self, sim: Simulation, state: dict, rng: np.random.Generator) -> str:
        """One chunk boundary: the current phase's step, then its stop conditions; on a stop
        its reason goes to ``state[reason_key]``, the phase's end time to
        ``state["phase_times"]`` and the next phase to ``state["phase"]``. Returns the phase
        the run is in now (:data:`DONE` stays done)."""
        if state["phase"] == DONE:
            return DONE
        phase = self[state["phase"]]
        phase.step(sim, state, rng)
        reason = phase.stop_reason(sim, state)
        if reason is not None:
            if phase.reason_key:
                state[phase.reason_key] = reason
            state.setdefault("phase_times", {})[phase.name] = sim.time
            state["phase"] = phase.next
        return state["phase"]
