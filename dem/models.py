"""The contact model as slots of sub-models, in the manner of LAMMPS GRANULAR.

One slot per kind of physics; each optional slot has a ``"none"`` model. The registry below
is the single table ``(slot, keyword) -> (kernel id, history columns)``: adding a model
touches one row. The combination is validated once, here; the kernels receive the ids as
compile-time literals, so a scene's compiled step holds only the sub-models it uses.

====================  =========================================================
slot                  models
====================  =========================================================
normal                ``hertz`` (eq. 7)
damping               ``none``, ``tsuji`` (eq. 10, 17 with S_n = 2E*a, S_t = 8G*a)
tangential            ``none``, ``mindlin`` (eq. 13-16, history rotated each step)
cohesion              ``none``, ``jkr`` (eq. 18, hysteresis down to delta_c; the
                      sliding and rolling limits load the net JKR force, eq. 16),
                      ``jkr-thornton`` (the same force; the limits load |F_n + 2F_c|,
                      Thornton & Yin 1991, as LAMMPS)
rolling               ``none``, ``cdt`` (eq. 20), ``relative`` (eq. 21), ``epsd``
                      (elastic-plastic spring-dashpot, Ai et al. 2011 type C)
====================  =========================================================
"""

from dataclasses import asdict, dataclass, replace

from .errors import DemInputError
from .kernels import ids

#: (slot, keyword) -> (kernel id, number of history columns)
REGISTRY = {
    ("normal", "hertz"): (ids.HERTZ, 0),
    ("damping", "none"): (ids.NONE, 0),
    ("damping", "tsuji"): (ids.TSUJI, 0),
    ("tangential", "none"): (ids.NONE, 0),
    ("tangential", "mindlin"): (ids.MINDLIN, 3),
    ("cohesion", "none"): (ids.NONE, 0),
    ("cohesion", "jkr"): (ids.JKR, 1),  # warm start of the contact radius
    ("cohesion", "jkr-thornton"): (ids.JKR_THORNTON, 1),
    ("cohesion", "jkr-overlap"): (ids.JKR_OVERLAP, 1),
    ("rolling", "none"): (ids.NONE, 0),
    ("rolling", "cdt"): (ids.CDT, 0),
    ("rolling", "relative"): (ids.RELATIVE, 0),
    ("rolling", "epsd"): (ids.EPSD, 3),
}

SLOTS = ("normal", "damping", "tangential", "cohesion", "rolling")


@dataclass(frozen=True)
class ContactModel:
    """A choice of sub-model per slot. The default is the paper's model: Hertz-Mindlin with
    Tsuji damping, JKR cohesion and the CDT rolling friction (model 1). The sliding and
    rolling limits of an adhesive contact load ``|F_n + 2 F_c|`` (``jkr-thornton``, as LAMMPS):
    with the net JKR force (``jkr``, eq. 16 read literally) a contact held by adhesion alone
    is frictionless, and no heap can form (``docs/dem_engine.md``)."""

    normal: str = "hertz"
    damping: str = "tsuji"
    tangential: str = "mindlin"
    cohesion: str = "jkr-thornton"
    rolling: str = "cdt"

    def __post_init__(self):
        for slot in SLOTS:
            key = (slot, getattr(self, slot))
            if key not in REGISTRY:
                allowed = sorted(k for s, k in REGISTRY if s == slot)
                raise DemInputError(f"{slot} model {key[1]!r} is unknown; allowed: {allowed}")

    @property
    def ids(self):
        """Kernel ids in slot order (normal, damping, tangential, cohesion, rolling)."""
        return tuple(REGISTRY[(slot, getattr(self, slot))][0] for slot in SLOTS)

    @property
    def history_size(self):
        """Columns of per-contact history (at least 1, so arrays are never empty)."""
        return max(1, sum(REGISTRY[(s, getattr(self, s))][1] for s in SLOTS))

    def reduced_to(self, interactions):
        """The model with every slot whose coefficients are zero for all ``interactions``
        switched to ``"none"``: w_jkr = 0 drops JKR, mu_r = 0 rolling, mu_s = 0 the tangential
        spring, c_res = 1 damping. What a scene does not use is then not compiled in."""
        inter = list(interactions)
        out = self
        if all(i.w_jkr == 0.0 for i in inter):
            out = replace(out, cohesion="none")
        if all(i.mu_r == 0.0 for i in inter):
            out = replace(out, rolling="none")
        if all(i.mu_s == 0.0 for i in inter):
            out = replace(out, tangential="none")
        if all(i.c_res == 1.0 for i in inter):
            out = replace(out, damping="none")
        return out

    def to_dict(self):
        return asdict(self)
