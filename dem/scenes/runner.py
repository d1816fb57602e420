"""The runner: drives a scene's phase list to the end with progress, checkpoints, VTK
snapshots and a result record.

The runner advances the simulation in fixed chunks of ``config.chunk`` steps and, after each
chunk, walks the phase list one step (:meth:`dem.scenes.phases.Phases.advance`). A chunk's
dynamics is the backend's (:mod:`dem.scenes.backend`, ``config.backend``): this engine, or
LAMMPS; everything between chunks is this module's and the scene's, whichever it is. All of a
scene's state lives in one JSON-able dict, saved with the simulation in every checkpoint;
chunk boundaries depend only on the step count, so a resumed run gives the same result as an
uninterrupted one (on LAMMPS the same to rounding: :mod:`dem_lammps.scene_backend`).
"""

from __future__ import annotations

import shutil
import socket
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numba
import numpy as np

from .. import __version__
from ..errors import DemInputError
from ..simulation import Simulation
from . import conditions
from .backend import make_backend
from .inputs import claim_folder
from .phases import DONE
from .progress import ProgressBar
from .signals import Interrupted, StopSignals
from .storage import load_checkpoint, read_result, save_checkpoint, write_json_atomic

if TYPE_CHECKING:
    from .scene import Scene


def new_state(first_phase: str) -> dict:
    """The state of a run that has not started: in ``first_phase``, nothing fed."""
    return dict(phase=first_phase, wall_s=0.0, inserted=0, chunks=0, vtk_next=0.0, phase_times={})


def run_scene(
    scene: Scene,
    out_dir: str | Path,
    resume: bool = True,
    progress: bool = True,
    stop_after_chunks: int | None = None,
) -> dict:
    """Run ``scene`` to the end, writing into ``out_dir``: ``inputs.json`` (the input record),
    ``checkpoint.npz``, VTK files, the scene's measurement files (the heap's PNG) and
    ``result.json``. Returns the result record.

    With ``resume`` an earlier run in ``out_dir`` continues from its checkpoint, or its
    result is returned when it finished, but only if its input record equals this run's
    (:func:`dem.scenes.inputs.claim_folder`); otherwise the run is refused. SIGINT and
    SIGTERM stop the run at the next chunk boundary with a checkpoint (:class:`Interrupted`);
    so does ``stop_after_chunks`` chunks of this call (tests). A run whose phases are not
    done after ``max_time`` of simulated time stops with :class:`dem.DemInputError` (and a
    checkpoint to inspect or resume), and so does one whose settle cannot end
    (:meth:`dem.scenes.scene.Scene.watch_free_twists`). A backend that cannot run the scene
    (``config.backend``, :meth:`check`) refuses it before anything is written.

    On several processes (``config.ranks`` > 1: LAMMPS on MPI ranks) this call claims the
    folder and launches the ranks (``backend.spawn``), each of which runs this function on
    the same arrays; only rank 0 writes files (``backend.root``), the others return an empty
    dict, and the checkpoint decisions and signals are agreed at every chunk boundary
    (``backend.agree``)."""
    cfg = scene.config
    phases = scene.phases
    backend = make_backend(cfg.backend)
    backend.check(scene)
    out = Path(out_dir)
    created = not out.exists()
    resumable = claim_folder(out, scene.input_record(), fresh=not resume)
    ckpt = out / "checkpoint.npz"
    if resumable and (out / "result.json").exists():
        backend.close()
        return read_result(out / "result.json")
    if backend.spawns(scene):  # the folder is claimed: the ranks resume or start in it
        backend.close()
        return backend.spawn(scene, out, progress, stop_after_chunks)
    rng = np.random.default_rng(cfg.seed)
    wall0 = time.perf_counter()
    try:
        resumed = resumable and ckpt.exists()
        if resumed:
            sim, state = load_checkpoint(ckpt)
            rng.bit_generator.state = state.pop("rng")
            if state["phase"] != DONE and state["phase"] not in phases.by_name:
                raise DemInputError(
                    f"{ckpt}: checkpoint in phase {state['phase']!r}, which "
                    f"{scene.name} does not have ({', '.join(phases.names())})"
                    "; use --fresh to start the run again"
                )
        else:
            sim, state = scene.build(), new_state(phases.first)
        backend.attach(scene, sim, ckpt if resumed else None)
    except DemInputError:
        backend.close()
        if created:
            shutil.rmtree(out, ignore_errors=True)
        raise

    root = backend.root  # the process that writes the files (one of several ranks: rank 0)

    def checkpoint(wall_start):
        s = dict(state)
        if wall_start is not None:
            s["wall_s"] = state["wall_s"] + time.perf_counter() - wall_start
        if root:
            save_checkpoint(ckpt, sim, s, rng, scene.name)
        backend.save(ckpt, sim)  # collective on several ranks

    series = _vtk_series(out, scene.name, resume=resumable and ckpt.exists()) if root else None
    if series is not None:
        # snapshots written after the checkpoint are written again by the resumed run
        series.entries = [e for e in series.entries if e[0] <= sim.time]
    bar = ProgressBar(sim, state, scene.estimate_end_time) if progress and root else None
    last_ckpt = time.perf_counter()
    chunks_now = 0
    with StopSignals(announce=root) as signals:
        try:
            while state["phase"] != DONE:
                t_chunk, before = time.perf_counter(), (sim.integrated, sim.rebuilds)
                phase_now, n_now = state["phase"], sim.p.n
                state["particle_steps"] = state.get("particle_steps", 0) + sim.p.n * cfg.chunk
                backend.advance(sim, cfg.chunk, progress)
                state["chunks"] += 1
                chunks_now += 1
                phases.advance(sim, state, rng)
                if cfg.vtk_every and sim.time >= state["vtk_next"]:
                    if series is not None:
                        series.write(sim)
                    state["vtk_next"] = sim.time + cfg.vtk_every
                if bar is not None:
                    bar.update(sim, state)
                _add_cost(state, phase_now, sim, n_now, cfg.chunk, before, t_chunk)
                running = state["phase"] != DONE
                stalled = state.pop("stalled", None)
                if stalled and running:
                    checkpoint(wall0)  # to inspect; a resumed run stops again
                    raise DemInputError(stalled)
                if sim.time > cfg.max_time and running:
                    checkpoint(wall0)  # to inspect or resume
                    raise DemInputError(
                        f"{scene.name}: phase {state['phase']!r} not finished after "
                        f"max_time = {cfg.max_time} s of simulated time; raise max_time "
                        f"or settle_speed (now {cfg.settle_speed} m/s)" + twist_hint(scene, sim)
                    )
                now = time.perf_counter()
                stop = stop_after_chunks is not None and chunks_now >= stop_after_chunks
                due = now - last_ckpt >= cfg.checkpoint_every
                due, received = backend.agree(due, signals.received)
                if (due or stop or received) and running:
                    checkpoint(wall0)
                    last_ckpt = now
                if received and running:
                    raise Interrupted(
                        f"{received} at t = {sim.time:.4g} s (simulated), phase "
                        f"{state['phase']!r}: checkpoint written to {ckpt}; run the same "
                        "command again to resume",
                        signal=received,
                    )
                if stop and running:
                    raise Interrupted(f"stopped after {chunks_now} chunks; resume from {ckpt}")
            if bar is not None:
                bar.finish()
        finally:
            if bar is not None:
                bar.close()
            backend_info = backend.info()
            backend.close()
    state["wall_s"] += time.perf_counter() - wall0
    if not root:
        return {}
    result = scene.measure(sim, state, out)
    record = result_record(scene, sim, state, result, backend_info)
    series.write(sim)
    checkpoint(None)
    write_json_atomic(out / "result.json", record)
    return record


#: a run record keeps between this many and twice as many samples of the active particles
MAX_ACTIVE_SAMPLES = 200


def twist_hint(scene, sim) -> str:
    """The cause of an unfinished settle when it is the free twist of EPSD rolling (a
    particle on one contact spinning about its normal, which nothing resists without a
    twisting model): a sentence naming the flag, or nothing."""
    if not conditions.twist_is_free(sim.model):
        return ""
    p, sel = sim.p, scene.measured(sim)
    fast, twisting, rate = conditions.free_twists(
        p.x[sel], p.r[sel], p.v[sel], p.w[sel], scene.config.settle_speed
    )
    if not twisting:
        return ""
    return (
        f"; {twisting} of the {fast} particles still faster hang on one contact and turn "
        f"only about its normal (up to {rate:.3g} rad/s), a twist that nothing resists "
        "under --rolling epsd: add --twisting marshall"
    )


def _add_cost(state, phase, sim, n, steps, before, t0):
    """Add one chunk to ``state["phase_cost"][phase]`` (wall time [s] of the chunk and its
    phase step, steps, particle-steps, particle-steps integrated, rebuilds) and a sample
    [simulated time s, particles, frozen particles] to ``state["active_samples"]``, thinned
    to every other sample whenever there are more than 2 :data:`MAX_ACTIVE_SAMPLES` (a
    long run's record stays short; the samples then thin out towards the start)."""
    cost = state.setdefault("phase_cost", {}).setdefault(
        phase, dict(wall_s=0.0, steps=0, particle_steps=0, integrated_steps=0, rebuilds=0)
    )
    cost["wall_s"] += time.perf_counter() - t0
    cost["steps"] += steps
    cost["particle_steps"] += n * steps
    cost["integrated_steps"] += sim.integrated - before[0]
    cost["rebuilds"] += sim.rebuilds - before[1]
    samples = state.setdefault("active_samples", [])
    samples.append([sim.time, int(sim.p.n), int(sim.frozen().sum())])
    if len(samples) > 2 * MAX_ACTIVE_SAMPLES:
        # keep the record short on long runs: every other sample, the latest always kept
        samples[:] = samples[-1::-2][::-1]


def phase_cost(state: dict) -> dict:
    """Per phase: wall time [s], steps, particle-steps, particle-steps integrated, their
    ratio (the active fraction), and neighbour-list rebuilds."""
    out = {}
    for name, c in state.get("phase_cost", {}).items():
        c = dict(c)
        c["active_fraction"] = (
            c["integrated_steps"] / c["particle_steps"] if c["particle_steps"] else 1.0
        )
        out[name] = c
    return out


def result_record(
    scene: Scene, sim: Simulation, state: dict, result: dict, backend_info: dict | None = None
) -> dict:
    """The record of a finished run: its key, status, inputs, the measurement, what the run
    cost, and the backend that ran the dynamics (``backend``, on ``ranks`` MPI ranks; with
    ``backend_info``, what the backend says of itself, e.g. LAMMPS's version and the cost
    of its restarts)."""
    extra, engine = {}, f"dem {__version__}"
    if backend_info:
        extra = dict(backend_info=backend_info)
        if "version" in backend_info:
            extra[f"{scene.config.backend}_version"] = backend_info["version"]
            # a sweep's row keeps only this: it says whose dynamics the run had
            engine += f", dynamics {scene.config.backend} {backend_info['version']}"
    return dict(
        backend=scene.config.backend,
        ranks=int(scene.config.ranks),
        **extra,
        scene=scene.name,
        key=scene.key(),
        status=result.get("status", "ok"),
        status_reason=result.get("status_reason", ""),
        inputs=scene.config.to_record(),
        result=result,
        particles_inserted=int(state["inserted"]),
        particles_left=int(sim.p.n),
        particles_removed=int(sim.removed),
        steps=int(sim.steps),
        particle_steps=int(state.get("particle_steps", 0)),
        integrated_particle_steps=int(sim.integrated),
        rebuilds=int(sim.rebuilds),
        freeze=None if sim.freeze is None else sim.freeze.to_dict(),
        phase_cost=phase_cost(state),
        active_samples=state.get("active_samples", []),
        simulated_time_s=float(sim.time),
        time_step_s=float(sim.dt),
        wall_time_s=float(state["wall_s"]),
        numba_threads=int(numba.get_num_threads()),
        phase_end_times_s=state["phase_times"],
        engine=engine,
        contact_model=sim.model.to_dict(),
        seed=scene.config.seed,
        host=socket.gethostname(),
    )


def _vtk_series(out: Path, name: str, resume: bool):
    from ..vtk import VTKSeries

    return VTKSeries(out / "vtk", name, resume=resume)
