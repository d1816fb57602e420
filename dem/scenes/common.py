"""What both virtual experiments share: the powder and contact inputs, the feeder, and the
runner that drives a scene's phases with progress, checkpoints, VTK snapshots and a result
record.

A scene is a list of phases (MercuryDPM's calibration drivers do the same). The runner
advances the simulation in fixed chunks of steps and, after each chunk, calls the current
phase, which may insert or delete particles and returns the next phase's name. All of a
scene's state lives in one JSON-able dict (``state``), saved with the simulation in every
checkpoint; chunk boundaries depend only on the step count, so a resumed run gives the same
result as an uninterrupted one.
"""

import json
import math
import os
import shutil
import signal
import socket
import tempfile
import threading
import time
import sys
import zipfile
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numba
import numpy as np

from .. import __version__
from ..errors import DemInputError
from ..materials import Interaction, Material, MaterialSet
from ..models import ContactModel
from ..particles import Particles, insert_random
from ..psd import LogNormalPSD
from ..simulation import Simulation
from ..timestep import time_step
from ..units import check_range
from .inputs import claim_folder, input_key, input_record


@dataclass(frozen=True)
class PowderSpec:
    """A powder for the scenes: its solid (real E), number-based PSD of diameters, and the
    sliding friction and restitution of its particle-particle and particle-wall pairs."""

    name: str
    material: Material
    psd: LogNormalPSD
    mu_s: float
    c_res: float
    wall_mu_s: float = None
    wall_c_res: float = None
    wall_material: Material = None

    def materials(self, mu_r, w_jkr, e_scale):
        """The scene's MaterialSet: the powder and the wall material, E scaled by
        ``e_scale``, with the pair interactions (mu_r and w_jkr are the calibration inputs)."""
        powder = self.material.scaled(e_scale)
        wall = (self.wall_material or Material("wall", self.material.youngs_modulus,
                                               self.material.poisson_ratio,
                                               self.material.density)).scaled(e_scale)
        wall = Material("wall", wall.youngs_modulus, wall.poisson_ratio, wall.density)
        pp = Interaction(self.mu_s, mu_r, self.c_res, w_jkr)
        pw = Interaction(self.mu_s if self.wall_mu_s is None else self.wall_mu_s, mu_r,
                         self.c_res if self.wall_c_res is None else self.wall_c_res, w_jkr)
        return MaterialSet([Material(self.name, powder.youngs_modulus, powder.poisson_ratio,
                                     powder.density), wall],
                           {(self.name, self.name): pp, (self.name, "wall"): pw})


def alsi10mg():
    """The paper's AlSi10Mg powder from the shipped tables, for defaults and tests."""
    return powder_spec("AlSi10Mg")


def powder_spec(name):
    """The scenes' view of a shipped powder (``datasets/powders``, :mod:`dem.powders`): its
    solid, PSD, sliding friction and restitution. The walls get the powder's own material
    and coefficients (the paper does not state the wall material of its scenes)."""
    from ..powders import powder

    pw = powder(name)
    return PowderSpec(pw.name, pw.material, pw.psd, mu_s=pw.mu_s, c_res=pw.c_res)


@dataclass
class SceneConfig:
    """Inputs shared by the scenes; every field has the paper's value as default.

    Attributes
    ----------
    mu_r, w_jkr : float
        Rolling friction [-] and JKR surface energy [J/m^2] (the calibration inputs).
    e_scale : float
        E_sim / E_real (paper: 1e-3).
    dt_fraction : float
        f = T_sim / T_r (paper: 0.4).
    scale : float
        Scene scale factor on every geometric size (1 = the paper's geometry).
    coarse_graining : float
        k: radii multiplied by k and w_jkr by k^2 (SPEC section 3).
    settle_speed : float
        "Settled" when the fastest particle in the scene is slower than this [m/s].
    max_time : float
        Simulated time [s] after which an unfinished run stops with an error.
    chunk : int
        Steps between two phase checks.
    checkpoint_every : float
        Wall-clock seconds between checkpoints (at most about this much work is lost when a
        run is killed; SIGINT and SIGTERM checkpoint before they stop it).
    vtk_every : float or None
        Simulated seconds between VTK snapshots (None: only the final state).
    seed : int
        Seed of every random choice (PSD draws, insertion).
    cohesion : str
        The cohesion model of :class:`dem.ContactModel`, which sets the load of the sliding
        and rolling limits of a JKR contact: ``"jkr-thornton"`` (``|F_n + 2 F_c|``, as LAMMPS;
        the default), ``"jkr"`` (the net JKR force, eq. 16 as printed: no heap forms) or
        ``"jkr-overlap"`` (the Hertz force of the overlap). See ``docs/dem_engine.md``.
    growth_window, growth_tol : float
        Feeding stops once the scene's measured mass (the heap; the cup below its rim) grew
        by less than ``growth_tol`` (relative) over the last ``growth_window`` [s] of
        simulated time.
    """

    powder: PowderSpec = field(default_factory=alsi10mg)
    mu_r: float = 0.05
    w_jkr: float = 1e-3
    e_scale: float = 1e-3
    dt_fraction: float = 0.4
    scale: float = 1.0
    coarse_graining: float = 1.0
    settle_speed: float = 5e-3
    max_time: float = 2.0
    chunk: int = 2000
    checkpoint_every: float = 60.0
    vtk_every: float = None
    seed: int = 0
    cohesion: str = "jkr-thornton"
    rolling: str = "cdt"
    growth_window: float = 0.02
    growth_tol: float = 0.01

    #: a scene's own settings that must be > 0 (checked by :meth:`validate`)
    _positive = ()

    def validate(self):
        self.contact_model()
        for name in self._positive + ("growth_window", "growth_tol"):
            check_range(getattr(self, name), name, 0.0, low_open=True)
        check_range(self.mu_r, "mu_r", 0.0)
        check_range(self.w_jkr, "w_jkr [J/m^2]", 0.0)
        check_range(self.e_scale, "e_scale", 0.0, 1.0, low_open=True)
        check_range(self.dt_fraction, "dt_fraction", 0.0, 1.0, low_open=True)
        check_range(self.scale, "scale", 0.0, low_open=True)
        check_range(self.coarse_graining, "coarse_graining", 1.0)
        check_range(self.settle_speed, "settle_speed [m/s]", 0.0, low_open=True)
        check_range(self.max_time, "max_time [s]", 0.0, low_open=True)
        if int(self.chunk) < 1:
            raise DemInputError(f"chunk = {self.chunk!r} must be >= 1 [steps]")
        return self

    @property
    def psd(self):
        """The PSD with coarse graining applied (diameters x k)."""
        k = self.coarse_graining
        p = self.powder.psd
        return LogNormalPSD(p.median * k, p.gsd, p.d_min * k, p.d_max * k)

    def materials(self):
        # coarse graining keeps the cohesion-to-weight ratio: w_jkr x k^2 (SPEC section 3)
        return self.powder.materials(self.mu_r, self.w_jkr * self.coarse_graining ** 2,
                                     self.e_scale)

    def contact_model(self):
        """The paper's contact model with this scene's cohesion model."""
        return ContactModel(cohesion=self.cohesion, rolling=self.rolling)

    def time_step(self):
        return time_step(self.dt_fraction, self.psd.d_min / 2, self.materials().materials)

    def scaled_feed_rate(self):
        """Feed rate [kg/s] of a scene's ``feed_rate`` (given at scale 1): the powder's mass
        grows as scale^3 and its fall time as sqrt(scale), so the rate scales as scale^2.5
        to keep the filling time in proportion."""
        return self.feed_rate * self.scale ** 2.5

    def to_record(self):
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "powder"}
        d["powder"] = self.powder.name
        return d


@dataclass
class Feeder:
    """Inserts particles from a PSD into a vertical cylinder region at a mass rate.

    centre : (x, y) of the region's axis [m]; radius [m]; z0, z1 : its height range [m];
    rate : mass per simulated second [kg/s]; speed : least initial downward speed [m/s];
    fill : solid fraction of the stream leaving the region. The particles start at
    :meth:`exit_speed`, fast enough for ``rate`` to pass the region's cross-section at
    ``fill`` (random insertion reaches about 0.3), so the region never clogs.
    """

    centre: tuple
    radius: float
    z0: float
    z1: float
    rate: float
    speed: float = 0.0
    fill: float = 0.2

    def exit_speed(self, density):
        """Initial downward speed [m/s] of the inserted particles (solid ``density`` kg/m^3)."""
        return max(self.speed, self.rate / (self.fill * density * math.pi * self.radius ** 2))

    @staticmethod
    def mean_particle_mass(sim, psd, mat_id=0):
        """Mean particle mass [kg] of the PSD: a budget below it is complete."""
        return sim.materials.materials[mat_id].density * psd.mean_volume()

    def feed(self, sim, state, rng, psd, dt_feed, mat_id=0, budget=np.inf):
        """Insert about ``rate * dt_feed`` kg where there is room, at most ``budget`` kg in
        all (counting what waits); returns the mass inserted [kg].

        Diameters are drawn from the PSD into a queue (``state["feed_pending"]``); those that
        find no room wait for the next call. The inserted sizes thus follow the PSD however
        crowded the region is: keeping only what fits of each draw would favour the large
        particles, which random insertion places first."""
        rho = sim.materials.materials[mat_id].density
        mean_mass = rho * psd.mean_volume()
        pending = np.asarray(state.get("feed_pending", []), dtype=float)
        credit = state.get("feed_credit", 0.0) + self.rate * dt_feed
        room = budget - rho * math.pi / 6.0 * float(np.sum(pending ** 3))
        n = max(0, int(min(credit, room) / mean_mass))
        state["feed_credit"] = min(credit - n * mean_mass, mean_mass)
        d = np.sort(np.concatenate([pending, psd.sample(n, rng)]))[::-1]
        if d.size == 0:
            state["feed_pending"] = []
            return 0.0
        lo = (self.centre[0] - self.radius, self.centre[1] - self.radius, self.z0)
        hi = (self.centre[0] + self.radius, self.centre[1] + self.radius, self.z1)
        near = (np.abs(sim.p.x[:, 2] - 0.5 * (self.z0 + self.z1)) < 0.5 * (self.z1 - self.z0)
                + 2 * psd.d_max)
        x, r = insert_random(lo, hi, d, rng, sim.p.x[near], sim.p.r[near], cylinder=True,
                             max_tries=200, require_all=False)
        if len(r):
            v = np.zeros((len(r), 3))
            v[:, 2] = -self.exit_speed(rho)
            sim.add(Particles.spheres(x, r, mat_id, sim.materials, v=v))
        # insert_random places the largest first and stops at the first that finds no room
        state["feed_pending"] = d[len(r):].tolist()
        return float(np.sum(rho * 4.0 / 3.0 * math.pi * r ** 3))

    @staticmethod
    def pending_mass(sim, state, mat_id=0):
        """Mass [kg] of the drawn particles still waiting for room."""
        rho = sim.materials.materials[mat_id].density
        return rho * math.pi / 6.0 * float(np.sum(np.asarray(state.get("feed_pending", [])) ** 3))


def write_json_atomic(path, data):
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


class Interrupted(Exception):
    """Raised by :meth:`Scene.run` on SIGINT or SIGTERM, or when ``stop_after_chunks`` is
    reached (tests, dry runs); the checkpoint written just before lets the run resume.
    ``signal`` names the signal, or is None."""

    def __init__(self, message, signal=None):
        super().__init__(message)
        self.signal = signal


class StopSignals:
    """While active (main thread only), SIGINT and SIGTERM set :attr:`received` to the
    signal's name instead of stopping the process, so that the runner can checkpoint at the
    next chunk boundary. A second SIGINT aborts at once (KeyboardInterrupt)."""

    SIGNALS = ("SIGINT", "SIGTERM")

    def __init__(self):
        self.received = None
        self._old = {}

    def _handle(self, signum, frame):
        name = signal.Signals(signum).name
        if self.received == "SIGINT" and name == "SIGINT":
            raise KeyboardInterrupt
        self.received = name
        print(f"\n{name}: stopping at the next chunk boundary with a checkpoint "
              "(Ctrl-C again aborts without one)", file=sys.stderr, flush=True)

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for name in self.SIGNALS:
                sig = getattr(signal, name)
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old.clear()
        return False


_COMPILED = set()


@contextmanager
def compile_notice(sim, show):
    """Say so on stderr when the first chunk of a kind of step in this process loads or
    compiles its kernels (compiling takes about a minute once; later runs load the cache)."""
    tag = (sim.specialise, sim.model.ids, tuple(type(w).__name__ for w in sim.walls))
    if tag in _COMPILED or sim.p.n == 0:
        yield
        return
    t0 = time.perf_counter()
    if show:
        print("dem: compiling kernels (first run only, about a minute; cached afterwards) ...",
              file=sys.stderr, flush=True)
    yield
    _COMPILED.add(tag)
    if show:
        print(f"dem: kernels ready ({time.perf_counter() - t0:.0f} s)", file=sys.stderr,
              flush=True)


def load_checkpoint(path):
    """The simulation and scene state of a checkpoint; an unreadable or truncated file
    raises :class:`DemInputError` that says to start again with ``--fresh``."""
    try:
        sim = Simulation.load(path)
        state = sim.extra["state"]
        state["rng"]
    except (DemInputError, zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError,
            TypeError) as exc:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise DemInputError(f"{path}: unreadable checkpoint ({why}); use --fresh to start "
                            "the run again") from None
    return sim, state


def read_result(path):
    """A finished run's record (``result.json``)."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise DemInputError(f"{path}: unreadable result ({exc}); use --fresh to run again") \
            from None


class Scene:
    """Base class of the virtual experiments: subclasses define ``name``, :meth:`build`
    (geometry and an empty simulation), ``phases`` (method names in order) and
    :meth:`measure`."""

    name = "scene"
    phases = ()

    def __init__(self, config):
        self.config = config.validate()

    # --- to be provided by subclasses
    def build(self):
        raise NotImplementedError

    def measure(self, sim, state, out_dir):
        raise NotImplementedError

    def estimate_end_time(self, state):
        """A guess of the simulated time at the end [s], for the progress bar's ETA."""
        return self.config.max_time

    def empty_simulation(self, lo, hi):
        """A simulation of the scene's walls and materials in the box [lo, hi] [m], with no
        particles yet (the feeder adds them)."""
        c = self.config
        ms = c.materials()
        empty = Particles.spheres(np.zeros((0, 3)), np.zeros(0), 0, ms)
        return Simulation(empty, ms, c.time_step(), (lo, hi), self.walls,
                          model=c.contact_model(), skin=0.2 * c.psd.d_min / 2)

    # --- shared phase steps
    def feed(self, sim, state, rng, budget):
        """Run the scene's feeder for one chunk, at most ``budget`` kg; keeps the fed mass
        and the insertion count in ``state``; returns the total fed mass [kg]."""
        n0 = sim.p.n
        fed = state.get("fed_mass", 0.0) + self.feeder.feed(
            sim, state, rng, self.config.psd, self.config.chunk * sim.dt, budget=budget)
        state["inserted"] += sim.p.n - n0
        state["fed_mass"] = fed
        return fed

    def stopped_growing(self, sim, state, mass):
        """Sample ``mass()`` [kg] once per ``growth_window`` of simulated time; True once it
        grew by less than ``growth_tol`` (relative) over the last window."""
        c = self.config
        if sim.time >= state.get("next_sample", 0.0):
            state.setdefault("growth_samples", []).append([sim.time, mass()])
            state["next_sample"] = sim.time + c.growth_window
        s = state.get("growth_samples", [])
        return len(s) >= 3 and s[-1][1] > 0 and s[-1][1] - s[-2][1] < c.growth_tol * s[-1][1]

    def feed_stop_reason(self, sim, state, left, blocked):
        """Why the feeding ends now, or None: ``left`` [kg] of the budget is less than a
        particle ("fed mass reached"), or the powder has piled up into the feeder (what it
        could not insert has grown beyond five chunks of its rate and twenty mean
        particles; the reason given is ``blocked``)."""
        c = self.config
        mean = Feeder.mean_particle_mass(sim, c.psd)
        if left < mean:
            return "fed mass reached"
        if Feeder.pending_mass(sim, state) > max(5 * self.feeder.rate * c.chunk * sim.dt,
                                                 20 * mean):
            return blocked
        return None

    def measured(self, sim):
        """Mask of the particles the measurement uses (all, unless a scene says less)."""
        return np.ones(sim.p.n, dtype=bool)

    def phase_settle(self, sim, state, rng):
        """Settled when every particle the measurement uses (:meth:`measured`: on the table,
        inside the cup) is slower than ``settle_speed``."""
        v = sim.p.v[self.measured(sim)]
        speed = float(np.sqrt((v ** 2).sum(axis=1)).max()) if len(v) else 0.0
        if speed < self.config.settle_speed:
            state["settled_speed"] = speed
            return "done"
        return "settle"

    # --- the runner
    def input_record(self):
        """The full input record of this run (:func:`dem.scenes.inputs.input_record`)."""
        return input_record(self.name, self.config)

    def key(self):
        """Short hash of the input record: names the default run folder, keys sweep rows."""
        return input_key(self.input_record())

    def run(self, out_dir, resume=True, progress=True, stop_after_chunks=None):
        """Run the scene to the end, writing into ``out_dir``: ``inputs.json`` (the input
        record), ``checkpoint.npz``, VTK files, the PNG of the measurement and
        ``result.json``. Returns the result record.

        With ``resume`` an earlier run in ``out_dir`` continues from its checkpoint, or its
        result is returned when it finished, but only if its input record equals this run's
        (:func:`dem.scenes.inputs.claim_folder`); otherwise the run is refused. SIGINT and
        SIGTERM stop the run at the next chunk boundary with a checkpoint
        (:class:`Interrupted`)."""
        cfg = self.config
        out = Path(out_dir)
        created = not out.exists()
        record_in = self.input_record()
        resumable = claim_folder(out, record_in, fresh=not resume)
        ckpt = out / "checkpoint.npz"
        if resumable and (out / "result.json").exists():
            return read_result(out / "result.json")
        rng = np.random.default_rng(cfg.seed)
        wall0 = time.perf_counter()
        try:
            if resumable and ckpt.exists():
                sim, state = load_checkpoint(ckpt)
                rng.bit_generator.state = state.pop("rng")
            else:
                sim, state = self.build(), {}
                state.update(phase=self.phases[0], wall_s=0.0, inserted=0, chunks=0,
                             vtk_next=0.0, phase_times={})
        except DemInputError:
            if created:
                shutil.rmtree(out, ignore_errors=True)
            raise
        series = self._vtk_series(out, resume=resumable and ckpt.exists())
        # snapshots written after the checkpoint are written again by the resumed run
        series.entries = [e for e in series.entries if e[0] <= sim.time]
        bar = self._progress_bar(progress, sim, state)
        last_ckpt = time.perf_counter()
        chunks_now = 0
        with StopSignals() as signals:
            try:
                while state["phase"] != "done":
                    state["particle_steps"] = (state.get("particle_steps", 0)
                                               + sim.p.n * cfg.chunk)
                    with compile_notice(sim, progress):
                        sim.run(cfg.chunk, chunk=cfg.chunk)
                    state["chunks"] += 1
                    chunks_now += 1
                    nxt = getattr(self, "phase_" + state["phase"])(sim, state, rng)
                    if nxt != state["phase"]:
                        state["phase_times"][state["phase"]] = sim.time
                        state["phase"] = nxt
                    if cfg.vtk_every and sim.time >= state["vtk_next"]:
                        series.write(sim)
                        state["vtk_next"] = sim.time + cfg.vtk_every
                    if bar is not None:
                        self._update_bar(bar, sim, state)
                    if sim.time > cfg.max_time and state["phase"] != "done":
                        self._checkpoint(sim, state, rng, ckpt, wall0)  # inspect or resume
                        raise DemInputError(
                            f"{self.name}: phase {state['phase']!r} not finished after "
                            f"max_time = {cfg.max_time} s of simulated time; raise max_time "
                            f"or settle_speed (now {cfg.settle_speed} m/s)")
                    now = time.perf_counter()
                    stop = stop_after_chunks is not None and chunks_now >= stop_after_chunks
                    if (now - last_ckpt >= cfg.checkpoint_every or stop
                            or signals.received) and state["phase"] != "done":
                        self._checkpoint(sim, state, rng, ckpt, wall0)
                        last_ckpt = now
                    if signals.received and state["phase"] != "done":
                        raise Interrupted(
                            f"{signals.received} at t = {sim.time:.4g} s (simulated), phase "
                            f"{state['phase']!r}: checkpoint written to {ckpt}; run the same "
                            "command again to resume", signal=signals.received)
                    if stop and state["phase"] != "done":
                        raise Interrupted(f"stopped after {chunks_now} chunks; resume from "
                                          f"{ckpt}")
                if bar is not None:
                    bar.total = bar.n  # the real end: the bar ends full
                    bar.refresh()
            finally:
                if bar is not None:
                    bar.close()
        state["wall_s"] += time.perf_counter() - wall0
        result = self.measure(sim, state, out)
        record = self._record(sim, state, result)
        series.write(sim)
        self._checkpoint(sim, state, rng, ckpt, None)
        write_json_atomic(out / "result.json", record)
        return record

    def _checkpoint(self, sim, state, rng, path, wall0):
        s = dict(state)
        if wall0 is not None:
            s["wall_s"] = state["wall_s"] + time.perf_counter() - wall0
        s["rng"] = rng.bit_generator.state
        sim.save(path, extra={"state": s, "scene": self.name})

    def _record(self, sim, state, result):
        return dict(scene=self.name, key=self.key(), status=result.get("status", "ok"),
                    status_reason=result.get("status_reason", ""),
                    inputs=self.config.to_record(), result=result,
                    particles_inserted=int(state["inserted"]),
                    particles_left=int(sim.p.n), particles_removed=int(sim.removed),
                    steps=int(sim.steps), particle_steps=int(state.get("particle_steps", 0)),
                    simulated_time_s=float(sim.time),
                    time_step_s=float(sim.dt), wall_time_s=float(state["wall_s"]),
                    numba_threads=int(numba.get_num_threads()),
                    phase_end_times_s=state["phase_times"], engine=f"dem {__version__}",
                    contact_model=sim.model.to_dict(), seed=self.config.seed,
                    host=socket.gethostname())

    def _vtk_series(self, out, resume):
        from ..vtk import VTKSeries

        return VTKSeries(out / "vtk", self.name, resume=resume)

    def _progress_bar(self, progress, sim, state):
        if not progress:
            return None
        from tqdm import tqdm

        bar = tqdm(total=round(self.estimate_end_time(state), 6), unit="s(sim)",
                   bar_format="{l_bar}{bar}| {n:.4f}/~{total:.4f} s sim (end estimated) "
                              "[{elapsed}<{remaining}] {postfix}", dynamic_ncols=True)
        self._update_bar(bar, sim, state)
        return bar

    def _update_bar(self, bar, sim, state):
        bar.total = round(max(self.estimate_end_time(state), sim.time), 6)
        bar.n = round(sim.time, 6)
        bar.set_postfix_str(f"{state['phase']}, {sim.p.n} particles, {sim.steps} steps")
