"""Error against run time: one scene over a ladder of each fidelity knob, the other knobs
held at a reference (issue 10).

A study is a list of :class:`dem.sweep.RunSpec` run by :class:`dem.sweep.Sweep`, so it
shares the sweep runner's guarantees: every run keyed by the hash of its inputs, its own
resumable folder, each finished (or failed) row written to the CSV at once and atomically,
and a rerun of the same command skipping what is done. The reference point is one run per
seed, shared by every ladder (its key is the same).

Ladders (:data:`LADDERS`), and which rung is the most faithful (:data:`BEST`):

* ``e_scale`` s = E_sim / E_real: higher is better;
* ``dt_fraction`` f = T_sim / T_r: lower is better;
* ``scale`` (scene size, so particle count ~ scale^3): larger is better;
* ``coarse_graining`` k (radii x k, w_jkr x k^2): 1 is best;
* ``feed_rate`` [kg/s at scale 1]: slower is better;
* ``settle_speed`` [m/s]: lower is better;
* ``freeze_speed`` [m/s], the resting-particle threshold (freezing, :mod:`dem.freezing`): a
  particle calmer than this for ``freeze_steps`` is frozen. Lower is better; the reference
  is off (``None`` in the config, ``0`` in the study's rows and reports).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import DemInputError
from ..sweep import RunSpec, Sweep, fidelity_settings

#: rungs of each knob (feed_rate: multiples of the reference's rate)
LADDERS = {
    "e_scale": (1e-4, 3e-4, 1e-3, 3e-3, 1e-2),
    "dt_fraction": (0.1, 0.2, 0.4, 0.7, 1.0),
    "scale": (0.2, 0.3, 0.4, 0.5, 0.7, 1.0),
    "coarse_graining": (1.0, 1.5, 2.0, 3.0),
    "feed_rate": (0.25, 0.5, 1.0, 2.0, 4.0),
    "settle_speed": (0.02, 0.01, 5e-3, 2e-3, 1e-3),
    "freeze_speed": (1e-4, 3e-4, 1e-3, 3e-3),
}

#: +1: the largest rung is the most faithful; -1: the smallest
BEST = dict(
    e_scale=1, dt_fraction=-1, scale=1, coarse_graining=-1, feed_rate=-1, settle_speed=-1,
    freeze_speed=-1,
)  # fmt: skip

#: knobs whose rungs multiply the reference value instead of replacing it
RELATIVE = ("feed_rate",)

#: knobs whose reference may be off (None in the config): the value that stands for off in
#: the study's rows and reports (a run without the column ran with it off)
OFF = {"freeze_speed": 0.0}

#: knobs the issue names under another name
ALIASES = {"resting_threshold": "freeze_speed"}


def ladder_value(knob: str, setting) -> float:
    """A setting of ``knob`` as its ladder reads it: ``OFF[knob]`` for None."""
    return OFF[knob] if setting is None and knob in OFF else float(setting)


def reference_value(knob: str, ref: dict) -> float:
    """The reference's rung of ``knob``'s ladder (1 for a relative knob)."""
    return 1.0 if knob in RELATIVE else ladder_value(knob, ref[knob])


@dataclass(frozen=True)
class Rung:
    """One rung: ``knob`` at ``value`` (the scene setting it sets), with ``seed``."""

    knob: str
    value: float
    seed: int
    spec: RunSpec


def reference_settings(scene: str, base: str = "quick", extra: dict | None = None) -> dict:
    """The settings every ladder holds its other knobs at: the sweep fidelity ``base``
    (``quick``, ``half``, ``full``) plus ``extra`` (e.g. mu_r, w_jkr, max_time), and the
    config defaults for what neither sets (every knob, mu_r and w_jkr are always there)."""
    from ..scenes import SCENES

    settings = fidelity_settings(base, scene)
    settings.update(extra or {})
    config_cls = SCENES[scene][1]
    for knob in (*LADDERS, "mu_r", "w_jkr"):
        if knob not in settings:
            settings[knob] = config_cls.__dataclass_fields__[knob].default
    return settings


def parse_ladder(text: str) -> tuple[str, tuple]:
    """``"dt_fraction=0.1,0.2,0.4"`` -> ``("dt_fraction", (0.1, 0.2, 0.4))``."""
    name, sep, values = str(text).partition("=")
    name = ALIASES.get(name.strip().replace("-", "_"), name.strip().replace("-", "_"))
    if not sep or name not in LADDERS:
        raise DemInputError(
            f"--ladder {text!r}: expected KNOB=V1,V2,... with KNOB one of {sorted(LADDERS)}"
        )
    try:
        rungs = tuple(float(v) for v in values.split(",") if v.strip())
    except ValueError:
        raise DemInputError(f"--ladder {text!r}: the rungs must be numbers") from None
    if not rungs or min(rungs) <= 0:
        raise DemInputError(f"--ladder {text!r}: give at least one rung, every rung > 0")
    return name, rungs


def plan(
    material: str,
    scene: str,
    knobs=("dt_fraction", "e_scale"),
    seeds=(0, 1, 2),
    base: str = "quick",
    extra: dict | None = None,
    ladders: dict | None = None,
) -> list[Rung]:
    """The rungs of a study, in the order they run: seed round by seed round (so a study
    stopped early has every rung once before it repeats one), cheapest first in a round."""
    knobs = [ALIASES.get(k, k) for k in knobs]
    unknown = [k for k in knobs if k not in LADDERS]
    if unknown:
        raise DemInputError(f"--knob {unknown[0]!r} is unknown; allowed: {sorted(LADDERS)}")
    ref = reference_settings(scene, base, extra)
    ladders = {**LADDERS, **(ladders or {})}
    rungs = []
    for seed in dict.fromkeys(int(s) for s in seeds):
        batch = []
        for knob in knobs:
            for value in ladders[knob]:
                settings = dict(ref, seed=seed)
                settings[knob] = value * ref[knob] if knob in RELATIVE else value
                spec = RunSpec(scene, material, settings, f"study:{knob}")
                batch.append(Rung(knob, float(value), seed, spec))
        rungs += sorted(batch, key=lambda r: cost(r.spec.settings, ref))
    return rungs


def cost(settings: dict, ref: dict) -> float:
    """The run's cost relative to the reference, in particle-steps: particles ~
    (scale / k)^3, steps ~ sqrt(e_scale) / dt_fraction (the Rayleigh time ~ k / sqrt(E))
    and, for k, ~ 1/k."""
    ratio = (settings["scale"] / ref["scale"]) ** 3 * (
        ref["coarse_graining"] / settings["coarse_graining"]
    ) ** 4
    ratio *= (
        (settings["e_scale"] / ref["e_scale"]) ** 0.5 * ref["dt_fraction"] / settings["dt_fraction"]
    )
    return ratio


def study_path(material: str, scene: str, folder: str | Path = "datasets/studies") -> Path:
    """``datasets/studies/fidelity-<material>-<scene>.csv``."""
    return Path(folder) / f"fidelity-{material}-{scene}.csv"


#: knobs that are not dataset columns, written into a study's rows from the run's config
EXTRA_COLUMNS = ("settle_speed", "freeze_speed")


class StudySweep(Sweep):
    """A :class:`dem.sweep.Sweep` whose rows also hold :data:`EXTRA_COLUMNS` (not dataset
    columns, but knobs here; ``freeze_speed`` 0 when freezing is off)."""

    def _append(self, row):
        spec = self._specs.get(row["key"])
        if spec is not None:
            config = spec.build().config
            row = dict(row, **{k: ladder_value(k, getattr(config, k)) for k in EXTRA_COLUMNS})
        super()._append(row)


def make_sweep(rungs: list[Rung], out: Path) -> StudySweep:
    """The sweep of a study's rungs, writing into ``out``."""
    sweep = StudySweep([r.spec for r in rungs], out)
    sweep._specs = dict(zip(sweep.keys, sweep.runs))
    return sweep
