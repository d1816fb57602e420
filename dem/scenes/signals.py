"""Stopping a run cleanly: SIGINT and SIGTERM become a checkpoint at the next chunk boundary
and an :class:`Interrupted` exception."""

from __future__ import annotations

import signal
import sys
import threading


class Interrupted(Exception):
    """Raised by :meth:`dem.scenes.Scene.run` on SIGINT or SIGTERM, or when
    ``stop_after_chunks`` is reached (tests, dry runs); the checkpoint written just before
    lets the run resume. ``signal`` names the signal, or is None."""

    def __init__(self, message: str, signal: str | None = None):
        super().__init__(message)
        self.signal = signal


class StopSignals:
    """While active (main thread only), SIGINT and SIGTERM set :attr:`received` to the
    signal's name instead of stopping the process, so that the runner can checkpoint at the
    next chunk boundary. A second SIGINT aborts at once (KeyboardInterrupt). ``announce``:
    say so on stderr (one of several MPI ranks leaves it to rank 0)."""

    SIGNALS = ("SIGINT", "SIGTERM")

    def __init__(self, announce: bool = True):
        self.received: str | None = None
        self.announce = announce
        self._old = {}

    def _handle(self, signum, frame):
        name = signal.Signals(signum).name
        if self.received == "SIGINT" and name == "SIGINT":
            raise KeyboardInterrupt
        self.received = name
        if not self.announce:
            return
        print(
            f"\n{name}: stopping at the next chunk boundary with a checkpoint "
            "(Ctrl-C again aborts without one)",
            file=sys.stderr,
            flush=True,
        )

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            for name in self.SIGNALS:
                sig = getattr(signal, name)
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc) -> bool:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old.clear()
        return False
