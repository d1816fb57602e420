"""The records: a measured value with its uncertainty, and one powder of the paper."""

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from types import MappingProxyType

from ..errors import DemInputError
from ..materials import Interaction, Material, MaterialSet
from ..psd import LogNormalPSD
from ..timestep import rayleigh_time


@dataclass(frozen=True)
class Measurement:
    """A measured value with its expanded uncertainty: ``value +- u95`` (coverage factor ``k``,
    confidence level ``p``), in ``unit``."""

    value: float
    u95: float
    k: float
    p: float
    unit: str

    @property
    def low(self) -> float:
        return self.value - self.u95

    @property
    def high(self) -> float:
        return self.value + self.u95

    @property
    def standard_uncertainty(self) -> float:
        """u = U / k."""
        return self.u95 / self.k

    def __str__(self) -> str:
        return f"{self.value:g} +- {self.u95:g} {self.unit} (k={self.k:g}, p={self.p:.0%})"


@dataclass(frozen=True)
class Powder:
    """One powder of the paper, in SI units (angles of repose in degrees).

    Attributes
    ----------
    name : str
    material : dem.Material
        Solid properties at E_real (Table 5); :meth:`scaled_material` for E_sim.
    psd : dem.LogNormalPSD
        Number-based log-normal of diameters with the caps c_low, c_high (Tables 1, 5).
    median_mass, gsd_mass : float
        Mass-based log-normal median [m] and gsd of Table 1 (for reference).
    mu_s, c_res : float
        Particle-particle sliding friction and restitution used in the paper's DEM (Table 5).
    mu_s_values : tuple
        Every mu_s the paper simulated (AlSi10Mg: 0.2 and 0.4).
    mu_r_range, w_jkr_range, e_sim_range, t_sim_range : (float, float)
        Table 5 ranges (w_jkr in J/m^2, E in Pa, T in s).
    A_refN : float
        Table 5 reference particle surface [m^2].
    T_r : float
        Rayleigh time step at E_real [s]: the lower end of Table 5's T_sim range.
    angle_of_repose, bulk_density : Measurement
        Table 4 targets (degrees; kg/m^3).
    sliding_friction_real : mapping substrate -> Measurement or None
        Table 2 row of this powder (None where the paper has no value).
    restitution_real : mapping substrate -> Measurement
        Table 3: a sphere of this material dropped on each substrate.
    wall_mu_s, wall_c_res : mapping substrate -> float or None
        Particle-wall coefficients derived from Tables 2-3 (see :meth:`wall_interaction`).
    substrate_rz : mapping substrate -> float
        Substrate roughness Rz [m] (Table 2).
    wall_materials : mapping substrate -> dem.Material
        Solid properties of the substrate materials (the three powders' solids, Table 5).
    source : str
        Folder the record was read from.
    """

    name: str
    material: Material
    psd: LogNormalPSD
    median_mass: float
    gsd_mass: float
    mu_s: float
    mu_s_values: tuple
    c_res: float
    mu_r_range: tuple
    w_jkr_range: tuple
    e_sim_range: tuple
    t_sim_range: tuple
    A_refN: float
    T_r: float
    angle_of_repose: Measurement
    bulk_density: Measurement
    sliding_friction_real: MappingProxyType = field(repr=False)
    restitution_real: MappingProxyType = field(repr=False)
    wall_mu_s: MappingProxyType = field(repr=False)
    wall_c_res: MappingProxyType = field(repr=False)
    substrate_rz: MappingProxyType = field(repr=False)
    wall_materials: MappingProxyType = field(repr=False)
    source: str = field(default="", repr=False, compare=False)

    # -- solid ---------------------------------------------------------------------------
    @property
    def E_real(self) -> float:
        return self.material.youngs_modulus

    def scaled_material(self, e_scale: float) -> Material:
        """The solid with E_sim = e_scale * E_real (0 < e_scale <= 1). The paper scanned
        1e-4 <= e_scale <= 1 and found realistic cones down to 1e-3."""
        return self.material.scaled(e_scale)

    def rayleigh_time(self, e_scale: float = 1.0) -> float:
        """Rayleigh time [s] (eq. 22) at r_min = c_low / 2 and E_sim = e_scale * E_real."""
        return rayleigh_time(0.5 * self.psd.d_min, self.scaled_material(e_scale))

    # -- interactions --------------------------------------------------------------------
    def interaction(
        self,
        mu_r: float = 0.0,
        w_jkr: float = 0.0,
        *,
        mu_s: float | None = None,
        c_res: float | None = None,
        rolling_damping: float = 0.3,
    ) -> Interaction:
        """Particle-particle :class:`dem.Interaction` with Table 5's mu_s and c_res; mu_r and
        w_jkr [J/m^2] are the caller's (see ``mu_r_range``, ``w_jkr_range``)."""
        return Interaction(
            mu_s=self.mu_s if mu_s is None else mu_s,
            mu_r=mu_r,
            c_res=self.c_res if c_res is None else c_res,
            w_jkr=w_jkr,
            rolling_damping=rolling_damping,
        )

    def wall_interaction(
        self,
        substrate: str,
        mu_r: float = 0.0,
        w_jkr: float = 0.0,
        *,
        mu_s: float | None = None,
        c_res: float | None = None,
        rolling_damping: float = 0.3,
    ) -> Interaction:
        """Particle-wall :class:`dem.Interaction` against a wall of ``substrate`` material.

        mu_s: Table 2 (this powder on that substrate), divided by 2.37 on the rough Al2O3
        substrate as in section 3.2. c_res: mean of the two impact pairings of Table 3
        (this sphere on that substrate and that sphere on this substrate), as in section 3.2.
        A coefficient the paper did not measure (PEEK powder on Al2O3) must be given.
        """
        if substrate not in self.wall_c_res:
            raise DemInputError(
                f"{self.name}: unknown substrate {substrate!r}; known: {sorted(self.wall_c_res)}"
            )
        if mu_s is None:
            mu_s = self.wall_mu_s[substrate]
            if mu_s is None:
                raise DemInputError(
                    f"{self.name} on a {substrate} wall: Table 2 has no sliding friction for "
                    f"this pair; pass mu_s= explicitly"
                )
        return Interaction(
            mu_s=mu_s,
            mu_r=mu_r,
            c_res=self.wall_c_res[substrate] if c_res is None else c_res,
            w_jkr=w_jkr,
            rolling_damping=rolling_damping,
        )

    def material_set(
        self,
        mu_r: float = 0.0,
        w_jkr: float = 0.0,
        walls: Iterable[str] = (),
        e_scale: float = 1.0,
        wall_mu_r: float | None = None,
        wall_w_jkr: float | None = None,
    ) -> MaterialSet:
        """A :class:`dem.MaterialSet` for this powder and walls of the given substrates.

        The particle material is named ``self.name``, a wall material ``"wall:<substrate>"``.
        Wall contacts get ``wall_mu_r`` / ``wall_w_jkr`` (default: the particle values).
        """
        mats = [self.scaled_material(e_scale)]
        inter = {(self.name, self.name): self.interaction(mu_r, w_jkr)}
        for s in walls:
            if s not in self.wall_materials:
                raise DemInputError(
                    f"{self.name}: unknown wall substrate {s!r}; known: "
                    f"{sorted(self.wall_materials)}"
                )
            wm = self.wall_materials[s].scaled(e_scale)
            wname = f"wall:{s}"
            mats.append(Material(wname, wm.youngs_modulus, wm.poisson_ratio, wm.density))
            inter[(self.name, wname)] = self.wall_interaction(
                s,
                mu_r if wall_mu_r is None else wall_mu_r,
                w_jkr if wall_w_jkr is None else wall_w_jkr,
            )
        return MaterialSet(mats, inter)

    # -- reference particle --------------------------------------------------------------
    def reference_radius(self) -> float:
        """Number-weighted mean radius r_ref [m] of the capped PSD (eq. 28)."""
        return self.psd.reference_radius()

    def reference_surface(self) -> float:
        """Number-weighted mean surface E[pi d^2] [m^2] of the capped PSD (eq. 31)."""
        return self.psd.reference_surface()

    def reference_surface_report(self) -> dict[str, float]:
        """Table 5's A_refN beside the value computed from the capped number PSD.

        Returns a dict: ``table`` [m^2], ``computed`` (eq. 31, E[pi d^2]) [m^2],
        ``rel_diff`` = computed / table - 1, ``r_ref`` (eq. 28) [m], and for comparison
        ``surface_of_r_ref`` = 4 pi r_ref^2 [m^2] with its ``rel_diff_r_ref``. Neither is
        chosen for the caller.
        """
        a = self.reference_surface()
        r = self.reference_radius()
        a_r = 4.0 * math.pi * r * r
        return {
            "table": self.A_refN,
            "computed": a,
            "rel_diff": a / self.A_refN - 1.0,
            "r_ref": r,
            "surface_of_r_ref": a_r,
            "rel_diff_r_ref": a_r / self.A_refN - 1.0,
        }
