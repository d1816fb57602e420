"""Sweeps: many runs of the virtual experiments over a design, one dataset row per run.

A sweep is a list of runs, each a scene with a full set of inputs: the design's values of
the swept inputs (mu_r, w_jkr, and optionally mu_s, c_res), the fidelity level's settings
(:data:`FIDELITY`) and any fixed settings the user adds. Each run is keyed by the hash of its
input record (:meth:`dem.scenes.Scene.key`), the same key that names a run folder.

Nothing lost, nothing twice:

* every run works in its own folder ``<dataset>.runs/<key>/``, with the scene's checkpoints,
  so a run that was killed resumes where its last checkpoint left it;
* a finished run (or a failed one: an instability guard, the time limit) is added to the
  dataset CSV at once, by rewriting the CSV to a temporary file and renaming it over the old
  one, so a crash leaves the old or the new table and never half of one;
* a rerun of the same sweep skips every key already in the CSV; failed rows are kept with
  their reason and are rerun only when asked (``retry_failed``).

Runs go to dask.distributed: a ``LocalCluster`` of one single-threaded worker process per core
by default (numba threads = 1 in each), or an existing cluster by its scheduler address. A
worker killed mid-run costs only the run it held; dask gives that run to another worker, or
the next rerun of the sweep picks it up.

This module knows scenes, not Π groups: the dataset holds the inputs and outputs in SI, and
:mod:`dem.dataset` reads and checks it.
"""

import math
import os
import time
from dataclasses import dataclass, field
from itertools import product
from pathlib import Path

import numpy as np

from . import __version__
from .dataset import COLUMNS, append_row, read_dataset
from .errors import DemInputError, InstabilityError

#: named fidelity levels: scene settings per scene. ``quick`` is the smoke size of ``dem run
#: --quick``; ``half`` and ``full`` are the paper's scenes at half and full size without coarse
#: graining. All share E_sim = 1e-3 E_real: the fidelity study (docs/fidelity.md) found that the
#: heap's angle does not converge in E (74 deg at s = 3e-4, 43 deg at 1e-2), so E_sim is part of
#: the model a calibration belongs to. The levels differ in size alone: ``half`` and ``full``
#: take quick's feed rate, settling speed (no effect in the study) and the heap's growth window
#: (feeding stops once the heap grew by less than 1 % in 5 ms, the rule of the study's size
#: rungs). A feed rate is given at scale 1 and scaled by scale^2.5, which keeps the fill's
#: Froude number; the cup's rho_s moves 31 % over a 16x range of it. The quick cup is the
#: paper's cup at scale 0.3, so its rate carries over as it is; the quick table (1.4 mm) is not
#: the scale-1 table (2 mm) at any scale, so its 5 mg/s is carried over at the same Froude
#: number.
_QUICK_HEAP_RATE = 5e-6 * (2e-3 / 1.4e-3) ** 2.5  # kg/s at scale 1 (1.22e-5)
_QUICK_HEAP = dict(feed_rate=_QUICK_HEAP_RATE, settle_speed=0.01, growth_window=0.005)
_QUICK_CUP = dict(feed_rate=5e-4, settle_speed=0.01)
FIDELITY = {
    "quick": None,  # filled from dem.scenes.QUICK on first use
    "half": {
        "repose": dict(scale=0.5, **_QUICK_HEAP),
        "bulk-density": dict(scale=0.5, **_QUICK_CUP),
    },
    "full": {
        "repose": dict(scale=1.0, **_QUICK_HEAP),
        "bulk-density": dict(scale=1.0, **_QUICK_CUP),
    },
}

#: inputs a design may sweep, with the config field each sets
SWEPT = ("mu_r", "w_jkr", "mu_s", "c_res")


def fidelity_settings(level, scene):
    """The scene settings of a named fidelity level."""
    if level not in FIDELITY:
        raise DemInputError(f"fidelity {level!r} is unknown; allowed: {sorted(FIDELITY)}")
    if level == "quick":
        from .scenes import QUICK

        return dict(QUICK[scene])
    return dict(FIDELITY[level][scene])


# ----------------------------------------------------------------------------- designs
@dataclass(frozen=True)
class Axis:
    """One swept input: ``name`` between ``low`` and ``high``, log-spaced when ``log``."""

    name: str
    low: float
    high: float
    log: bool = False

    def __post_init__(self):
        if self.name not in SWEPT:
            raise DemInputError(f"cannot sweep {self.name!r}; allowed: {', '.join(SWEPT)}")
        if not (math.isfinite(self.low) and math.isfinite(self.high)):
            raise DemInputError(
                f"--{self.name.replace('_', '-')} {self.low}:{self.high}: bounds must be finite"
            )
        if self.high < self.low:
            raise DemInputError(
                f"--{self.name.replace('_', '-')} {self.low}:{self.high}: low must not exceed high"
            )
        if self.log and self.low <= 0:
            raise DemInputError(
                f"--{self.name.replace('_', '-')} {self.low}:{self.high}:log: "
                "a log axis needs low > 0"
            )

    @classmethod
    def parse(cls, name, text):
        """``"0.02:0.3"``, ``"5e-5:3e-3:log"`` or a single value ``"0.15"``."""
        parts = [t.strip() for t in str(text).split(":")]
        log = len(parts) == 3 and parts[2] == "log"
        if len(parts) not in (1, 2) and not log:
            raise DemInputError(
                f"--{name.replace('_', '-')} {text!r}: expected LOW:HIGH, LOW:HIGH:log or one value"
            )
        try:
            lo = float(parts[0])
            hi = float(parts[1]) if len(parts) > 1 else lo
        except ValueError:
            raise DemInputError(f"--{name.replace('_', '-')} {text!r}: not numbers") from None
        return cls(name, lo, hi, log)

    def values(self, u):
        """Map unit-interval coordinates ``u`` to this axis."""
        u = np.asarray(u, float)
        if self.log:
            return np.exp(np.log(self.low) + u * (np.log(self.high) - np.log(self.low)))
        return self.low + u * (self.high - self.low)


def design(axes, kind="lhs", n=10, seed=0):
    """Design points over ``axes`` as a list of dicts.

    ``kind="lhs"``: ``n`` points of a Latin hypercube (:class:`scipy.stats.qmc.LatinHypercube`,
    centred in its cells, ``seed``); ``kind="grid"``: ``n`` values per axis (a single-valued
    axis counts once), all combinations. Values are rounded to 6 significant digits so that
    the same design typed again gives the same keys."""
    axes = list(axes)
    if not axes:
        raise DemInputError("a design needs at least one axis (e.g. --mu-r 0.02:0.3)")
    if int(n) != n or n < 1:
        raise DemInputError(f"--n {n!r} must be an integer >= 1")
    n = int(n)
    if kind == "lhs":
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=len(axes), scramble=False, seed=seed).random(n)
        cols = [ax.values(u[:, i]) for i, ax in enumerate(axes)]
        points = [{ax.name: float(f"{c[j]:.6g}") for ax, c in zip(axes, cols)} for j in range(n)]
    elif kind == "grid":
        grids = [ax.values(np.linspace(0, 1, n if ax.high > ax.low else 1)) for ax in axes]
        points = [
            {ax.name: float(f"{v:.6g}") for ax, v in zip(axes, combo)} for combo in product(*grids)
        ]
    else:
        raise DemInputError(f"--design {kind!r} is unknown; allowed: lhs, grid")
    return points


# ----------------------------------------------------------------------------- runs
@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: a scene, a powder, its full settings and its fidelity level."""

    scene: str
    material: str
    settings: dict
    fidelity: str = "custom"

    def build(self):
        """The scene object of this run (validates every input)."""
        from .scenes import SCENES
        from .scenes.powder import powder_spec

        scene_cls, config_cls = SCENES[self.scene]
        settings = dict(self.settings)
        spec = powder_spec(self.material)
        if "mu_s" in settings or "c_res" in settings:
            from dataclasses import replace

            spec = replace(
                spec, mu_s=settings.pop("mu_s", spec.mu_s), c_res=settings.pop("c_res", spec.c_res)
            )
        return scene_cls(config_cls(powder=spec, **settings))

    @property
    def key(self):
        return self.build().key()


def sweep_runs(
    material,
    scenes,
    points,
    fidelity="quick",
    fixed=None,
    seeds=(0,),
    replicate=0,
    replicate_seeds=(1, 2),
):
    """The runs of a sweep: every scene at every design point, each with ``seeds``; the
    ``replicate`` points nearest the design's centre also with ``replicate_seeds`` (to
    measure the seed spread where it matters most). ``fixed`` holds settings applied after
    the fidelity level's to every run of a scene that has them, or, named
    ``"<scene>.<name>"``, to that scene's runs only (:func:`scene_fixed`; a name that
    reaches no scene is an error). The runs come ordered by seed round, so that a
    sweep stopped early covers the whole design once before it repeats any point."""
    per_scene = {s: scene_fixed(fixed or {}, s) for s in scenes}
    used = {k for s in scenes for k in fixed or {} if _applies(k, s)}
    unknown = set(fixed or {}) - used
    if unknown:
        raise DemInputError(
            f"fixed settings {sorted(unknown)} are settings of none of the scenes {scenes}"
        )
    extra = set(central(points, replicate)) if replicate else set()
    rounds = [(s, range(len(points))) for s in dict.fromkeys(seeds)]
    rounds += [(s, sorted(extra)) for s in dict.fromkeys(replicate_seeds) if s not in seeds]
    runs = []
    for seed, indices in rounds:
        for i in indices:
            for scene in scenes:
                settings = fidelity_settings(fidelity, scene)
                settings.update(per_scene[scene])
                settings.update(points[i])
                settings["seed"] = int(seed)
                runs.append(RunSpec(scene, material, settings, fidelity))
    return runs


def scene_settings(scene):
    """The names a run of ``scene`` takes as settings: its config's fields and the powder's
    mu_s and c_res."""
    from .scenes import SCENES
    from .scenes.config import settings_of

    return {f.name for f in settings_of(SCENES[scene][1])} | {"mu_s", "c_res"}


def _applies(name, scene):
    """Whether the fixed setting ``name`` (``"feed_rate"`` or ``"repose.feed_rate"``)
    reaches the runs of ``scene``."""
    target, dot, bare = name.rpartition(".")
    return (not dot or target == scene) and bare in scene_settings(scene)


def scene_fixed(fixed, scene):
    """The fixed settings that reach ``scene``, by their bare names; a scene-qualified one
    (``"repose.feed_rate"``) wins over the unqualified one."""
    plain = {k: v for k, v in fixed.items() if "." not in k and _applies(k, scene)}
    plain.update(
        {k.partition(".")[2]: v for k, v in fixed.items() if "." in k and _applies(k, scene)}
    )
    return plain


def central(points, n):
    """Indices of the ``n`` points nearest the centre of the design, measured in ranks per
    axis (so log and linear axes count alike)."""
    if not points or n <= 0:
        return []
    names = sorted(points[0])
    ranks = np.column_stack([np.argsort(np.argsort([p[k] for p in points])) for k in names])
    ranks = ranks / max(len(points) - 1, 1) - 0.5
    return [int(i) for i in np.argsort((ranks**2).sum(axis=1), kind="stable")[:n]]


#: the environment of a LocalCluster's workers. numba's threads are set by :func:`run_one`
#: (``numba.set_num_threads(1)``), not by NUMBA_NUM_THREADS: with that variable in a
#: worker's env, numba's first compilation in the worker stopped with "Cannot set
#: NUMBA_NUM_THREADS to a different value once the threads have been launched", so every
#: run of a sweep on a cold numba cache was lost (tests/test_sweep.py).
WORKER_ENV = {"OMP_NUM_THREADS": "1"}


def run_one(spec, runs_dir):
    """Run one sweep run in ``runs_dir/<key>`` and return its dataset row (a dict). A run
    stopped by an instability guard or its time limit gives a row with status ``failed``
    and the reason; it is not an exception. Made to be sent to a dask worker."""
    import numba

    numba.set_num_threads(1)
    scene = spec.build()
    key = scene.key()
    t0 = time.perf_counter()
    try:
        record = scene.run(Path(runs_dir) / key, progress=False)
    except (InstabilityError, DemInputError) as exc:
        return failed_row(
            spec,
            scene,
            key,
            f"{type(exc).__name__}: {' '.join(str(exc).split())}",
            time.perf_counter() - t0,
        )
    return dataset_row(spec, scene, record)


def _material_columns(spec, scene):
    from .powders import powder

    pw = powder(spec.material)
    c = scene.config
    a_ref = pw.A_refN
    return dict(
        material=spec.material,
        scene=spec.scene,
        mu_s=c.powder.mu_s,
        mu_r=c.mu_r,
        c_res=c.powder.c_res,
        w_jkr=c.w_jkr,
        e_sim=c.powder.material.youngs_modulus * c.e_scale,
        e_scale=c.e_scale,
        nu=c.powder.material.poisson_ratio,
        rho=c.powder.material.density,
        a_ref=a_ref,
        d_ref=math.sqrt(a_ref / math.pi),
        scale=c.scale,
        coarse_graining=c.coarse_graining,
        dt_fraction=c.dt_fraction,
        feed_rate=c.feed_rate,
        seed=c.seed,
        fidelity=spec.fidelity,
        size_ratio=scene_diameter(scene) / (math.sqrt(a_ref / math.pi) * c.coarse_graining),
        cohesion=c.cohesion,
        rolling=c.rolling,
        damping=c.damping,
        twisting=c.twisting,
        backend=c.backend,
    )


def scene_diameter(scene):
    """The scene's size [m]: the table's diameter (repose) or the cup's (bulk density)."""
    c = scene.config
    d = getattr(c, "table_diameter", None) or c.cup_diameter
    return d * c.scale


def full_size_diameter(scene_name: str) -> float:
    """The paper's scene size [m] (scale 1, the config's default): the table's diameter
    (repose) or the cup's (bulk density). Over ``d_ref`` it is the full-size, k = 1 size
    ratio, which a quick table (not the paper's at any scale) cannot give by its own
    ``size_ratio * k / scale``."""
    from dataclasses import fields

    from .scenes import SCENES

    name = "table_diameter" if scene_name == "repose" else "cup_diameter"
    return next(f.default for f in fields(SCENES[scene_name][1]) if f.name == name)


def point_key(row):
    """A key shared by the runs of one design point and seed across scenes (pairs the
    repose and bulk-density rows of the same inputs)."""
    import hashlib

    names = (
        "material",
        "mu_s",
        "mu_r",
        "c_res",
        "w_jkr",
        "e_sim",
        "coarse_graining",
        "dt_fraction",
        "fidelity",
        "seed",
        "cohesion",
        "rolling",
    )
    text = "|".join(f"{n}={row[n]!r}" for n in names)
    # the damping, twisting and engine only when not the defaults (older rows keep their keys)
    from .dataset import MODEL_DEFAULTS

    for name in ("damping", "twisting", "backend"):
        default = MODEL_DEFAULTS[name]
        if row.get(name, default) != default:
            text += f"|{name}={row[name]!r}"
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def dataset_row(spec, scene, record):
    """The dataset row of a finished run's record."""
    row = _material_columns(spec, scene)
    res = record["result"]
    nan = float("nan")
    if spec.scene == "repose":
        outputs = dict(
            alpha_s_deg=res["angle_of_repose_deg"],
            alpha_s_sd_deg=res["angle_std_deg"],
            rho_s=nan,
            rho_s_sd=nan,
        )
    else:
        outputs = dict(
            alpha_s_deg=nan,
            alpha_s_sd_deg=nan,
            rho_s=res["bulk_density_kg_m3"],
            rho_s_sd=res.get("bulk_density_spread_kg_m3", nan),
        )
    row.update({k: (nan if v is None else float(v)) for k, v in outputs.items()})
    row.update(
        status=record.get("status", "ok"),
        status_reason=record.get("status_reason", ""),
        particles=int(record["particles_inserted"]),
        particle_steps=int(record["particle_steps"]),
        wall_s=float(record["wall_time_s"]),
        engine_version=record["engine"],
        key=record["key"],
    )
    row["point"] = point_key(row)
    return row


def failed_row(spec, scene, key, reason, wall_s):
    """The dataset row of a run that stopped with an error."""
    row = _material_columns(spec, scene)
    nan = float("nan")
    row.update(
        alpha_s_deg=nan,
        alpha_s_sd_deg=nan,
        rho_s=nan,
        rho_s_sd=nan,
        status="failed",
        status_reason=reason,
        particles=0,
        particle_steps=0,
        wall_s=float(wall_s),
        engine_version=f"dem {__version__}",
        key=key,
    )
    row["point"] = point_key(row)
    return row


# ----------------------------------------------------------------------------- the sweep
@dataclass
class Sweep:
    """A sweep writing into the dataset ``out`` (CSV), its runs in ``out.runs/``."""

    runs: list
    out: Path
    runs_dir: Path = None
    log: list = field(default_factory=list)

    def __post_init__(self):
        self.out = Path(self.out)
        if self.out.exists() and self.out.is_dir():
            raise DemInputError(f"--out {self.out}: is a folder; name a CSV file")
        if self.runs_dir is None:
            self.runs_dir = self.out.with_suffix(".runs")
        self.runs_dir = Path(self.runs_dir)
        seen, unique = set(), []
        self.keys = []
        for spec in self.runs:
            k = spec.key  # validates every run's inputs before anything starts
            if k not in seen:
                seen.add(k)
                unique.append(spec)
                self.keys.append(k)
        self.runs = unique

    def table(self):
        """The dataset so far (a DataFrame with the schema's columns; empty if none)."""
        import pandas as pd

        if self.out.exists():
            return read_dataset(self.out, check=False)
        return pd.DataFrame(columns=COLUMNS)

    def pending(self, retry_failed=False):
        """The runs not yet in the dataset (and the failed ones, with ``retry_failed``)."""
        t = self.table()
        done = set(t["key"]) if not retry_failed else set(t.loc[t["status"] != "failed", "key"])
        return [(k, s) for k, s in zip(self.keys, self.runs) if k not in done]

    def _append(self, row):
        append_row(self.out, row)

    def run(self, scheduler=None, workers=None, retry_failed=False, progress=True, serial=False):
        """Run what is pending; returns a summary dict (done, failed, lost, skipped).

        ``serial`` runs in this process, one after another (no dask). Otherwise the runs go
        to the dask scheduler at ``scheduler``, or to a new ``LocalCluster`` of ``workers``
        single-threaded processes (default: one per core)."""
        todo = self.pending(retry_failed)
        summary = dict(
            total=len(self.runs), skipped=len(self.runs) - len(todo), done=0, failed=0, lost=0
        )
        if not todo:
            return summary
        self.out.parent.mkdir(parents=True, exist_ok=True)
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        bar = _bar(len(todo), progress)
        try:
            if serial:
                for _key, spec in todo:
                    self._finish(run_one(spec, self.runs_dir), summary, bar)
            else:
                self._run_dask(todo, scheduler, workers, summary, bar)
        finally:
            if bar is not None:
                bar.close()
        return summary

    def _finish(self, row, summary, bar):
        self._append(row)
        summary["failed" if row["status"] == "failed" else "done"] += 1
        if bar is not None:
            bar.set_postfix_str(
                f"{summary['done']} done, {summary['failed']} failed, "
                f"last {row['scene']} {row['status']}"
            )
            bar.update(1)

    def _run_dask(self, todo, scheduler, workers, summary, bar):
        from distributed import Client, LocalCluster, as_completed

        cluster = None
        if scheduler is None:
            n = workers or os.cpu_count() or 1
            cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                env=WORKER_ENV,
            )
        client = Client(cluster if cluster is not None else scheduler)
        try:
            futures = {
                client.submit(
                    run_one,
                    spec,
                    str(self.runs_dir.resolve()),
                    key=f"run-{k}",
                    pure=False,
                    retries=0,
                ): k
                for k, spec in todo
            }
            for fut in as_completed(futures):
                try:
                    row = fut.result()
                except Exception as exc:  # a worker died, or an unexpected error
                    summary["lost"] += 1
                    self.log.append(
                        f"{futures[fut]}: {type(exc).__name__}: {' '.join(str(exc).split())[:300]}"
                    )
                    if bar is not None:
                        bar.update(1)
                    continue
                self._finish(row, summary, bar)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()


def _bar(total, show):
    if not show:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc="sweep", dynamic_ncols=True)
