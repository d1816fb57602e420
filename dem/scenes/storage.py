"""What a run writes and reads back: JSON written atomically, the checkpoint (simulation and
scene state) and the finished record."""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..errors import DemInputError
from ..simulation import Simulation


def write_json_atomic(path: str | Path, data) -> None:
    """Write JSON so that a crash leaves either the old or the new file, never half of one."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        json.dump(data, f, indent=2, default=_jsonable)
    os.replace(tmp, path)


def _jsonable(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if hasattr(o, "__dataclass_fields__"):
        return asdict(o)
    return str(o)


def save_checkpoint(
    path: str | Path, sim: Simulation, state: dict, rng: np.random.Generator, scene: str
) -> None:
    """Save the simulation with the scene's state and the random generator's state."""
    s = dict(state)
    s["rng"] = rng.bit_generator.state
    sim.save(path, extra={"state": s, "scene": scene})


def load_checkpoint(path: str | Path) -> tuple[Simulation, dict]:
    """The simulation and scene state of a checkpoint (the generator's state under
    ``state["rng"]``); an unreadable or truncated file raises :class:`DemInputError` that
    says to start again with ``--fresh``."""
    try:
        sim = Simulation.load(path)
        state = sim.extra["state"]
        state["rng"]
    except (
        DemInputError,
        zipfile.BadZipFile,
        EOFError,
        OSError,
        ValueError,
        KeyError,
        TypeError,
    ) as exc:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise DemInputError(
            f"{path}: unreadable checkpoint ({why}); use --fresh to start the run again"
        ) from None
    return sim, state


def read_result(path: str | Path) -> dict:
    """A finished run's record (``result.json``)."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise DemInputError(
            f"{path}: unreadable result ({exc}); use --fresh to run again"
        ) from None
