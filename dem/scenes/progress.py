"""What a run shows while it runs: the notice of a first compile and the progress bar."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from contextlib import contextmanager

from ..simulation import Simulation

_COMPILED = set()


@contextmanager
def compile_notice(sim: Simulation, show: bool):
    """Say so on stderr when the first chunk of a kind of step in this process loads or
    compiles its kernels (compiling takes about a minute once; later runs load the cache)."""
    tag = (sim.specialise, sim.model.ids, tuple(type(w).__name__ for w in sim.walls))
    if tag in _COMPILED or sim.p.n == 0:
        yield
        return
    t0 = time.perf_counter()
    if show:
        print(
            "dem: compiling kernels (first run only, about a minute; cached afterwards) ...",
            file=sys.stderr,
            flush=True,
        )
    yield
    _COMPILED.add(tag)
    if show:
        print(f"dem: kernels ready ({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)


class ProgressBar:
    """A tqdm bar of simulated time whose end is ``estimate(state)`` [s] (an estimate: the
    bar ends full at the real end)."""

    def __init__(self, sim: Simulation, state: dict, estimate: Callable[[dict], float]):
        from tqdm import tqdm

        self.estimate = estimate
        self.bar = tqdm(
            total=round(estimate(state), 6),
            unit="s(sim)",
            bar_format="{l_bar}{bar}| {n:.4f}/~{total:.4f} s sim (end estimated) "
            "[{elapsed}<{remaining}] {postfix}",
            dynamic_ncols=True,
        )
        self.update(sim, state)

    def update(self, sim: Simulation, state: dict) -> None:
        bar = self.bar
        bar.total = round(max(self.estimate(state), sim.time), 6)
        bar.n = round(sim.time, 6)
        bar.set_postfix_str(f"{state['phase']}, {sim.p.n} particles, {sim.steps} steps")

    def finish(self) -> None:
        """The real end: the bar ends full."""
        self.bar.total = self.bar.n
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()
