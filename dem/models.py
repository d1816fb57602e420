"""The contact model as slots of sub-models, in the manner of LAMMPS GRANULAR.

One slot per kind of physics. The registry :data:`REGISTRY` is the single table of
sub-models, ``(slot, keyword) -> row`` (:class:`dem.kernels.registry.SubModel`: kernel, id,
history columns, parameters, hooks, analytic test); its rows live beside their kernels, one
module per slot in :mod:`dem.kernels`. The combination is validated once, here; the kernels
receive the ids as one compile-time literal, so a scene's compiled step holds only the
sub-models it uses.

====================  =========================================================
slot                  models
====================  =========================================================
normal                ``hertz`` (eq. 7), ``jkr`` (eq. 18, hysteresis down to delta_c),
                      ``jkr-fmin`` (the same force, breaking at the force minimum
                      -F_c, as LAMMPS; ``docs/lammps.md``)
damping               ``none``, ``tsuji`` (eq. 10, 17 with S_n = 2E*a, S_t = 8G*a),
                      ``viscoelastic`` (LAMMPS's, eta_n = eta_n0 a m*)
tangential            ``none``, ``mindlin`` (eq. 13-16, history rotated each step)
friction_load         the load L of the sliding and rolling limits: ``net`` (|F_n|,
                      eq. 16 as printed), ``thornton`` (|F_n + 2F_c|, Thornton & Yin
                      1991, as LAMMPS; the default), ``overlap`` (the Hertz force of the
                      overlap)
rolling               ``none``, ``cdt`` (eq. 20), ``relative`` (eq. 21), ``epsd``
                      (elastic-plastic spring-dashpot, Ai et al. 2011 type C),
                      ``sds`` (LAMMPS's spring-dashpot-slider, constant spring:
                      for comparisons with LAMMPS)
twisting              ``none`` (the default), ``marshall`` (torsion spring and
                      friction limit of the contact disc, Marshall 2009),
                      ``marshall-lammps`` (the same with LAMMPS's spring, 1/a
                      times stiffer: for comparisons with LAMMPS)
====================  =========================================================

The ``cohesion`` keyword (of earlier versions, and of the scenes' settings) names an
adhesive normal model and a friction load together (:data:`COHESION`, made from the
registry): ``ContactModel(cohesion="jkr-thornton")`` is ``ContactModel(normal="jkr",
friction_load="thornton")``, ``cohesion="jkr-fmin-thornton"`` the same with LAMMPS's break
point. :meth:`ContactModel.to_dict` writes that form for every combination it can express,
so that the input records (and run keys) of existing configurations are those of format
``dem-inputs-1``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, fields, replace

import numpy as np

from .errors import DemInputError
from .kernels import contact as _contact  # noqa: F401 (registers every sub-model)
from .kernels import registry
from .kernels.registry import SLOTS, SubModel

#: slots added after format ``dem-inputs-1``: written in records only when not ``"none"``
LATER_SLOTS = ("twisting",)

#: (slot, keyword) -> the sub-model's row, in slot order and id order
REGISTRY: dict[tuple[str, str], SubModel] = {
    (slot, row.keyword): row for slot in SLOTS for row in registry.ROWS[slot]
}


def _cohesion_keywords() -> dict[str, tuple[str, str | None]]:
    """The ``cohesion`` keywords, made from the registry: ``"none"`` (Hertz, any load), and
    for each adhesive normal model ``N`` and friction load ``L`` the keyword ``N`` (load
    ``net``) or ``N-L``. For ``jkr`` these are the keywords of ``dem-inputs-1`` (``jkr``,
    ``jkr-thornton``, ``jkr-overlap``)."""
    out: dict[str, tuple[str, str | None]] = {"none": ("hertz", None)}
    loads = [k for s, k in REGISTRY if s == "friction_load"]
    for (slot, normal), row in REGISTRY.items():
        if slot == "normal" and row.adhesive:
            for load in loads:
                out[normal if load == "net" else f"{normal}-{load}"] = (normal, load)
    return out


#: the ``cohesion`` keywords (a normal model and a friction load together): keyword ->
#: (normal, friction_load); None: any load (without adhesion every load is |F_n|). Made from
#: the registry; those of ``dem-inputs-1`` are ``none``, ``jkr``, ``jkr-thornton`` and
#: ``jkr-overlap``, and e.g. ``jkr-fmin-thornton`` is LAMMPS's JKR (break at the force
#: minimum, load |F_n + 2F_c|).
COHESION: dict[str, tuple[str, str | None]] = _cohesion_keywords()


def keywords(slot: str) -> list[str]:
    """The model keywords of ``slot``, sorted; ``"cohesion"`` (the earlier keyword for
    ``normal`` and ``friction_load`` together) gives those of :data:`COHESION`."""
    if slot == "cohesion":
        return sorted(COHESION)
    return sorted(k for s, k in REGISTRY if s == slot)


_DEFAULTS = dict(
    normal="jkr",
    damping="tsuji",
    tangential="mindlin",
    friction_load="thornton",
    rolling="cdt",
    twisting="none",
)


def _row(slot: str, keyword: str) -> SubModel:
    try:
        return REGISTRY[(slot, keyword)]
    except (KeyError, TypeError):
        allowed = [k for s, k in REGISTRY if s == slot]
        raise DemInputError(
            f"{slot} model {keyword!r} is unknown; allowed: {sorted(allowed)}"
        ) from None


@dataclass(frozen=True, init=False)
class ContactModel:
    """A choice of sub-model per slot. The default is the paper's model: Hertz-Mindlin with
    Tsuji damping, JKR adhesion and the CDT rolling friction (model 1). The sliding and
    rolling limits of an adhesive contact load ``|F_n + 2 F_c|`` (``friction_load="thornton"``,
    as LAMMPS): with the net JKR force (``"net"``, eq. 16 read literally) a contact held by
    adhesion alone is frictionless, and no heap can form (``docs/dem_engine.md``).

    Parameters
    ----------
    normal, damping, tangential, rolling, friction_load, twisting : keywords of
        :data:`REGISTRY`.
    cohesion : the earlier keyword for ``normal`` and ``friction_load`` together
        (:data:`COHESION`); ``normal`` may then be left out or be ``"hertz"`` (the form of
        earlier records), and ``friction_load`` must agree with it if given.

    For a normal model without adhesion every friction load is |F_n|; ``friction_load`` is
    then stored as ``"net"``, so that equal physics compares equal.
    """

    normal: str
    damping: str
    tangential: str
    friction_load: str
    rolling: str
    twisting: str

    def __init__(
        self,
        normal: str | None = None,
        damping: str = "tsuji",
        tangential: str = "mindlin",
        cohesion: str | None = None,
        rolling: str = "cdt",
        *,
        friction_load: str | None = None,
        twisting: str = "none",
    ):
        if cohesion is not None:
            if cohesion not in COHESION:
                raise DemInputError(
                    f"cohesion model {cohesion!r} is unknown; allowed: {sorted(COHESION)}"
                )
            legacy_normal, legacy_load = COHESION[cohesion]
            if normal not in (None, "hertz", legacy_normal):
                raise DemInputError(
                    f"cohesion={cohesion!r} sets normal={legacy_normal!r}; got normal="
                    f"{normal!r} too: give one of them"
                )
            if legacy_load is not None and friction_load not in (None, legacy_load):
                raise DemInputError(
                    f"cohesion={cohesion!r} sets friction_load={legacy_load!r}; got "
                    f"friction_load={friction_load!r} too: give one of them"
                )
            normal = legacy_normal
            friction_load = friction_load if legacy_load is None else legacy_load
        values = dict(
            normal=normal or _DEFAULTS["normal"],
            damping=damping,
            tangential=tangential,
            friction_load=friction_load or _DEFAULTS["friction_load"],
            rolling=rolling,
            twisting=twisting,
        )
        for slot in SLOTS:
            _row(slot, values[slot])
        if not REGISTRY[("normal", values["normal"])].adhesive:
            values["friction_load"] = "net"
        for slot in SLOTS:
            object.__setattr__(self, slot, values[slot])

    def row(self, slot: str) -> SubModel:
        """The registry row of the sub-model chosen for ``slot``."""
        return REGISTRY[(slot, getattr(self, slot))]

    @property
    def ids(self) -> tuple[int, ...]:
        """Kernel ids in slot order (:data:`SLOTS`)."""
        return tuple(self.row(slot).id for slot in SLOTS)

    @property
    def history_size(self) -> int:
        """Columns of per-contact history (at least 1, so arrays are never empty)."""
        return max(1, sum(self.row(s).history for s in SLOTS))

    def history_offsets(self) -> dict[str, int]:
        """{slot: its first history column} (columns laid out in
        :data:`dem.kernels.registry.HISTORY_ORDER`)."""
        return registry.offsets(self.ids)

    @property
    def cohesion(self) -> str | None:
        """The earlier ``cohesion`` keyword of this normal model and friction load (None
        where there is none)."""
        for key, (normal, load) in COHESION.items():
            if self.normal == normal and load in (None, self.friction_load):
                return key
        return None

    @property
    def energy_guarded(self) -> bool:
        """Whether :meth:`dem.Simulation.energy` accounts for every sub-model's work, so that
        the energy-growth guard may run."""
        return all(self.row(s).energy_guard for s in SLOTS)

    def reach(self, r_max: float, pairs: np.ndarray) -> float:
        """The widest gap [m] at which a contact still holds (0 for touching-only models),
        for the largest radius ``r_max`` [m] and the rows ``pairs`` of the pair table."""
        fn = self.row("normal").reach
        return float(fn(r_max, pairs)) if fn is not None and len(pairs) else 0.0

    def reduced_to(self, interactions: Iterable) -> ContactModel:
        """The model with every sub-model that does nothing for all ``interactions``
        replaced by its fallback (the row's ``inactive`` and ``fallback``): w_jkr = 0 gives
        Hertz, mu_r = 0 no rolling, mu_s = 0 no tangential spring, c_res = 1 no damping.
        What a scene does not use is then not compiled in."""
        inter = list(interactions)
        out = self
        for slot in SLOTS:
            row = out.row(slot)
            if row.inactive is not None and all(row.inactive(i) for i in inter):
                out = replace(out, **{slot: row.fallback})
        return out

    def check(self, interactions: dict) -> None:
        """Raise :class:`dem.DemInputError` where a sub-model lacks what it needs from the
        coefficients of a pair, ``interactions`` ``{(a, b): Interaction}`` (the rows'
        ``requires``), naming the pair."""
        for slot in SLOTS:
            needs = self.row(slot).requires
            for pair, inter in interactions.items() if needs is not None else ():
                why = needs(inter)
                if why:
                    raise DemInputError(f"{slot} {getattr(self, slot)}, pair {pair}: {why}")

    def to_dict(self) -> dict[str, str]:
        """The plain-data form of checkpoints and input records; ``ContactModel(**d)``
        inverts it. A combination with a :data:`COHESION` keyword is written in the form of
        ``dem-inputs-1`` (``normal="hertz"``, ``cohesion=...``), so that the record, and the
        key, of every configuration that existed then is unchanged; others name every slot.
        A later slot (``twisting``) is written only when it is not ``"none"``, for the same
        reason."""
        legacy = self.cohesion
        if legacy is not None:
            out = dict(
                normal="hertz",
                damping=self.damping,
                tangential=self.tangential,
                cohesion=legacy,
                rolling=self.rolling,
            )
            if self.twisting != "none":
                out["twisting"] = self.twisting
            return out
        return {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if f.name not in LATER_SLOTS or getattr(self, f.name) != "none"
        }
