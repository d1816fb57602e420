"""The friction-load slot: the load L of the sliding limit mu_s L (eq. 16) and of the rolling
limits (mu_r L, eq. 20-21 and EPSD).

Contract
    ``kernel(fne, fc, delta, rstar, prm) -> L``: from the elastic normal force ``fne`` [N],
    the normal model's pull-off force ``fc`` [N], the overlap ``delta`` [m] and the pair's
    parameters, the load L >= 0 [N].

For a normal model without adhesion (fc = 0, and the Hertz force of the overlap is fne) every
load is |fne|; :class:`dem.ContactModel` then stores ``"net"``. The choice matters for JKR
(``docs/dem_engine.md`` compares the three).
"""

import math

from numba import njit

from .ids import P_ESTAR
from .registry import SubModel, declare_slot, register

declare_slot("friction_load", "fne, fc, delta, rstar, prm")


@njit(cache=True, inline="always")
def net(fne, fc, delta, rstar, prm):
    """|F_n|, the net elastic normal force (eq. 16 as printed)."""
    return abs(fne)


NET = register(
    SubModel(
        "friction_load",
        "net",
        net,
        test="tests/test_dem_contacts.py::test_adhesion_alone_loads_rolling_friction_as_each_"
        "model_states[net]",
        doc="|F_n|, the net elastic force (eq. 16 as printed)",
    )
)


@njit(cache=True, inline="always")
def thornton(fne, fc, delta, rstar, prm):
    """|F_n + 2 F_c| (Thornton & Yin 1991, as LAMMPS's JKR): a contact held by adhesion
    alone still resists sliding and rolling."""
    return abs(fne + 2.0 * fc)


THORNTON = register(
    SubModel(
        "friction_load",
        "thornton",
        thornton,
        test="tests/test_dem_contacts.py::test_adhesion_alone_loads_rolling_friction_as_each_"
        "model_states[thornton]",
        doc="|F_n + 2F_c| (Thornton & Yin 1991, LAMMPS)",
    )
)


@njit(cache=True, inline="always")
def overlap(fne, fc, delta, rstar, prm):
    """The Hertz force of the overlap, 4/3 E* sqrt(r*) delta^(3/2), and nothing in tension."""
    return 4.0 / 3.0 * prm[P_ESTAR] * math.sqrt(rstar) * delta**1.5 if delta > 0.0 else 0.0


OVERLAP = register(
    SubModel(
        "friction_load",
        "overlap",
        overlap,
        params=("P_ESTAR",),
        test="tests/test_dem_contacts.py::test_adhesion_alone_loads_rolling_friction_as_each_"
        "model_states[overlap]",
        doc="the Hertz force of the overlap (0 in tension)",
    )
)
