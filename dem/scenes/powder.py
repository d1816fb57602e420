"""The powder of a scene: the part of a shipped powder record that a scene uses.

The powders come only from the shipped tables (``datasets/powders``, read by
:mod:`dem.powders`); nothing here holds a material constant. :class:`PowderSpec` is the
scene's view of one :class:`dem.powders.Powder`: its solid (real E), its number-based PSD,
and the sliding friction and restitution of the particle-particle pairs, which a sweep may
override (``dataclasses.replace``). It is a record, not a second source of data: it is
what a run's input record holds under ``"powder"`` (:mod:`dem.scenes.inputs` stores it
field by field), so its fields, their names and their order of meaning are part of every
run's key and must not change.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..materials import Interaction, Material, MaterialSet
from ..psd import LogNormalPSD

if TYPE_CHECKING:
    from ..powders import Powder

#: the powder a scene uses when none is named: the paper's AlSi10Mg (read from the tables)
DEFAULT_POWDER = "AlSi10Mg"

#: the name of the walls' material in every scene's MaterialSet
WALL = "wall"


@dataclass(frozen=True)
class PowderSpec:
    """A powder for the scenes: its solid (real E), number-based PSD of diameters, and the
    sliding friction and restitution of its particle-particle and particle-wall pairs.

    Build it from a shipped powder with :meth:`of` or :func:`powder_spec`. The walls get the
    powder's own solid and coefficients (the paper does not state the wall material of its
    scenes): the ``wall_*`` fields are None for every shipped powder, and are kept because
    they are part of the input record."""

    name: str
    material: Material
    psd: LogNormalPSD
    mu_s: float
    c_res: float
    wall_mu_s: float | None = None
    wall_c_res: float | None = None
    wall_material: Material | None = None

    @classmethod
    def of(cls, powder: Powder) -> PowderSpec:
        """The scenes' view of a :class:`dem.powders.Powder` (Table 5's mu_s and c_res)."""
        return cls(powder.name, powder.material, powder.psd, mu_s=powder.mu_s, c_res=powder.c_res)

    def materials(self, mu_r: float, w_jkr: float, e_scale: float) -> MaterialSet:
        """The scene's MaterialSet: the powder (named :attr:`name`) and the wall material
        (named ``"wall"``), E scaled by ``e_scale``, with the two pair interactions (``mu_r``
        and ``w_jkr`` [J/m^2] are the calibration inputs)."""
        powder = self.material.scaled(e_scale)
        wall = (self.wall_material or self.material).scaled(e_scale)
        pp = Interaction(self.mu_s, mu_r, self.c_res, w_jkr)
        pw = Interaction(
            self.mu_s if self.wall_mu_s is None else self.wall_mu_s,
            mu_r,
            self.c_res if self.wall_c_res is None else self.wall_c_res,
            w_jkr,
        )
        return MaterialSet(
            [_named(powder, self.name), _named(wall, WALL)],
            {(self.name, self.name): pp, (self.name, WALL): pw},
        )


def _named(m: Material, name: str) -> Material:
    return Material(name, m.youngs_modulus, m.poisson_ratio, m.density)


def powder_spec(name: str) -> PowderSpec:
    """The scenes' view of the shipped powder ``name`` (``datasets/powders``,
    :func:`dem.powders.powder`); an unknown name raises :class:`dem.DemInputError`."""
    from ..powders import powder

    return PowderSpec.of(powder(name))


def alsi10mg() -> PowderSpec:
    """The paper's AlSi10Mg powder from the shipped tables."""
    return powder_spec("AlSi10Mg")


def default_powder() -> PowderSpec:
    """The powder of a config that names none (:data:`DEFAULT_POWDER`, from the tables)."""
    return powder_spec(DEFAULT_POWDER)
