"""The scenes on LAMMPS: a backend of :mod:`dem.scenes.backend` that runs each chunk's
dynamics in LAMMPS through the ``lammps`` Python module, in this process or decomposed over
N MPI ranks (``config.ranks``, ``dem run ... --np N``: :mod:`dem_lammps.scene_ranks`).

Everything at a chunk boundary stays the scene's own code: the feeder, the stop rules, the
spill removal, the settle test, the checkpoints and the measurement act on the
:class:`dem.Simulation`'s particle arrays, as on our engine. Per chunk
(:meth:`LammpsBackend.advance`):

1. **push**: the particles the scene deleted since the last chunk are deleted in LAMMPS
   (``delete_atoms ... compress no``, so atom IDs stay), the ones it inserted are created
   (``lammps_create_atoms``, then their radius, mass and spin written into LAMMPS's
   arrays). Particles are matched by our persistent id, their radius and their position
   bit for bit; LAMMPS's atom IDs are the backend's own counter, never reused.
2. **run**: ``run N pre no post no`` when nothing changed (the set-up, the neighbour lists
   and every contact's history are kept), ``run N pre yes post no`` after insertions or
   deletions (a set-up: neighbour lists rebuilt and forces recomputed; the contact history
   is kept, LAMMPS does not advance it during a set-up). :meth:`info` reports what the
   set-ups cost.
3. **pull**: positions, velocities and spins back into ``sim.p`` by atom ID (gathered from
   every rank to every rank, ``lammps_gather_concat`` with the IDs, which are not
   contiguous after deletions); ``sim.steps``, ``sim.time`` and ``sim.integrated``
   advance; particles that left the simulation's domain (or LAMMPS's box, slightly larger)
   are deleted, as :meth:`dem.Simulation.run` does.

**On N ranks** every rank holds the same ``sim`` and runs the same scene code on it, so
each push is the same on every rank: the deletions are commands (collective), the
insertions one ``lammps_create_atoms`` with the same list everywhere (each rank keeps the
atoms in its subdomain), and each rank writes radius, mass, velocity and spin into the
atoms it owns. The processor grid is ``processors * * 1``: both scenes are axisymmetric
about z, and cuts through the axis give every rank an equal wedge of the cup or heap and of
the stream falling into it all run long, where cuts in z would leave the lower ranks with
the whole bed at the end.

**The mapping** (:func:`granular_args`, :func:`region_command`, :func:`refusals`):

- materials: ``pair_style granular`` with one atom type, and each wall a
  ``fix wall/gran/region granular`` with the particle-wall interaction; E and nu go across
  (for a wall of another solid, the (E, nu) whose E* and G* are ours, :func:`lammps_elastic`);
- normal: ``hertz`` -> ``hertz/material``; ``jkr-fmin`` -> ``jkr`` (the same force and
  break point, gamma = ``w_jkr``); our default ``jkr`` (break at delta_c) is refused;
- damping: ``tsuji`` -> ``coeff_restitution`` (Hertz only: LAMMPS refuses it with JKR);
  ``viscoelastic`` -> ``viscoelastic`` with our eta_n0; ``none`` -> ``viscoelastic`` 0;
- tangential: ``mindlin`` -> ``mindlin NULL x mu_s`` (x = sqrt(2(1-nu)/(2-nu)) with Tsuji, 1
  otherwise); ``none`` -> ``linear_nohistory 0 0``;
- friction load: ``thornton`` (LAMMPS's JKR load); ``net``, ``overlap`` refused with JKR;
- rolling: ``sds`` -> ``sds k_roll gamma_roll mu_r`` exactly (the scene derives them at the
  reference contact); ``epsd`` -> the same ``sds``, k and gamma EPSD's at the reference
  contact (:func:`dem.materials.sds_at_reference_contact`), so equal to ``sds`` there and
  not elsewhere; ``cdt``, ``relative`` refused (no counterpart; sds is the closest);
- twisting: ``marshall`` -> ``twisting marshall`` (the same slider (2/3) mu_s a L per
  contact; LAMMPS's stuck-twist spring is 1/a times stiffer, ``docs/lammps.md``);
  ``marshall-lammps`` (ours with LAMMPS's spring) -> ``twisting marshall`` exactly;
  ``none`` -> none;
- walls: ``Disc`` -> a closed ``cylinder`` region ``side out``, 1e-3 d_min thick below the
  disc's plane (top face, edge); ``Cylinder`` -> an open ``cylinder`` (both end faces open:
  inner and outer face, rims); ``Cone`` -> an open ``cone``; ``Plane`` -> a ``plane`` region.
  Axes along z only;
- time step, gravity (9.81 m/s^2 down): the simulation's. Freezing is refused.

**Tangential history at the rim.** A LAMMPS region matches a particle's wall contacts from
one step to the next by the face they touch (``FixWallGranRegion::update_contacts``). An open
cylinder's inside is one face (``iwall`` 2) and its outside, rims included, another
(``iwall`` 0): a particle that slides up the inner wall of the cup over its rim starts a new
contact at the rim, with its tangential and rolling springs at zero, where our revolved
segment keeps one contact and its history. Likewise a particle passing from one wall fix to
another (the table to its lip) starts afresh, in both engines (ours keeps one history per
wall). The reset costs at most the friction a spring had built up, once per crossing; we
did not find a way round it within LAMMPS's regions and leave it, documented
(``docs/lammps.md``, "The scenes on LAMMPS").

**Curvature.** LAMMPS takes a curved region face into the effective radius of a wall contact
(R* = r R_w / (r + R_w) with R_w = -2R inside a cylinder of radius R, +2R outside a closed
one); ours treats every wall contact as flat (R* = r). In the quick cup (R = 0.29 mm,
r = 34 um) that raises R* by 6 % against the inner wall.

**Resuming.** Beside each checkpoint the backend writes LAMMPS's restart file (atoms, pair
and wall contact history) and its map of our particles to LAMMPS's atoms (:meth:`save`); a
resumed run reads them back, re-issues what a restart file does not restore (the pair
style and its coefficients: with ``pair_coeff`` alone pair granular keeps a zero cutoff and
loses the pair history; the fixes; the neighbour settings) and goes on with every contact's
history. Its first chunk starts with a set-up (``pre yes``), which evaluates the
velocity-dependent forces at the full-step velocities where the uninterrupted run would
have kept those of the half step: the resumed run is the same run to rounding, not bit
for bit. Without those files (or with files of another step) LAMMPS starts from the
checkpoint's particles with the contact history at zero.

Units: SI throughout.
"""

from __future__ import annotations

import ctypes
import math
import os
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dem.errors import InstabilityError
from dem.walls import Cone, Cylinder, Disc, Plane

from .errors import LammpsInputError, LammpsRunError
from .mpi import agree_max, load_lammps, version_string

#: set in the environment of the ranks :mod:`dem_lammps.scene_ranks` launches: the ranks
RANKS_ENV = "PIDIM_SCENE_RANKS"

#: the stop signals as numbers, for :meth:`LammpsBackend.agree` (the larger wins)
SIGNAL_CODES = {None: 0, "SIGINT": 1, "SIGTERM": 2}

if TYPE_CHECKING:
    from dem import ContactModel, Interaction, Material, Simulation
    from dem.scenes import Scene

#: the values of the scene flags this backend runs (the registry's that LAMMPS expresses)
ALLOWED = {
    "cohesion": ("none", "jkr-fmin-thornton"),
    "damping": ("tsuji (without cohesion)", "viscoelastic", "none"),
    "rolling": ("sds", "epsd (as sds matched at the reference contact)", "none"),
    "twisting": ("none", "marshall", "marshall-lammps"),
}

#: thickness of the region standing in for a (zero-thickness) disc, in smallest diameters
DISC_THICKNESS = 1e-3


def refusals(model: ContactModel) -> list[str]:
    """Why LAMMPS cannot run the contact model ``model`` (the scene's model reduced to its
    interactions): one line per sub-model without a LAMMPS counterpart, naming the flag, the
    allowed values and the closest one; empty when it can."""
    out = []
    adhesive = model.row("normal").adhesive
    cohesion = model.cohesion or f"{model.normal}-{model.friction_load}"
    if model.normal == "jkr":
        out.append(
            f"--cohesion {cohesion}: our jkr holds a contact down to delta_c, LAMMPS's jkr "
            "breaks it at the force minimum; use --cohesion jkr-fmin-thornton (LAMMPS's JKR "
            f"exactly); allowed: {', '.join(ALLOWED['cohesion'])}"
        )
    elif adhesive and model.normal != "jkr-fmin":
        out.append(
            f"--cohesion {cohesion}: no LAMMPS counterpart; allowed: "
            f"{', '.join(ALLOWED['cohesion'])}"
        )
    if adhesive and model.friction_load != "thornton":
        out.append(
            f"--cohesion {cohesion}: LAMMPS's JKR loads the sliding and rolling limits with "
            "|F_n + 2F_c| only; use --cohesion jkr-fmin-thornton"
        )
    if model.damping == "tsuji" and adhesive:
        out.append(
            "--damping tsuji: LAMMPS refuses its restitution damping (coeff_restitution) "
            "with jkr; use --damping viscoelastic (eta_n0 matched to c_res at the reference "
            f"contact), the closest; allowed: {', '.join(ALLOWED['damping'])}"
        )
    elif model.damping not in ("tsuji", "viscoelastic", "none"):
        out.append(
            f"--damping {model.damping}: no LAMMPS counterpart; allowed: "
            f"{', '.join(ALLOWED['damping'])}"
        )
    if model.rolling not in ("epsd", "sds", "none"):
        out.append(
            f"--rolling {model.rolling}: no LAMMPS counterpart; use --rolling sds (LAMMPS's "
            "exactly) or epsd (sds matched to it at the reference contact), the closest: "
            "the same slider mu_r r* L, a spring-dashpot; "
            f"allowed: {', '.join(ALLOWED['rolling'])}"
        )
    if model.tangential not in ("mindlin", "none"):
        out.append(f"tangential {model.tangential!r}: no LAMMPS counterpart (mindlin, none)")
    if model.twisting not in ALLOWED["twisting"]:
        out.append(
            f"--twisting {model.twisting}: no LAMMPS counterpart; allowed: "
            f"{', '.join(ALLOWED['twisting'])}"
        )
    return out


def lammps_elastic(a: Material, b: Material) -> tuple[float, float]:
    """``(E [Pa], nu)`` that LAMMPS, which mixes a contact as if both bodies had them, turns
    into our E* and G* of the pair ``a``-``b`` (:func:`dem.materials.effective_modulus`,
    :func:`~dem.materials.effective_shear_modulus`): a's own for a like pair; otherwise nu
    from G*/E* = (1 - nu) / (2 (2 - nu)) and E = 2 (1 - nu^2) E*."""
    from dem.materials import effective_modulus, effective_shear_modulus  # noqa: PLC0415

    if (a.youngs_modulus, a.poisson_ratio) == (b.youngs_modulus, b.poisson_ratio):
        return float(a.youngs_modulus), float(a.poisson_ratio)
    e_star, g_star = effective_modulus(a, b), effective_shear_modulus(a, b)
    rho = g_star / e_star
    nu = (4.0 * rho - 1.0) / (2.0 * rho - 1.0)
    return 2.0 * (1.0 - nu * nu) * e_star, nu


def granular_args(
    model: ContactModel,
    inter: Interaction,
    a: Material,
    b: Material,
    radius: float,
    wall: bool,
) -> str:
    """The ``pair_coeff`` / ``fix wall/gran/region granular`` model of the pair ``a``-``b``
    with coefficients ``inter`` under ``model`` (checked by :func:`refusals` first; raises
    :class:`dem_lammps.errors.LammpsInputError` otherwise). ``radius`` [m] is the reference
    sphere's (the median of the PSD) for the rolling coefficients; ``wall``: a wall pair.
    For a particle pair these are the coefficients of the bed's mapping,
    :func:`dem_lammps.coefficients.lammps_contact_coeffs` (``tests/test_lammps_scenes.py``
    checks it); a wall pair takes R* = R and the contact-point inertia on a wall."""
    why = refusals(model)
    if why:
        raise LammpsInputError("; ".join(why))
    from dem.materials import effective_modulus, sds_at_reference_contact  # noqa: PLC0415

    e, nu = lammps_elastic(a, b)
    damp = {"tsuji": inter.c_res, "viscoelastic": inter.eta_n0, "none": 0.0}[model.damping]
    if model.normal == "hertz":
        normal = f"hertz/material {e:.12g} {damp:.12g} {nu:.12g}"
    else:
        normal = f"jkr {e:.12g} {damp:.12g} {nu:.12g} {inter.w_jkr:.12g}"
    dname = "coeff_restitution" if model.damping == "tsuji" else "viscoelastic"
    if model.tangential == "mindlin":
        xt = math.sqrt(2 * (1 - nu) / (2 - nu)) if model.damping == "tsuji" else 1.0
        tang = f"mindlin NULL {xt:.12g} {inter.mu_s:.12g}"
    else:
        tang = "linear_nohistory 0 0"
    s = f"{normal} damping {dname} tangential {tang}"
    if model.rolling == "epsd":
        adhesive = model.row("normal").adhesive
        e_star = effective_modulus(a, b)
        k, g = sds_at_reference_contact(inter, e_star, radius, a.density, wall, adhesive)
        s += f" rolling sds {k:.12g} {g:.12g} {inter.mu_r:.12g}"
    elif model.rolling == "sds":
        s += f" rolling sds {inter.k_roll:.12g} {inter.gamma_roll:.12g} {inter.mu_r:.12g}"
    if model.twisting in ("marshall", "marshall-lammps"):
        s += " twisting marshall"
    return s


def _along_z(wall) -> float:
    """+1 or -1: the wall's axis along +z or -z; anything else is refused."""
    ax = np.asarray(wall.axis, dtype=float)
    ax = ax / np.linalg.norm(ax)
    if abs(abs(ax[2]) - 1.0) > 1e-12:
        raise LammpsInputError(
            f"{type(wall).__name__} with axis {tuple(wall.axis)}: the LAMMPS backend maps "
            "walls along z only"
        )
    return float(np.sign(ax[2]))


def region_command(name: str, wall, d_min: float) -> str:
    """The LAMMPS ``region`` of one of our walls (see the module's docstring), in box units
    [m]; ``d_min`` [m] sizes a disc's thickness."""
    if isinstance(wall, Plane):
        p, n = np.asarray(wall.point, float), np.asarray(wall.normal, float)
        n = n / np.linalg.norm(n)
        return (
            f"region {name} plane {p[0]:.12g} {p[1]:.12g} {p[2]:.12g} "
            f"{n[0]:.12g} {n[1]:.12g} {n[2]:.12g} side in units box"
        )
    s = _along_z(wall)
    cx, cy, cz = (float(c) for c in wall.centre)
    if isinstance(wall, Disc):
        t = DISC_THICKNESS * d_min
        lo, hi = (cz - t, cz) if s > 0 else (cz, cz + t)
        return (
            f"region {name} cylinder z {cx:.12g} {cy:.12g} {wall.radius:.12g} "
            f"{lo:.12g} {hi:.12g} side out units box"
        )
    if isinstance(wall, Cylinder):
        lo, hi = sorted((cz, cz + s * wall.height))
        return (
            f"region {name} cylinder z {cx:.12g} {cy:.12g} {wall.radius:.12g} "
            f"{lo:.12g} {hi:.12g} open 1 open 2 units box"
        )
    if isinstance(wall, Cone):
        r0, r1 = wall.bottom_radius, wall.top_radius
        if s > 0:
            lo, hi, rlo, rhi = cz, cz + wall.height, r0, r1
        else:
            lo, hi, rlo, rhi = cz - wall.height, cz, r1, r0
        return (
            f"region {name} cone z {cx:.12g} {cy:.12g} {rlo:.12g} {rhi:.12g} "
            f"{lo:.12g} {hi:.12g} open 1 open 2 units box"
        )
    raise LammpsInputError(f"wall {wall!r:.60}: no LAMMPS region for it")


def _companions(checkpoint) -> tuple[Path, Path]:
    """The backend's files beside a checkpoint: LAMMPS's restart file and the atom map."""
    base = Path(checkpoint)
    return base.with_name(base.name + ".lammps"), base.with_name(base.name + ".lammps.npz")


class LammpsBackend:
    """A scene's dynamics in a LAMMPS instance, on one process or on the MPI ranks of a
    launch (see the module's docstring).

    Parameters
    ----------
    log : str or None
        A LAMMPS log file (None: no log, no screen output).
    """

    name = "lammps"

    def __init__(self, log: str | None = None):
        try:
            self._module = load_lammps()
        except OSError as exc:  # the MPI library of the wheel did not load
            raise ImportError(f"the lammps module did not load ({exc})") from None
        self.log = log
        self.lmp = None
        self.commands: list[str] = []
        self._cost = dict(
            runs=0, setups=0, steps=0, run_wall_s=0.0, loop_s=0.0, sync_s=0.0, created=0,
            deleted=0, lost=0, velocities_set=0, restored=0,
        )  # fmt: skip
        self._version = None
        self.rank, self.size = 0, 1

    @property
    def root(self) -> bool:
        """Whether this process writes the run's files: rank 0 (after :meth:`attach`)."""
        return self.rank == 0

    # ------------------------------------------------------------------ ranks
    def spawns(self, scene: Scene) -> bool:
        """Whether this process launches the ranks of ``scene`` (``ranks`` > 1, and this
        process is not one of them)."""
        return scene.config.ranks > 1 and RANKS_ENV not in os.environ

    def spawn(self, scene: Scene, out, progress: bool, stop_after_chunks: int | None) -> dict:
        """Run ``scene`` on ``config.ranks`` MPI ranks in the claimed folder ``out``;
        returns the record rank 0 wrote (:func:`dem_lammps.scene_ranks.run_on_ranks`)."""
        from .scene_ranks import run_on_ranks  # noqa: PLC0415

        return run_on_ranks(scene, out, progress, stop_after_chunks)

    def agree(self, due: bool, signal: str | None) -> tuple[bool, str | None]:
        """The checkpoint decision and stop signal of every rank alike: a checkpoint when
        any rank's clock says one is due, the signal any rank received (SIGTERM before
        SIGINT). Collective on several ranks; one process: its own."""
        if self.size == 1:
            return due, signal
        d, code = agree_max([int(bool(due)), SIGNAL_CODES[signal]])
        names = {v: k for k, v in SIGNAL_CODES.items()}
        return bool(d), names[code]

    # ------------------------------------------------------------------ set-up
    def check(self, scene: Scene) -> None:
        """Refuse a scene this backend cannot run, naming each flag: sub-models without a
        LAMMPS counterpart (:func:`refusals`), freezing, walls not along z."""
        c = scene.config
        model = c.contact_model().reduced_to(c.materials().interactions.values())
        why = refusals(model)
        if c.freeze_speed is not None:
            why.append("--freeze-speed: freezing is our engine's; leave it unset")
        for w in scene.walls:
            if not isinstance(w, Plane):
                try:
                    _along_z(w)
                except LammpsInputError as exc:
                    why.append(str(exc))
        if why:
            raise LammpsInputError("--backend lammps cannot run this scene: " + "; ".join(why))
        if self.spawns(scene):
            from .mpi import find_mpiexec  # noqa: PLC0415

            find_mpiexec()  # MpiNotFoundError before anything is written

    def attach(self, scene: Scene, sim: Simulation, checkpoint=None) -> None:
        """Start LAMMPS with ``sim``'s box, walls, materials, time step and gravity, and its
        particles: none for a new run. A run resumed from the checkpoint file ``checkpoint``
        restarts from the LAMMPS restart file :meth:`save` wrote beside it, contact history
        included, when that file is of the same step; otherwise LAMMPS starts from the
        checkpoint's particles with every contact's history at zero."""
        self.close()
        c = scene.config
        ms = sim.materials
        model = sim.model
        radius = 0.5 * c.psd.median
        d_max, d_min = c.psd.d_max, c.psd.d_min
        solid = ms.materials[0]
        pp = granular_args(
            model, ms.interaction(solid.name, solid.name), solid, solid, radius, wall=False
        )
        # LAMMPS's box: the domain with a margin, so that what leaves the domain during a
        # chunk is still there to be deleted by our rule at its end
        pad = 4.0 * d_max
        lo, hi = sim.lo - pad, sim.hi + pad
        g = np.asarray(sim.gravity, float)
        gm = float(np.linalg.norm(g))
        # the grid must precede the box (create_box or read_restart): cuts through the axis
        grid = ["processors * * 1"]
        box = [
            "units si",
            "atom_style sphere",
            "atom_modify map array",
            "dimension 3",
            "boundary f f f",
            "newton off",
            f"region box block {lo[0]:.12g} {hi[0]:.12g} {lo[1]:.12g} {hi[1]:.12g} "
            f"{lo[2]:.12g} {hi[2]:.12g} units box",
            "create_box 1 box",
        ]
        # what a restart file does not hold, or does not restore: the pair style is given
        # again (given only its coefficients, pair granular restored from a restart keeps a
        # zero cutoff and drops the pair contacts' history)
        rest = [
            "pair_style granular",
            "comm_modify vel yes",
            # the default skin is 1 mm in SI units: ours (0.2 r_min, more with JKR's reach)
            f"neighbor {sim.skin:.12g} bin",
            "neigh_modify delay 0 every 1 check yes",
            f"pair_coeff 1 1 {pp}",
            f"timestep {sim.dt:.15g}",
            "fix integ all nve/sphere",
        ]
        if gm > 0:
            u = g / gm
            rest.append(
                f"fix grav all gravity {gm:.15g} vector {u[0]:.15g} {u[1]:.15g} {u[2]:.15g}"
            )
        for k, w in enumerate(sim.walls):
            mat = ms.materials[ms.index(w.material)]
            inter = ms.interaction(solid.name, w.material)
            wm = granular_args(model, inter, solid, mat, radius, wall=True)
            rest.append(region_command(f"w{k}", w, d_min))
            rest.append(f"fix w{k} all wall/gran/region granular {wm} region w{k}")
        rest += ["thermo_style custom step atoms ke cpu", "thermo_modify lost ignore norm no"]
        snapshot = self._snapshot_of(checkpoint, sim)
        if snapshot is not None:
            box = [f'read_restart "{_companions(checkpoint)[0]}"']
        cmds = grid + box + rest
        args = ["-log", self.log or "none", "-screen", "none", "-nocite"]
        self.lmp = self._module.lammps(cmdargs=args)
        self._version = version_string(self.lmp)
        self._join_ranks(c.ranks)
        try:
            for cmd in cmds:
                self.lmp.command(cmd)
        except Exception as exc:  # LAMMPS raises a plain Exception with its error line
            raise LammpsRunError(f"LAMMPS set-up failed at {cmd!r}: {exc}") from None
        self.commands = cmds
        self._ids = np.zeros(0, dtype=np.int64)
        self._tags = np.zeros(0, dtype=np.int64)
        self._x = np.zeros((0, 3))
        self._v = np.zeros((0, 3))
        self._w = np.zeros((0, 3))
        self._r = np.zeros(0)
        self._next_tag = 1
        self._set_up = False
        if snapshot is not None:
            for k in ("ids", "tags", "x", "v", "w", "r"):
                setattr(self, f"_{k}", snapshot[k])
            self._next_tag = int(snapshot["next_tag"])
            self._cost["restored"] += 1

    def _join_ranks(self, ranks: int) -> None:
        """This process's rank and the ranks' number, from LAMMPS; refuses a launch on
        another number of ranks than the config's ``ranks`` (e.g. ``mpiexec -n 2 dem run``
        without ``--np 2``, where every rank would write the files)."""
        self.rank = int(self.lmp.extract_setting("world_rank"))
        self.size = int(self.lmp.extract_setting("world_size"))
        if self.size != ranks:
            self.close()
            raise LammpsRunError(
                f"LAMMPS runs on {self.size} MPI ranks but the scene asks for {ranks} "
                f"(--np {ranks}); run it with --np N and no mpiexec of your own: the run "
                "launches its ranks itself"
            )

    @staticmethod
    def _snapshot_of(checkpoint, sim: Simulation) -> dict | None:
        """The backend's state saved beside ``checkpoint`` (:meth:`save`), if both its files
        are there and of ``sim``'s step; else None."""
        if checkpoint is None:
            return None
        restart, npz = _companions(checkpoint)
        if not (restart.exists() and npz.exists()):
            return None
        try:
            with np.load(npz, allow_pickle=False) as z:
                snap = {k: z[k] for k in z.files}
        except (OSError, ValueError):
            return None
        if int(snap["steps"]) != int(sim.steps):
            return None
        return snap

    def save(self, checkpoint, sim: Simulation) -> None:
        """Write LAMMPS's restart file (atoms, contact and wall history) and the map of our
        particles to its atoms beside the checkpoint file ``checkpoint``
        (``checkpoint.npz.lammps``, ``checkpoint.npz.lammps.npz``), each atomically; the map
        carries ``sim``'s step, so that a restart file of another step is never used. On
        several ranks every rank calls it (``write_restart`` is collective) and rank 0
        writes the files."""
        if self.lmp is None:
            return
        restart, npz = _companions(checkpoint)
        tmp = restart.with_name(restart.name + ".tmp")
        self.lmp.command(f'write_restart "{tmp}"')  # collective; rank 0 writes the file
        if not self.root:
            return
        os.replace(tmp, restart)
        tmpz = npz.with_name(npz.name + ".tmp.npz")
        np.savez(
            tmpz,
            ids=self._ids,
            tags=self._tags,
            x=self._x,
            v=self._v,
            w=self._w,
            r=self._r,
            next_tag=self._next_tag,
            steps=int(sim.steps),
        )
        os.replace(tmpz, npz)

    # ------------------------------------------------------------------ a chunk
    def advance(self, sim: Simulation, steps: int, progress: bool = False) -> None:
        """``steps`` steps of LAMMPS on ``sim``'s particles: push the scene's insertions and
        deletions, run, pull the state back, delete what left the domain."""
        if self.lmp is None:
            raise LammpsRunError("the LAMMPS backend is not attached to a simulation")
        t0 = time.perf_counter()
        changed = self._push(sim)
        t1 = time.perf_counter()
        if sim.p.n:
            pre = "yes" if (changed or not self._set_up) else "no"
            try:
                self.lmp.command(f"run {int(steps)} pre {pre} post no")
            except Exception as exc:
                raise LammpsRunError(f"LAMMPS run failed at step {sim.steps}: {exc}") from None
            self._set_up = True
            c = self._cost
            c["runs"] += 1
            c["setups"] += pre == "yes"
            c["steps"] += int(steps)
            c["loop_s"] += float(self.lmp.last_thermo().get("CPU", 0.0))
        t2 = time.perf_counter()
        n = sim.p.n
        self._pull(sim)
        sim.steps += int(steps)
        sim.time += int(steps) * sim.dt
        sim.integrated += n * int(steps)
        t3 = time.perf_counter()
        self._cost["run_wall_s"] += t2 - t1
        self._cost["sync_s"] += (t1 - t0) + (t3 - t2)

    def _local(self):
        """LAMMPS's local atoms: (tags, x, v, omega, radius, rmass), views of its arrays."""
        nlocal = int(self.lmp.extract_global("nlocal"))
        get = self.lmp.numpy.extract_atom
        if nlocal == 0:
            z3 = np.zeros((0, 3))
            return np.zeros(0, dtype=np.int64), z3, z3, z3, np.zeros(0), np.zeros(0)
        return (
            np.asarray(get("id")[:nlocal], dtype=np.int64),
            get("x")[:nlocal],
            get("v")[:nlocal],
            get("omega")[:nlocal],
            get("radius")[:nlocal],
            get("rmass")[:nlocal],
        )

    def _push(self, sim: Simulation) -> bool:
        """Bring LAMMPS's atoms to ``sim.p``: delete what the scene deleted, create what it
        inserted, set velocities it changed. Returns whether atoms were created or deleted."""
        p = sim.p
        if p.n and np.any(p.mat != 0):
            raise LammpsInputError("the LAMMPS backend runs one particle material (id 0)")
        n_old = len(self._ids)
        match = np.zeros(p.n, dtype=bool)
        cand = np.zeros(p.n, dtype=np.int64)
        if n_old and p.n:
            order = np.argsort(self._ids, kind="stable")
            sorted_ids = self._ids[order]
            k = np.clip(np.searchsorted(sorted_ids, p.ids), 0, n_old - 1)
            cand = order[k]
            match = (
                (sorted_ids[k] == p.ids)
                & (self._r[cand] == p.r)
                & np.all(self._x[cand] == p.x, axis=1)
            )
        kept = np.zeros(n_old, dtype=bool)
        kept[cand[match]] = True
        gone = self._tags[~kept]
        new = ~match
        tags = np.empty(p.n, dtype=np.int64)
        tags[match] = self._tags[cand[match]]
        tags[new] = np.arange(self._next_tag, self._next_tag + int(new.sum()))
        self._next_tag += int(new.sum())
        lmp = self.lmp
        if gone.size:
            for s in range(0, gone.size, 2000):
                lmp.command("group gone id " + " ".join(str(t) for t in gone[s : s + 2000]))
            lmp.command("delete_atoms group gone compress no")
            lmp.command("group gone delete")
            self._cost["deleted"] += int(gone.size)
        if new.any():
            m = int(new.sum())
            self._clear_ghosts()
            made = lmp.create_atoms(
                m, tags[new].tolist(), [1] * m, p.x[new].ravel().tolist(), p.v[new].ravel().tolist()
            )
            if made != m:
                raise LammpsRunError(
                    f"LAMMPS created {made} of {m} inserted particles (outside its box?)"
                )
            self._cost["created"] += m
        # radius, mass, spin of the new atoms; velocities the scene changed
        vel = match.copy()
        if match.any():
            vel[match] = ~(
                np.all(self._v[cand[match]] == p.v[match], axis=1)
                & np.all(self._w[cand[match]] == p.w[match], axis=1)
            )
        if new.any() or vel.any():
            self._set_owned(p, tags, new | vel)
            self._cost["velocities_set"] += int(vel.sum())
        self._ids, self._tags = p.ids.copy(), tags
        self._x, self._v, self._w, self._r = p.x.copy(), p.v.copy(), p.w.copy(), p.r.copy()
        changed = bool(gone.size or new.any())
        if changed:
            # the next run sets up, also when this push was not advance's own: a run with
            # `pre no` after new atoms decides its neighbour-list rebuilds on their
            # positions at the last build, which LAMMPS never set (uninitialised memory)
            self._set_up = False
        return changed

    def _clear_ghosts(self) -> None:
        """Forget the ghost atoms before ``lammps_create_atoms``, as LAMMPS's
        ``create_atoms`` and ``delete_atoms`` commands do (``atom->nghost = 0``): the
        library call appends the new atoms over the ghosts' slots and then maps
        nlocal + nghost atoms, past the arrays' end (a segfault on several ranks; one
        process in our box has no ghosts). The ``run ... pre yes`` after an insertion
        builds the ghosts again."""
        if self.size == 1:
            return
        lib = self.lmp.lib
        lib.lammps_extract_global.restype = ctypes.c_void_p
        ptr = lib.lammps_extract_global(self.lmp.lmp, b"nghost")
        ctypes.c_int.from_address(ptr).value = 0

    def _set_owned(self, p, tags: np.ndarray, sel: np.ndarray) -> None:
        """Write velocity, spin, radius and mass of our particles ``sel`` (their LAMMPS
        atoms ``tags``) into the atoms this rank owns (on one process: all of them)."""
        ltag, _, lv, lw, lr, lm = self._local()
        if not len(ltag):
            return
        lorder = np.argsort(ltag)
        k = np.clip(np.searchsorted(ltag[lorder], tags), 0, len(ltag) - 1)
        mine = sel & (ltag[lorder][k] == tags)
        i = lorder[k[mine]]
        lv[i] = p.v[mine]
        lw[i] = p.w[mine]
        lr[i] = p.r[mine]
        lm[i] = p.m[mine]

    def _gathered(self):
        """Every rank's atoms on every rank: (tags, x, v, omega), in the ranks' order
        (``lammps_gather_concat``, collective; the atom IDs need not be contiguous)."""
        n = int(self.lmp.get_natoms())
        lmp = self.lmp
        tags = np.ctypeslib.as_array(lmp.gather_concat("id", 0, 1)).astype(np.int64)
        arrays = [
            np.ctypeslib.as_array(lmp.gather_concat(k, 1, 3)).reshape(n, 3)
            for k in ("x", "v", "omega")
        ]
        return (tags, *arrays)

    def _pull(self, sim: Simulation) -> None:
        """LAMMPS's state into ``sim.p`` by atom ID; then delete the particles LAMMPS lost or
        that left the domain (deleted in LAMMPS at the next push)."""
        p = sim.p
        if p.n == 0:
            return
        ltag, lx, lv, lw = self._gathered()
        found = np.zeros(p.n, dtype=bool)
        at = np.zeros(0, dtype=np.int64)
        if len(ltag):
            lorder = np.argsort(ltag)
            k = np.clip(np.searchsorted(ltag[lorder], self._tags), 0, len(ltag) - 1)
            found = ltag[lorder][k] == self._tags
            at = lorder[k[found]]
        p.x[found] = lx[at]
        p.v[found] = lv[at]
        p.w[found] = lw[at]
        if not (np.all(np.isfinite(p.x[found])) and np.all(np.isfinite(p.v[found]))):
            raise InstabilityError(
                f"LAMMPS returned non-finite positions or velocities by step {sim.steps}: "
                f"lower dt (dt = {sim.dt:.3e} s) or E (youngs_modulus)",
                "nonfinite",
                sim.steps,
                "dt",
            )
        lost = ~found
        self._cost["lost"] += int(lost.sum())
        # what LAMMPS holds now, for the next push
        self._ids, self._tags = p.ids[found].copy(), self._tags[found]
        self._x, self._v, self._w, self._r = (
            p.x[found].copy(), p.v[found].copy(), p.w[found].copy(), p.r[found].copy()
        )  # fmt: skip
        outside = ~np.all((p.x >= sim.lo) & (p.x <= sim.hi), axis=1)
        gone = lost | outside
        if gone.any():
            sim.remove(gone)

    # ------------------------------------------------------------------ record
    def info(self) -> dict:
        """The run record's ``backend_info``: LAMMPS's version, the commands of the set-up,
        and what the chunks cost: runs, set-ups (``pre yes``), steps, the wall time of the
        ``run`` commands and LAMMPS's loop time in them [s] (their difference is the
        set-ups' cost, ``restart_s``), the time spent pushing and pulling the arrays
        (``sync_s``), atoms created, deleted, lost; and the MPI ``ranks`` (the times are
        rank 0's)."""
        c = dict(self._cost)
        c["restart_s"] = max(0.0, c["run_wall_s"] - c["loop_s"])
        return dict(
            name=self.name,
            version=self._version,
            ranks=self.size,
            cost=c,
            commands=list(self.commands),
        )

    def close(self) -> None:
        """Close the LAMMPS instance (a later :meth:`attach` opens a new one)."""
        if self.lmp is not None:
            self.lmp.close()
            self.lmp = None
