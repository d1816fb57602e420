"""Writing the LAMMPS input: the data file of the bed and the command lists of a run.

Box convention: ``box = [[xlo, xhi], [ylo, yhi], [zlo, zhi]]`` in metres.  The planes
``x = xlo``, ``x = xhi``, ``y = ylo``, ``y = yhi`` are side walls and ``z = zlo`` is the floor
(``fix wall/gran``), all with the particle-particle model of
:func:`dem_lammps.coefficients.granular_model_args`.  ``zhi`` is only the initial top of the
domain (open top: the LAMMPS domain is shrink-wrapped upward, so no particle is lost).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import numpy.typing as npt

from .coefficients import granular_model_args

#: One settling stage: ``(steps, gravity factor, cohesion factor)``.
Stage = tuple[int, float, float]


def write_data_file(
    path: str, positions: npt.ArrayLike, radii: npt.ArrayLike, params: dict, domain: npt.ArrayLike
) -> None:
    """Write the bed as a LAMMPS ``atom_style sphere`` data file (one atom type, density
    ``params['density']``, diameters ``2 r``) in the ``domain`` ``[[lo, hi]] * 3`` [m]."""
    pos = np.asarray(positions, dtype=float)
    r = np.asarray(radii, dtype=float)
    n = len(r)
    rho = float(params["density"])
    with open(path, "w") as f:
        f.write("pidim DEM bed for LAMMPS (atom_style sphere)\n\n")
        f.write(f"{n} atoms\n1 atom types\n\n")
        for (lo, hi), ax in zip(domain, "xyz"):
            f.write(f"{lo:.12e} {hi:.12e} {ax}lo {ax}hi\n")
        f.write("\nAtoms # sphere\n\n")
        lines = [
            f"{i + 1} 1 {2 * r[i]:.12e} {rho:.9g} "
            f"{pos[i, 0]:.12e} {pos[i, 1]:.12e} {pos[i, 2]:.12e}\n"
            for i in range(n)
        ]
        f.writelines(lines)


def resolve_stages(
    settle_steps: int,
    settle_gravity_factor: float,
    settle_cohesion_factor: float,
    stages: Iterable[Sequence] | None,
) -> list[Stage]:
    """The settling stages of a run: ``stages`` when given (stages of 0 steps dropped), else
    one stage of ``settle_steps`` (none when 0)."""
    if stages is not None:
        return [(int(a), float(b), float(c)) for a, b, c in stages if int(a) > 0]
    if settle_steps and settle_steps > 0:
        return [(int(settle_steps), float(settle_gravity_factor), float(settle_cohesion_factor))]
    return []


def build_commands(
    data_file: str,
    box: npt.ArrayLike,
    params: dict,
    coeffs: dict,
    *,
    nprocs: int = 1,
    skin: float = 5e-6,
    settle_stages: Iterable[Stage] = (),
    n_steps: int = 0,
) -> dict:
    """LAMMPS commands as three lists: ``setup``, ``settle`` and ``run``.

    ``settle_stages`` is a sequence of ``(steps, gravity_factor,
    cohesion_factor)``: untimed runs with gravity ``g * gravity_factor`` and
    JKR cohesion ``gamma * cohesion_factor`` (same model otherwise, walls
    included).  Before the timed run the benchmark model (cohesion 1x) and
    real gravity are (re)issued; re-issuing ``pair_coeff`` between runs keeps
    the contact history.
    """
    box = np.asarray(box, dtype=float)
    g = float(params["gravity"])
    walls = [
        f"xplane {box[0, 0]:.12e} {box[0, 1]:.12e}",
        f"yplane {box[1, 0]:.12e} {box[1, 1]:.12e}",
        f"zplane {box[2, 0]:.12e} NULL",
    ]

    def model_cmds(cf: float, gf: float, first: bool) -> list[str]:
        m = granular_model_args(coeffs, cf)
        cmds = [] if first else [f"unfix wall{k}" for k in range(len(walls))] + ["unfix grav"]
        cmds.append(f"pair_coeff * * {m}")
        cmds += [f"fix wall{k} all wall/gran granular {m} {w}" for k, w in enumerate(walls)]
        cmds.append(f"fix grav all gravity {g * gf:.9g} vector 0 0 -1")
        return cmds

    setup = [
        "units si",
        "atom_style sphere",
        "atom_modify map array",
        "dimension 3",
        "boundary f f fm",
        "newton off",
        "comm_modify vel yes",
        "processors * * 1",
        f"read_data {data_file}",
        f"neighbor {skin:.9g} bin",
        "neigh_modify delay 0 every 1 check yes",
        "pair_style granular",
        f"timestep {float(params['dt']):.12e}",
        "fix integ all nve/sphere",
        "compute cont all contact/atom",
        "compute ncont all reduce sum c_cont",
        "thermo_style custom step atoms ke c_ncont cpu",
        "thermo_modify norm no lost error",
    ]
    settle: list[str] = []
    current = None
    for steps, gf, cf in settle_stages:
        if current != (gf, cf):
            settle += model_cmds(cf, gf, current is None)
            current = (gf, cf)
        settle += [f"thermo {max(1, steps)}", f"run {steps}"]
    # the timed run: benchmark model and real gravity (not re-issued if already
    # active, so wall-contact history is kept)
    run = [] if current == (1.0, 1.0) else model_cmds(1.0, 1.0, current is None)
    run += [f"thermo {max(1, n_steps)}"]
    return {"setup": setup, "settle": settle, "run": run, "n_steps": int(n_steps)}
