"""Materials, per-pair coefficients and mixing rules (docs/physics.md, "Effective properties").

A :class:`Material` holds bulk properties (E, nu, density); an :class:`Interaction` holds the
coefficients of one material pair (mu_s, mu_r, c_res, w_jkr), which may differ per pair as in
the paper's Tables 2-3. :class:`MaterialSet` checks that every pair in use is defined (an
undefined pair is an error, not a default) and derives the pair parameter table of the kernels.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field, replace

import numpy as np

from .errors import DemInputError
from .kernels import ids
from .units import check_range, to_si


@dataclass(frozen=True)
class Material:
    """A solid material.

    Parameters
    ----------
    name : str
    youngs_modulus : float or pint quantity
        Young's modulus E [Pa] as used in the simulation (see :meth:`scaled`).
    poisson_ratio : float
        nu, with -1 < nu < 0.5.
    density : float or pint quantity
        Solid density [kg/m^3].
    """

    name: str
    youngs_modulus: float
    poisson_ratio: float
    density: float

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise DemInputError(f"Material.name = {self.name!r} must be a non-empty string")
        e = to_si(self.youngs_modulus, "Pa", f"{self.name}.youngs_modulus")
        rho = to_si(self.density, "kg/m^3", f"{self.name}.density")
        nu = to_si(self.poisson_ratio, "", f"{self.name}.poisson_ratio")
        check_range(e, f"{self.name}.youngs_modulus [Pa]", 0.0, low_open=True)
        check_range(nu, f"{self.name}.poisson_ratio", -1.0, 0.5, low_open=True, high_open=True)
        check_range(rho, f"{self.name}.density [kg/m^3]", 0.0, low_open=True)
        object.__setattr__(self, "youngs_modulus", e)
        object.__setattr__(self, "poisson_ratio", nu)
        object.__setattr__(self, "density", rho)

    @property
    def shear_modulus(self):
        """G = E / (2 (1 + nu)) [Pa] (eq. 15)."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    def scaled(self, e_scale: float) -> Material:
        """This material with E multiplied by ``e_scale`` (E_sim = s E_real, 0 < s <= 1)."""
        check_range(e_scale, "e_scale", 0.0, 1.0, low_open=True)
        return replace(self, youngs_modulus=self.youngs_modulus * e_scale)


@dataclass(frozen=True)
class Interaction:
    """Contact coefficients of one material pair.

    Parameters
    ----------
    mu_s : sliding friction coefficient (>= 0).
    mu_r : rolling friction coefficient (>= 0).
    c_res : coefficient of restitution, 0 < c_res <= 1 (1 means no damping).
    w_jkr : JKR surface energy gamma [J/m^2] (>= 0); the work of adhesion is 2 gamma and the
        load-controlled pull-off force 3 pi gamma r*.
    rolling_damping : viscous damping ratio eta_r of the EPSD rolling model (0 <= eta_r <= 1).
    eta_n0 : prefactor [1/(m s)] of the ``viscoelastic`` damping, -eta_n0 a m* v_n (>= 0).
    k_roll, gamma_roll : spring [N/m] and dashpot [kg/s] of the ``sds`` rolling model
        (LAMMPS's ``rolling sds k_roll gamma_roll mu_r``), both >= 0: a torque stiffness
        k_roll r*^2 [N m/rad] and damping gamma_roll r*^2 [N m s], the same at every contact
        radius (:func:`sds_like_epsd` matches them to EPSD at one contact).
    """

    mu_s: float = 0.0
    mu_r: float = 0.0
    c_res: float = 1.0
    w_jkr: float = 0.0
    rolling_damping: float = 0.3
    eta_n0: float = 0.0
    k_roll: float = 0.0
    gamma_roll: float = 0.0

    def __post_init__(self):
        w = to_si(self.w_jkr, "J/m^2", "w_jkr")
        object.__setattr__(self, "w_jkr", w)
        for name in ("mu_s", "mu_r", "c_res", "rolling_damping"):
            object.__setattr__(self, name, to_si(getattr(self, name), "", name))
        # every coefficient finite (check_range refuses +-inf and NaN)
        check_range(self.mu_s, "mu_s", 0.0)
        check_range(self.mu_r, "mu_r", 0.0)
        check_range(self.c_res, "c_res", 0.0, 1.0, low_open=True)
        check_range(w, "w_jkr [J/m^2]", 0.0)
        check_range(self.rolling_damping, "rolling_damping", 0.0, 1.0)
        object.__setattr__(self, "eta_n0", to_si(self.eta_n0, "1/(m*s)", "eta_n0"))
        check_range(self.eta_n0, "eta_n0 [1/(m s)]", 0.0)
        for name, unit in (("k_roll", "N/m"), ("gamma_roll", "kg/s")):
            object.__setattr__(self, name, to_si(getattr(self, name), unit, name))
            check_range(getattr(self, name), f"{name} [{unit}]", 0.0)

    @property
    def damping_factor(self):
        """-2 sqrt(5/6) beta with beta = ln c / sqrt(ln^2 c + pi^2) (eq. 10); 0 at c_res = 1."""
        lnc = math.log(self.c_res)
        beta = lnc / math.sqrt(lnc * lnc + math.pi * math.pi)
        return -2.0 * math.sqrt(5.0 / 6.0) * beta


def eta_n0_like_tsuji(c_res: float, e_star: float, m_star: float, a: float) -> float:
    """The ``viscoelastic`` prefactor eta_n0 [1/(m s)] whose dashpot eta_n0 a m* equals
    the Tsuji dashpot of restitution ``c_res``, 2 sqrt(5/6) beta sqrt(2 E* a m*), at the
    contact radius ``a`` [m] (E* [Pa], m* [kg]): eta_n0 = 2 sqrt(5/6) beta sqrt(2 E* /
    (a m*)). The viscoelastic dashpot grows as a, Tsuji's as sqrt(a): larger contacts are
    damped more, smaller ones less (``dem_lammps.coefficients`` uses the same match). 0 at
    ``c_res = 1``."""
    check_range(a, "contact radius a [m]", 0.0, low_open=True)
    check_range(m_star, "m* [kg]", 0.0, low_open=True)
    return Interaction(c_res=c_res).damping_factor * math.sqrt(2.0 * e_star / (a * m_star))


def sds_like_epsd(
    mu_r: float, rolling_damping: float, e_star: float, a: float, r_star: float, i_r: float
) -> tuple[float, float]:
    """``(k_roll [N/m], gamma_roll [kg/s])`` of the ``sds`` rolling model equal to EPSD at
    the contact radius ``a`` [m] of a contact of effective radius ``r_star`` [m] and
    contact-point inertia ``i_r`` [kg m^2] (E* [Pa]): EPSD's torque stiffness 2.25 (2 E* a)
    mu_r^2 r*^2 is k_roll r*^2, its damping 2 eta_r sqrt(i_r k_r) is gamma_roll r*^2. EPSD's
    stiffness grows as a, sds's stays: stiffer contacts roll more freely under sds, softer
    ones less (``dem_lammps`` maps EPSD onto LAMMPS's sds with this match)."""
    check_range(a, "contact radius a [m]", 0.0, low_open=True)
    check_range(r_star, "r* [m]", 0.0, low_open=True)
    check_range(i_r, "contact-point inertia [kg m^2]", 0.0)
    k_roll = 2.25 * 2.0 * e_star * a * mu_r**2
    gamma_roll = 2.0 * rolling_damping * math.sqrt(i_r * k_roll * r_star**2) / r_star**2
    return k_roll, gamma_roll


def reference_contact_radius(gamma: float, e_star: float, r_star: float) -> float:
    """Contact radius a0 [m] of the scenes' reference contact, at which the coefficients
    that LAMMPS and our like-for-like models hold constant are matched (the viscoelastic
    eta_n0, the sds rolling spring): the JKR zero-load radius (9 pi gamma r*^2 / E*)^(1/3)
    with adhesion (gamma [J/m^2] > 0), else the Hertz radius at an overlap of 1e-3 r*."""
    if gamma > 0:
        return (9.0 * math.pi * gamma * r_star**2 / e_star) ** (1.0 / 3.0)
    return math.sqrt(1e-3) * r_star


def sds_at_reference_contact(
    inter: Interaction, e_star: float, radius: float, density: float, wall: bool, adhesive: bool
) -> tuple[float, float]:
    """``(k_roll [N/m], gamma_roll [kg/s])`` equal to EPSD (:func:`sds_like_epsd`) at the
    reference contact (:func:`reference_contact_radius`, with ``inter.w_jkr`` when the normal
    model is ``adhesive``) of two spheres of ``radius`` [m] and ``density`` [kg/m^3]
    (r* = R/2, contact-point inertia 0.7 m R^2) or, with ``wall``, of one on a flat wall
    (r* = R, 1.4 m R^2). E* [Pa] is the pair's."""
    r_star = radius if wall else 0.5 * radius
    a0 = reference_contact_radius(inter.w_jkr if adhesive else 0.0, e_star, r_star)
    mass = density * 4.0 / 3.0 * math.pi * radius**3
    i_body = 1.4 * mass * radius**2
    i_r = i_body if wall else 0.5 * i_body
    return sds_like_epsd(inter.mu_r, inter.rolling_damping, e_star, a0, r_star, i_r)


def effective_modulus(a: Material, b: Material) -> float:
    """E* [Pa]: 1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b (the standard Hertz form)."""
    return 1.0 / (
        (1.0 - a.poisson_ratio**2) / a.youngs_modulus
        + (1.0 - b.poisson_ratio**2) / b.youngs_modulus
    )


def effective_shear_modulus(a: Material, b: Material) -> float:
    """G* [Pa]: 1/G* = 2(2 - nu_a)(1 + nu_a)/E_a + 2(2 - nu_b)(1 + nu_b)/E_b (Mindlin)."""

    def part(m):
        return 2.0 * (2.0 - m.poisson_ratio) * (1.0 + m.poisson_ratio) / m.youngs_modulus

    return 1.0 / (part(a) + part(b))


@dataclass
class MaterialSet:
    """The materials of a scene and the interaction of each pair of them.

    ``interactions`` maps a pair of material names (in either order) to an
    :class:`Interaction`. Walls have materials too; list them here.
    """

    materials: list
    interactions: dict = field(default_factory=dict)

    def __post_init__(self):
        if isinstance(self.materials, Material) or not isinstance(self.materials, (list, tuple)):
            raise DemInputError(
                f"materials must be a list of dem.Material, got {type(self.materials).__name__}"
            )
        if not self.materials:
            raise DemInputError("materials: the list is empty; give at least one dem.Material")
        bad = [i for i, m in enumerate(self.materials) if not isinstance(m, Material)]
        if bad:
            raise DemInputError(
                f"materials[{bad[0]}] = {self.materials[bad[0]]!r} is not a dem.Material"
            )
        if not isinstance(self.interactions, dict):
            raise DemInputError("interactions must be a dict {(name_a, name_b): Interaction}")
        names = [m.name for m in self.materials]
        if len(set(names)) != len(names):
            raise DemInputError(f"materials: duplicate names in {names}")
        self._pairs = {}
        for key, inter in self.interactions.items():
            if (
                not isinstance(key, (tuple, list))
                or len(key) != 2
                or any(k not in names for k in key)
            ):
                raise DemInputError(
                    f"interactions: {key!r} must be a pair of material names from {names}"
                )
            if not isinstance(inter, Interaction):
                raise DemInputError(f"interactions[{key!r}] must be an Interaction")
            self._pairs[frozenset(key)] = inter

    def check_ids(self, ids: np.ndarray, what: str = "particle material id") -> None:
        """Raise :class:`DemInputError` unless every id in ``ids`` names a material
        (0 <= id < number of materials); the message names the first bad id and its index."""
        ids = np.asarray(ids)
        n = len(self.materials)
        if ids.size == 0:
            return
        if not np.issubdtype(ids.dtype, np.integer):
            raise DemInputError(f"{what}s must be integers, got dtype {ids.dtype}")
        bad = np.flatnonzero((ids < 0) | (ids >= n))
        if bad.size:
            k = int(bad[0])
            raise DemInputError(
                f"{what} {int(ids.flat[k])} (at index {k}) is out of range: allowed 0 <= id "
                f"<= {n - 1} (materials {[m.name for m in self.materials]})"
            )

    def index(self, name: str) -> int:
        """Integer id of a material by name."""
        for i, m in enumerate(self.materials):
            if m.name == name:
                return i
        raise DemInputError(f"unknown material {name!r}; known: {[m.name for m in self.materials]}")

    def interaction(self, a: str, b: str) -> Interaction:
        """The :class:`Interaction` of materials ``a`` and ``b`` (names)."""
        try:
            return self._pairs[frozenset((a, b))]
        except KeyError:
            raise DemInputError(
                f"no interaction defined for the material pair ({a}, {b})"
            ) from None

    def pairs_of(
        self, particle_mats: Iterable[int], wall_mats: Iterable[int] = ()
    ) -> list[tuple[int, int, Interaction]]:
        """The (i, j, Interaction) triples that can meet: every pair of particle materials,
        and each particle material with each wall material (walls never meet walls)."""
        pm = sorted(set(int(u) for u in particle_mats))
        wm = sorted(set(int(u) for u in wall_mats))
        keys = {(a, b) for x, a in enumerate(pm) for b in pm[x:]}
        keys |= {tuple(sorted((a, w))) for a in pm for w in wm}
        out = []
        for i, j in sorted(keys):
            out.append((i, j, self.interaction(self.materials[i].name, self.materials[j].name)))
        return out

    def table(self, pairs: Iterable[tuple[int, int, Interaction]]) -> np.ndarray:
        """Pair parameter table ``params[mat_i, mat_j, P_*]`` for the kernels, filled for the
        ``(i, j, Interaction)`` triples of :meth:`pairs_of` (other entries stay NaN)."""
        n = len(self.materials)
        t = np.full((n, n, ids.NPARAM), np.nan)
        for i, j, inter in pairs:
            a, b = self.materials[i], self.materials[j]
            row = np.empty(ids.NPARAM)
            row[ids.P_ESTAR] = effective_modulus(a, b)
            row[ids.P_GSTAR] = effective_shear_modulus(a, b)
            row[ids.P_DAMP] = inter.damping_factor
            row[ids.P_MUS] = inter.mu_s
            row[ids.P_MUR] = inter.mu_r
            row[ids.P_GAMMA] = inter.w_jkr
            row[ids.P_ROLL_DAMP] = inter.rolling_damping
            row[ids.P_ETA_N0] = inter.eta_n0
            row[ids.P_K_ROLL] = inter.k_roll
            row[ids.P_GAMMA_ROLL] = inter.gamma_roll
            t[i, j] = row
            t[j, i] = row
        return t

    def scaled(self, e_scale: float) -> MaterialSet:
        """The same set with every Young's modulus multiplied by ``e_scale``."""
        return MaterialSet([m.scaled(e_scale) for m in self.materials], dict(self.interactions))

    def to_dict(self) -> dict:
        """Plain-data form (for checkpoints and result records)."""
        return {
            "materials": [m.__dict__.copy() for m in self.materials],
            "interactions": [[list(k), v.__dict__.copy()] for k, v in self.interactions.items()],
        }

    @classmethod
    def from_dict(cls, d):
        """Inverse of :meth:`to_dict`."""
        mats = [Material(**m) for m in d["materials"]]
        inter = {tuple(k): Interaction(**v) for k, v in d["interactions"]}
        return cls(mats, inter)
