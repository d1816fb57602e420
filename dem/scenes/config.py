"""The inputs shared by the scenes (:class:`SceneConfig`) and the field metadata that the
command line is built from.

Every config field is declared with :func:`setting`: its default (the paper's value), a
short help text and its unit. ``dem run <scene>`` makes one flag of every field from this
metadata (:mod:`dem.cli`), so a new setting needs no second declaration. The metadata does
not enter the input record (:mod:`dem.scenes.inputs`), which holds the fields' values only.
"""

from __future__ import annotations

import math
from dataclasses import Field, dataclass, field, fields, replace

from ..errors import DemInputError
from ..freezing import Freezing
from ..materials import (
    MaterialSet,
    effective_modulus,
    eta_n0_like_tsuji,
    reference_contact_radius,
    sds_at_reference_contact,
)
from ..models import ContactModel
from ..psd import LogNormalPSD
from ..timestep import time_step
from ..units import check_range
from .powder import PowderSpec, default_powder


def setting(
    default,
    help: str,
    unit: str | None = None,
    *,
    slot: str | None = None,
    kind: type | None = None,
    none: str | None = None,
    choices: tuple | None = None,
    flag: str | None = None,
) -> Field:
    """A config field with the metadata of its command-line flag.

    ``help`` and ``unit`` (``"-"`` for dimensionless, None for none) make the flag's help;
    ``slot`` names the :data:`dem.models.REGISTRY` slot whose model names are the allowed
    values; ``kind`` is the value's type where the default does not show it (a None
    default); ``none`` says what a None default means; ``choices`` are the allowed values
    of a setting that is not a registry slot; ``flag`` is its command-line flag where that
    is not the field's name (:func:`flag_of`)."""
    meta = dict(help=help, unit=unit, slot=slot, kind=kind, none=none, choices=choices)
    if flag is not None:
        meta["flag"] = flag
    return field(default=default, metadata=meta)


def flag_of(f: Field) -> str:
    """The command-line flag of a setting: ``--np`` for ``ranks``, else its name with
    dashes (``--mu-r``)."""
    return f.metadata.get("flag") or "--" + f.name.replace("_", "-")


def redefault(config_cls: type, name: str, default) -> Field:
    """The field ``name`` of ``config_cls`` with another default and the same metadata (a
    scene whose paper value differs from the shared one)."""
    return field(default=default, metadata=config_cls.__dataclass_fields__[name].metadata)


def field_kind(f: Field) -> type:
    """The type a field's value is converted to from text (float, int or str)."""
    kind = f.metadata.get("kind")
    if kind is not None:
        return kind
    return type(f.default) if f.default is not None else float


def field_help(f: Field) -> str:
    """A field's help text with its unit, e.g. ``"JKR surface energy [J/m^2]"``."""
    text = f.metadata.get("help", f.name)
    unit = f.metadata.get("unit")
    return f"{text} [{unit}]" if unit else text


#: the sub-model settings of format ``dem-inputs-1``, each an entry of the input record; a
#: later one (``damping``) is recorded in the record's ``contact_model`` only, which names
#: every slot's model, so that the records and keys of runs made before it are unchanged
RECORDED_MODEL_SETTINGS = ("cohesion", "rolling")


def in_record(f: Field) -> bool:
    """Whether the setting ``f`` is an entry of its own in the input and result records
    (a sub-model setting after ``dem-inputs-1`` is not: see
    :data:`RECORDED_MODEL_SETTINGS`)."""
    return f.metadata.get("slot") is None or f.name in RECORDED_MODEL_SETTINGS


#: settings recorded only when they differ from their default, so that the records and
#: keys of the runs made before they existed are unchanged
RECORDED_WHEN_SET = ("backend", "ranks")


def recorded(config, f: Field) -> bool:
    """Whether ``config``'s setting ``f`` is an entry of its records: :func:`in_record`, and
    for one of :data:`RECORDED_WHEN_SET` only when it is not its default."""
    if f.name in RECORDED_WHEN_SET and getattr(config, f.name) == f.default:
        return False
    return in_record(f)


def settings_of(config_cls: type) -> list[Field]:
    """The fields of a config that are scene settings (all but the powder), in order."""
    return [f for f in fields(config_cls) if f.name != "powder"]


@dataclass
class SceneConfig:
    """Inputs shared by the scenes; every field has the paper's value as default.

    Attributes
    ----------
    powder : PowderSpec
        The powder, from the shipped tables (default: :data:`dem.scenes.powder.DEFAULT_POWDER`).
    mu_r, w_jkr : float
        Rolling friction [-] and JKR surface energy [J/m^2] (the calibration inputs).
    e_scale : float
        E_sim / E_real (paper: 1e-3).
    dt_fraction : float
        f = T_sim / T_r (paper: 0.4).
    scale : float
        Scene scale factor on every geometric size (1 = the paper's geometry).
    coarse_graining : float
        k: radii multiplied by k and w_jkr by k^2 (docs/physics.md, "Time step and scaling").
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
        The cohesion keyword of :class:`dem.ContactModel` (:data:`dem.models.COHESION`): the
        adhesive normal model and the load of the sliding and rolling limits of its
        contacts. ``"jkr-thornton"`` (``|F_n + 2 F_c|``, as LAMMPS; the default), ``"jkr"``
        (the net JKR force, eq. 16 as printed: no heap forms), ``"jkr-overlap"`` (the Hertz
        force of the overlap); ``"jkr-fmin..."`` the same loads with a contact that breaks at
        the force minimum, as LAMMPS's; ``"none"``: Hertz. See ``docs/dem_engine.md``.
    rolling : str
        The rolling-friction model of :class:`dem.ContactModel` (``"cdt"``: the paper's
        model 1).
    damping : str
        The damping model of :class:`dem.ContactModel` (``"tsuji"``: the paper's eq. 10, 17).
        With ``"viscoelastic"`` each pair's eta_n0 is matched to its restitution at one
        reference contact (:meth:`materials`). Recorded in the input record's
        ``contact_model`` only (:data:`RECORDED_MODEL_SETTINGS`).
    backend : str
        The engine that advances the dynamics between two chunk boundaries
        (:mod:`dem.scenes.backend`): ``"dem"``, this engine, or ``"lammps"``, LAMMPS through
        its Python module (:mod:`dem_lammps.scene_backend`). Recorded only when not
        ``"dem"`` (:data:`RECORDED_WHEN_SET`), so that the keys of this engine's runs stay.
    ranks : int
        MPI ranks of LAMMPS (``--np``; ``backend="lammps"`` only): the run launches itself
        on that many ranks (:mod:`dem_lammps.scene_ranks`). Recorded only when not 1: the
        ranks change the order of LAMMPS's force sums, so a run on 2 ranks is another run
        (the same physics, another trajectory to rounding).
    growth_window, growth_tol : float
        Feeding stops once the scene's measured mass (the heap; the cup below its rim) grew
        by less than ``growth_tol`` (relative) over the last ``growth_window`` [s] of
        simulated time.
    freeze_speed : float or None
        Freeze particles at rest (:class:`dem.freezing.Freezing`): the speed [m/s] below
        which a particle is calm. None (the default): no freezing, and the settings of
        freezing are left out of the input record.
    freeze_steps : int
        Calm steps before a particle freezes.
    wake_force : float
        A frozen particle wakes when its net force changes by more than this fraction of
        its weight [-].
    freeze_force : float
        A particle is calm only while its net force is at most this fraction of its
        weight [-] (at most ``wake_force``).
    wake_speed : float or None
        A particle at least this fast [m/s] wakes the frozen ones within the skin (None:
        5 ``freeze_speed``).
    freeze_every : int
        Steps between two freeze passes.
    """

    powder: PowderSpec = field(default_factory=default_powder)
    mu_r: float = setting(0.05, "rolling friction", "-")
    w_jkr: float = setting(1e-3, "JKR surface energy", "J/m^2")
    e_scale: float = setting(1e-3, "E_sim / E_real", "-")
    dt_fraction: float = setting(0.4, "f = T_sim / T_r", "-")
    scale: float = setting(1.0, "scene scale factor on every geometric size", "-")
    coarse_graining: float = setting(1.0, "k: radii x k, w_jkr x k^2", "-")
    settle_speed: float = setting(
        5e-3, "settled when the fastest measured particle is slower", "m/s"
    )
    max_time: float = setting(2.0, "simulated time cap: an unfinished run stops with an error", "s")
    chunk: int = setting(2000, "steps between two phase checks", "steps")
    checkpoint_every: float = setting(60.0, "wall-clock seconds between checkpoints", "s")
    vtk_every: float | None = setting(
        None, "simulated seconds between VTK snapshots", "s", kind=float, none="final state only"
    )
    seed: int = setting(0, "seed of every random choice")
    cohesion: str = setting(
        "jkr-thornton",
        "adhesion: the normal model N and the load of the sliding/rolling limits of its "
        "contacts: N-thornton |F_n + 2F_c| (as LAMMPS), N alone the net force (eq. 16 as "
        "printed), N-overlap the Hertz force of the overlap; N = jkr holds a contact down to "
        "delta_c, jkr-fmin breaks it at the force minimum (as LAMMPS); none: Hertz",
        slot="cohesion",
    )
    rolling: str = setting("cdt", "rolling-friction model", slot="rolling")
    twisting: str = setting(
        "none",
        "twisting model: marshall resists the spin about a contact's normal (the twist that "
        "epsd rolling leaves free; cdt and relative oppose it themselves); marshall-lammps "
        "with the far stiffer spring LAMMPS builds (for comparisons with LAMMPS)",
        slot="twisting",
    )
    damping: str = setting(
        "tsuji",
        "damping model; with viscoelastic, each pair's eta_n0 is matched to its restitution "
        "at two median spheres at the JKR zero-load contact",
        slot="damping",
    )
    backend: str = setting(
        "dem",
        "the engine that advances the dynamics between chunks: dem (this engine) or lammps "
        "(LAMMPS through its Python module; the feeder, stop rules and measurement stay ours)",
        choices=("dem", "lammps"),
    )
    ranks: int = setting(
        1,
        "MPI ranks of LAMMPS with --backend lammps: the run relaunches itself under mpiexec "
        "-n N (PIDIM_MPIEXEC: another launcher, e.g. srun)",
        flag="--np",
    )
    growth_window: float = setting(
        0.02,
        "feeding stops once the measured mass grew by less "
        "than growth_tol over this much simulated time",
        "s",
    )
    growth_tol: float = setting(
        0.01, "relative growth over growth_window below which feeding stops", "-"
    )
    freeze_speed: float | None = setting(
        None,
        "freeze particles calm (speed and rim speed below this) for freeze_steps",
        "m/s",
        kind=float,
        none="no freezing",
    )
    freeze_steps: int = setting(Freezing.steps, "calm steps before a particle freezes", "steps")
    wake_force: float = setting(
        Freezing.wake_force,
        "a frozen particle wakes when its net force changes by more than this x its weight",
        "-",
    )
    freeze_force: float = setting(
        Freezing.force,
        "a particle is calm only while its net force is below this x its weight",
        "-",
    )
    wake_speed: float | None = setting(
        None,
        "a particle this fast wakes the frozen ones within the skin",
        "m/s",
        kind=float,
        none="5 x freeze_speed",
    )
    freeze_every: int = setting(Freezing.every, "steps between two freeze passes", "steps")

    #: a scene's own settings that must be > 0 (checked by :meth:`validate`)
    _positive = ()

    def validate(self) -> SceneConfig:
        """Check every setting; returns self, or raises :class:`dem.DemInputError` naming
        the first bad one."""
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
        allowed = self.__dataclass_fields__["backend"].metadata["choices"]
        if self.backend not in allowed:
            raise DemInputError(f"backend = {self.backend!r} is unknown; allowed: {list(allowed)}")
        self._check_ranks()
        self.freezing()
        return self

    def _check_ranks(self) -> None:
        """``ranks`` (``--np``) is a whole number >= 1, and above 1 only with LAMMPS."""
        if isinstance(self.ranks, bool) or int(self.ranks) != self.ranks or self.ranks < 1:
            raise DemInputError(
                f"--np {self.ranks!r} (ranks): give a whole number of MPI ranks >= 1"
            )
        if self.ranks > 1 and self.backend != "lammps":
            raise DemInputError(
                f"--np {self.ranks} needs --backend lammps (ranks > 1 with backend "
                f"{self.backend!r}): only LAMMPS runs a scene on several MPI ranks"
            )

    def freezing(self) -> Freezing | None:
        """The freezing thresholds of the scene (None: no freezing)."""
        if self.freeze_speed is None:
            return None
        return Freezing(
            self.freeze_speed,
            int(self.freeze_steps),
            self.wake_force,
            self.freeze_force,
            self.wake_speed,
            int(self.freeze_every),
        )

    @property
    def psd(self) -> LogNormalPSD:
        """The PSD with coarse graining applied (diameters x k)."""
        k = self.coarse_graining
        p = self.powder.psd
        return LogNormalPSD(p.median * k, p.gsd, p.d_min * k, p.d_max * k)

    def materials(self) -> MaterialSet:
        """The scene's materials and pair interactions at this E scale."""
        # coarse graining keeps the cohesion-to-weight ratio: w_jkr x k^2 (docs/physics.md,
        # "Time step and scaling")
        ms = self.powder.materials(self.mu_r, self.w_jkr * self.coarse_graining**2, self.e_scale)
        if self.damping == "viscoelastic":
            ms = self._viscoelastic(ms)
        if self.rolling == "sds":
            ms = self._sds(ms)
        return ms

    def _viscoelastic(self, ms: MaterialSet) -> MaterialSet:
        """``ms`` with each pair's eta_n0 (:func:`dem.materials.eta_n0_like_tsuji`) matched
        to its restitution at one reference contact, that of :mod:`dem_lammps`: two powder
        spheres of the median diameter at :func:`dem.materials.reference_contact_radius`
        (the JKR zero-load radius; without adhesion, w_jkr = 0 or ``cohesion="none"``, the
        Hertz radius at an overlap of 1e-3 r*). The wall pair uses the same contact with its
        own restitution."""
        solid = ms.materials[ms.index(self.powder.name)]
        r = self.psd.median / 2
        r_star = r / 2
        m_star = 4.0 / 3.0 * math.pi * r**3 * solid.density / 2
        e_star = effective_modulus(solid, solid)
        adhesive = self.contact_model().row("normal").adhesive
        out = {}
        for pair, inter in ms.interactions.items():
            a0 = reference_contact_radius(inter.w_jkr if adhesive else 0.0, e_star, r_star)
            out[pair] = replace(inter, eta_n0=eta_n0_like_tsuji(inter.c_res, e_star, m_star, a0))
        return MaterialSet(list(ms.materials), out)

    def _sds(self, ms: MaterialSet) -> MaterialSet:
        """``ms`` with each pair's ``sds`` rolling spring and dashpot equal to EPSD's at the
        reference contact (:func:`dem.materials.sds_at_reference_contact`) of median
        spheres: two of them for the powder pair, one on a flat wall for a wall pair, as
        the LAMMPS backend maps EPSD, so that ``--rolling sds`` is LAMMPS's rolling in our
        engine."""
        r = self.psd.median / 2
        adhesive = self.contact_model().row("normal").adhesive
        out = {}
        for (na, nb), inter in ms.interactions.items():
            a, b = ms.materials[ms.index(na)], ms.materials[ms.index(nb)]
            wall = (na, nb) != (self.powder.name, self.powder.name)
            k, g = sds_at_reference_contact(
                inter, effective_modulus(a, b), r, self.powder.material.density, wall, adhesive
            )
            out[(na, nb)] = replace(inter, k_roll=k, gamma_roll=g)
        return MaterialSet(list(ms.materials), out)

    def contact_model(self) -> ContactModel:
        """The paper's contact model with this scene's cohesion, rolling, damping and
        twisting models."""
        return ContactModel(
            cohesion=self.cohesion,
            rolling=self.rolling,
            damping=self.damping,
            twisting=self.twisting,
        )

    def time_step(self) -> float:
        """f T_r of the smallest particle [s]."""
        return time_step(self.dt_fraction, self.psd.d_min / 2, self.materials().materials)

    def scaled_feed_rate(self) -> float:
        """Feed rate [kg/s] of a scene's ``feed_rate`` (given at scale 1): the powder's mass
        grows as scale^3 and its fall time as sqrt(scale), so the rate scales as scale^2.5
        to keep the filling time in proportion."""
        return self.feed_rate * self.scale**2.5

    def to_record(self) -> dict:
        """The settings as a flat dict, the powder by name (a result record's ``inputs``)."""
        d = {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if f.name != "powder" and recorded(self, f)
        }
        d["powder"] = self.powder.name
        return d
