"""The simulation: particles, materials, walls and a contact model, advanced in time.

:class:`Simulation` validates and derives everything once (pair parameter table, wall table,
the reduced contact model, history layout, neighbour-list sizes) and then hands arrays to the
compiled step loop of :mod:`dem.kernels.step`. It owns the stability guards and checkpoints.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Callable, Sequence

import numba
import numpy as np

from .errors import DemInputError, InstabilityError
from .freezing import Freezing
from .kernels import ids
from .kernels.energy import potential_and_forces
from .kernels.freeze import ACTIVE, F_EREMOVED, F_IMPULSE, NFSTATE
from .kernels.neighbours import remap_pairs, remap_values
from .kernels.step import advance, call_specialised
from .materials import MaterialSet
from .models import ContactModel
from .particles import FIELDS, Particles
from .timestep import hertz_contact_time, hertz_peak_overlap, rayleigh_time
from .units import check_range, to_si
from .walls import Cone, Cylinder, Disc, Plane, wall_from_dict, wall_table, wall_to_dict

#: format tag of checkpoint files
CHECKPOINT_FORMAT = "dem-checkpoint-1"

#: Default of ``Simulation(specialise=...)``. True compiles one step per combination of
#: sub-models (fastest; each new combination costs ~15 s of compilation, cached on disk);
#: False runs one generic step that branches on the model ids at run time (one compilation
#: for all combinations; the test suite uses it to keep compile time down).
SPECIALISE = True

#: Most cells the neighbour grid may have (cells per axis multiplied); a larger domain is
#: refused before any kernel runs.
MAX_CELLS = 5e7

#: Two centres closer than this fraction of the smaller radius are "coincident".
COINCIDENT = 1e-6


def _vector(value, name, unit):
    """A finite float 3-vector, or a :class:`DemInputError` naming ``name``."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise DemInputError(
            f"{name} must be a 3-vector of numbers [{unit}], got {value!r:.60}"
        ) from None
    if a.size != 3:
        raise DemInputError(f"{name} must be a 3-vector [{unit}], got shape {a.shape}")
    a = a.reshape(3)
    if not np.all(np.isfinite(a)):
        k = int(np.flatnonzero(~np.isfinite(a))[0])
        raise DemInputError(
            f"{name} = {a.tolist()} [{unit}] is not finite (component {k}): give finite numbers"
        )
    return a


class Simulation:
    """A DEM simulation of spheres.

    Every input is validated here (and particles again in :meth:`add`): finite numbers,
    ranges, shapes, material ids; a failure raises :class:`DemInputError` naming the
    parameter, so that a bad input is never reported later as an instability.

    Parameters
    ----------
    particles : Particles
    materials : MaterialSet
        Every material pair that can meet (particle-particle, particle-wall) must have an
        :class:`~dem.materials.Interaction`.
    walls : sequence of walls from :mod:`dem.walls`.
    dt : float
        Time step [s]; see :func:`dem.timestep.time_step`. Refused above the Rayleigh time
        of the smallest particle unless ``force_dt``.
    domain : (lo, hi)
        Box [m] that particles may occupy; particles that leave it are deleted (counted in
        :attr:`removed`).
    model : ContactModel
        Sub-models per slot; slots whose coefficients are zero for all interactions of
        ``materials`` are dropped
        (:meth:`ContactModel.reduced_to`) so that they are not compiled in.
    gravity : 3-vector [m/s^2].
    skin : float, optional
        Verlet skin [m]; default 0.2 r_min.
    max_overlap : float
        Largest overlap / smaller radius allowed before the run stops (default 0.05).
    specialise : bool, optional
        Compile a step for exactly this model (default :data:`SPECIALISE`).
    energy_guard : float or None
        Relative tolerance of the energy-growth guard, active while the system has no energy
        source (no JKR, no insertion): total mechanical energy may not rise above its running
        minimum by more than this fraction of the energy scale. ``None`` disables it.
    check_start : bool
        Check the initial state (default True): every particle inside the domain, no two
        particles coincident or overlapping by more than ``max_overlap`` of the smaller
        radius. :meth:`load` skips it (a checkpoint holds the engine's own state).
    parallel_threshold : int, optional
        Fewest particles for which a chunk runs on all numba threads (default: the class
        attribute, 1000); fewer run on one thread. Results are bitwise the same either way.
    freeze : Freezing or None
        Freeze particles at rest (:class:`dem.freezing.Freezing`, ``docs/dem_engine.md``,
        "Freezing"); None, the default, integrates every particle every step.

    """

    def __init__(
        self,
        particles: Particles,
        materials: MaterialSet,
        dt: float,
        domain: tuple[Sequence[float], Sequence[float]],
        walls: Sequence = (),
        model: ContactModel | None = None,
        gravity: Sequence[float] = (0.0, 0.0, -9.81),
        skin: float | None = None,
        max_overlap: float = 0.05,
        energy_guard: float | None = 0.05,
        force_dt: bool = False,
        specialise: bool | None = None,
        check_start: bool = True,
        parallel_threshold: int | None = None,
        freeze: Freezing | None = None,
    ):
        if not isinstance(materials, MaterialSet):
            raise DemInputError("materials must be a dem.MaterialSet")
        if not isinstance(particles, Particles):
            raise DemInputError("particles must be dem.Particles (see Particles.spheres)")
        self.materials = materials
        try:
            self.walls = tuple(walls)
        except TypeError:
            raise DemInputError(f"walls must be a sequence of walls, got {walls!r:.60}") from None
        for k, wall in enumerate(self.walls):
            if not isinstance(wall, (Plane, Disc, Cylinder, Cone)):
                raise DemInputError(
                    f"walls[{k}] = {wall!r:.60} is not a dem wall (Plane, Disc, Cylinder or Cone)"
                )
        if model is not None and not isinstance(model, ContactModel):
            raise DemInputError(f"model must be a dem.ContactModel, got {type(model).__name__}")
        self.requested_model = model or ContactModel()
        self.dt = to_si(dt, "s", "dt")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise DemInputError(f"dt = {self.dt!r} [s] is out of range: dt must be finite and > 0")
        self.force_dt = bool(force_dt)
        self.specialise = SPECIALISE if specialise is None else bool(specialise)
        self.gravity = _vector(gravity, "gravity", "m/s^2")
        try:
            lo, hi = domain
        except (TypeError, ValueError):
            raise DemInputError(
                f"domain must be a pair (lo, hi) of 3-vectors [m], got {domain!r:.60}"
            ) from None
        lo, hi = _vector(lo, "domain lo", "m"), _vector(hi, "domain hi", "m")
        if not np.all(hi > lo):
            k = int(np.flatnonzero(~(hi > lo))[0])
            raise DemInputError(
                f"domain must have hi > lo in every axis, got {lo}, {hi} "
                f"(axis {k}: {hi[k]} <= {lo[k]})"
            )
        self.lo, self.hi = lo, hi
        self.max_overlap = float(
            check_range(
                to_si(max_overlap, "", "max_overlap"),
                "max_overlap",
                0.0,
                low_open=True,
                finite=False,
            )
        )
        if energy_guard is not None:
            check_range(to_si(energy_guard, "", "energy_guard"), "energy_guard", 0.0, low_open=True)
        self.energy_guard = energy_guard
        if skin is not None:
            check_range(to_si(skin, "m", "skin"), "skin [m]", 0.0, low_open=True)
        self._skin = skin
        if parallel_threshold is not None:
            if (
                isinstance(parallel_threshold, bool)
                or not isinstance(parallel_threshold, (int, np.integer))
                or parallel_threshold < 0
            ):
                raise DemInputError(
                    f"parallel_threshold = {parallel_threshold!r} must be an "
                    "integer >= 0 [particles]"
                )
            self.parallel_threshold = int(parallel_threshold)
        if freeze is not None and not isinstance(freeze, Freezing):
            raise DemInputError(
                f"freeze must be a dem.freezing.Freezing or None, got {freeze!r:.60}"
            )
        self.freeze = freeze
        particles.check(materials)
        self.p = particles
        self.time = 0.0
        self.steps = 0
        self.removed = 0
        self.rebuilds = 0
        #: particle-steps integrated (frozen particles are not)
        self.integrated = 0
        #: pair-steps the pair loop visited: every listed pair each step without freezing,
        #: with it only the compacted list (pairs with a member not frozen)
        self.pair_visits = 0
        #: kinetic energy [J] set to zero by freezing, in all
        self.freeze_energy = 0.0
        #: numba threads the last chunk ran on
        self.threads_used = 0
        self._energy_min = None
        self._energy_checked = -(10**18)
        self.extra = None
        self._configure()
        if check_start:
            self._check_inside(self.p.x, 0)
            self._check_overlaps(self.p.x, self.p.r, 0)
        self._new_pair_list()
        self._whist = np.zeros((self.p.n, len(self.walls), self.model.history_size))
        self._wactive = np.zeros((self.p.n, len(self.walls)), dtype=np.uint8)
        self._frozen, self._calm, self._fstate = self._freeze_arrays(self.p.n)

    @staticmethod
    def _freeze_arrays(n):
        """The per-particle state of freezing (:mod:`dem.kernels.freeze`) of n active
        particles."""
        return (
            np.zeros((n, 3), dtype=np.uint8),
            np.zeros(n, dtype=np.int64),
            np.zeros((n, NFSTATE)),
        )

    def set_freezing(self, freeze: Freezing | None) -> None:
        """Switch freezing on with new thresholds, or off (None). Every particle becomes
        active; the frozen ones start again from rest."""
        if freeze is not None and not isinstance(freeze, Freezing):
            raise DemInputError(
                f"freeze must be a dem.freezing.Freezing or None, got {freeze!r:.60}"
            )
        self.freeze = freeze
        self._configure()
        self._frozen, self._calm, self._fstate = self._freeze_arrays(self.p.n)
        self._forget_forces()

    def frozen(self) -> np.ndarray:
        """Mask of the particles frozen now (all False without freezing)."""
        return self._frozen[:, 0] != ACTIVE

    # ----------------------------------------------------------------- set-up
    def _configure(self):
        """Derive tables, the reduced model and neighbour sizes from the current state."""
        wall_mats = [self.materials.index(w.material) for w in self.walls]
        pairs = self.materials.pairs_of(np.unique(self.p.mat).tolist(), wall_mats)
        self.params = self.materials.table(pairs)
        self.wall_table, self.wall_mask = wall_table(self.walls, self.materials)
        # reduce over every interaction of the set (not only the pairs present now), so
        # that particles added later never change the compiled model
        self.model = self.requested_model.reduced_to(self.materials.interactions.values())
        self.model.check(self.materials.interactions)
        self._check_dt()
        r = self.p.r
        rmin = float(r.min()) if r.size else 1.0
        rmax = float(r.max()) if r.size else 1.0
        self.skin = 0.2 * rmin if self._skin is None else float(self._skin)
        # the widest gap at which a contact still holds (JKR: |delta_c| at the largest r*
        # and surface energy and the smallest E* of the pairs in use)
        jkr_range = self.model.reach(rmax, self.params[np.isfinite(self.params[..., 0])])
        if jkr_range > 0.1 * rmin:
            raise DemInputError(
                f"w_jkr is so large that a JKR contact would hold to a gap of {jkr_range:.3g} m "
                f"(> 0.1 of the smallest radius {rmin:.3g} m), beyond the model's validity; "
                "lower w_jkr or raise E (youngs_modulus)"
            )
        if jkr_range >= 0.5 * self.skin:
            self.skin = 4.0 * jkr_range
        self.reach = self.skin
        self.trigger = 0.5 * (self.skin - jkr_range)
        self.cell = 2.0 * rmax + self.reach
        # count in floats: the product of the cells per axis can overflow int64
        per_axis = np.maximum(1.0, np.ceil((self.hi - self.lo) / self.cell))
        total = float(np.prod(per_axis))
        if not np.isfinite(total) or total > MAX_CELLS:
            size = " x ".join(f"{s:.3g}" for s in self.hi - self.lo)
            cells = " x ".join(f"{c:.3g}" for c in per_axis)
            raise DemInputError(
                f"domain {size} m is too large for the neighbour grid: {cells} = {total:.3g} "
                f"cells of {self.cell:.3g} m (2 x largest radius {rmax:.3g} m + skin "
                f"{self.reach:.3g} m), more than {MAX_CELLS:.3g}; shrink the domain to where "
                "the particles can go, or use larger particles"
            )
        self.dims = per_axis.astype(np.int64)
        # freezing's parameters; a moving particle within the skin wakes a frozen one
        self._fprm = (self.freeze or Freezing()).table(
            self.skin, float(np.linalg.norm(self.gravity))
        )

    def _check_inside(self, x, first):
        """Every particle of positions ``x`` (indices from ``first`` on) must start inside
        the domain (one outside would be deleted silently at the first chunk)."""
        out = np.flatnonzero(~np.all((x >= self.lo) & (x <= self.hi), axis=1))
        if out.size:
            k = first + int(out[0])
            raise DemInputError(
                f"particle {k} at {x[int(out[0])].tolist()} [m] is outside the domain "
                f"{self.lo.tolist()}..{self.hi.tolist()} [m] ({out.size} particle(s) outside): "
                "it would be deleted at once; move it inside or enlarge the domain"
            )

    def _check_overlaps(self, x, r, first):
        """No two particles of positions ``x`` and radii ``r`` (at least one of index >=
        ``first``) may start coincident or overlapping by more than ``max_overlap`` of the
        smaller radius: the guards would stop the run and blame the time step."""
        n = len(r)
        if n < 2 or first >= n:
            return
        from scipy.spatial import cKDTree

        reach = 2.0 * float(r.max())
        if first == 0:
            pairs = cKDTree(x).query_pairs(reach, output_type="ndarray")
            i, j = pairs[:, 0], pairs[:, 1]
        else:
            near = cKDTree(x).query_ball_point(x[first:], reach, return_sorted=True)
            i = np.repeat(np.arange(first, n), [len(q) for q in near]).astype(np.int64)
            j = np.fromiter((q for qs in near for q in qs), dtype=np.int64, count=i.size)
            keep = (j != i) & ((j < first) | (j > i))  # each pair once
            i, j = i[keep], j[keep]
        if i.size == 0:
            return
        i, j = np.minimum(i, j), np.maximum(i, j)
        d = np.sqrt(np.sum((x[i] - x[j]) ** 2, axis=1))
        rmin = np.minimum(r[i], r[j])
        when = (
            "at the start"
            if first == 0
            else (f"on insertion (particles {first}..{n - 1} were just added)")
        )
        same = np.flatnonzero(d < COINCIDENT * rmin)
        if same.size:
            k = same[np.lexsort((j[same], i[same]))[0]]
            raise DemInputError(
                f"particles {i[k]} and {j[k]} are coincident {when} (centres "
                f"{d[k]:.3g} m apart, radii {r[i[k]]:.3g} and {r[j[k]]:.3g} m); "
                "separate them"
            )
        over = (r[i] + r[j] - d) / rmin
        k = int(np.argmax(over))
        if over[k] > self.max_overlap:
            raise DemInputError(
                f"particles {i[k]} and {j[k]} overlap by {over[k]:.3g} of the smaller radius "
                f"{when}, beyond max_overlap = {self.max_overlap}; separate them "
                "(or raise max_overlap)"
            )

    def _check_dt(self):
        if self.p.n == 0 or self.force_dt:
            return
        tr = min(
            rayleigh_time(float(self.p.r[self.p.mat == k].min()), self.materials.materials[k])
            for k in np.unique(self.p.mat)
        )
        if self.dt > tr:
            raise DemInputError(
                f"dt = {self.dt:.3e} s exceeds the Rayleigh time T_r = {tr:.3e} s of the "
                f"smallest particle (f = T_sim/T_r = {self.dt / tr:.2f} > 1); lower dt "
                "(allowed 0 < f <= 1) or pass force_dt=True"
            )

    def _new_pair_list(self):
        n = self.p.n
        h = self.model.history_size
        self._nl = dict(
            row=np.zeros(n + 1, dtype=np.int64),
            pj=np.zeros(0, dtype=np.int64),
            pi=np.zeros(0, dtype=np.int64),
            rev_row=np.zeros(n + 1, dtype=np.int64),
            rev=np.zeros(0, dtype=np.int64),
            hist=np.zeros((0, h)),
            active=np.zeros(0, dtype=np.uint8),
        )
        self._forget_forces()
        self._x_ref = self.p.x.copy()
        self._need_rebuild = True

    #: the per-pair force arrays of the step (:func:`dem.kernels.step.advance`), kept with
    #: the pair list while freezing is on
    PAIR_FORCES = ("pf", "pti", "ptj", "pm")

    def _forget_forces(self):
        """No per-pair forces known: the next chunk computes every pair (the arrays are
        kept only with freezing, where the forces of frozen pairs are not recomputed)."""
        for k, c in zip(self.PAIR_FORCES, (3, 3, 3, 2)):
            self._nl[k] = np.zeros((0, c))

    # ----------------------------------------------------------------- running
    @property
    def particles(self) -> Particles:
        return self.p

    def run(
        self,
        steps: int,
        chunk: int = 1000,
        callback: Callable[[Simulation], bool | None] | None = None,
    ) -> int:
        """Advance ``steps`` time steps, in chunks; between chunks particles that left the
        domain are deleted, guards are checked and ``callback(sim)`` is called (return True
        from it to stop early). Returns the number of steps done."""
        done = 0
        while done < steps:
            n = min(chunk, steps - done)
            done += self._advance(n)
            self._remove_outside()
            self._check_energy()
            if callback is not None and callback(self):
                break
        return done

    #: below this many particles the step runs on one thread (results are bitwise the same
    #: for any thread count, so this changes only the speed); ``Simulation(parallel_threshold=)``
    #: sets it per simulation
    parallel_threshold = 1000

    @contextlib.contextmanager
    def _threads(self):
        """Run a kernel on one thread for small systems, on all threads otherwise."""
        threads = numba.get_num_threads()
        use = 1 if self.p.n < self.parallel_threshold else threads
        if use != threads:
            numba.set_num_threads(use)
        try:
            yield use
        finally:
            if use != threads:
                numba.set_num_threads(threads)

    def _advance(self, n):
        if self.p.n == 0:
            self.steps += n
            self.time += n * self.dt
            return n
        nl = self._nl
        p = self.p
        speed0 = self._top_speed()  # before the chunk: an instability inflates it after
        step = call_specialised if self.specialise else advance
        with self._threads() as use:
            self.threads_used = use
            out = step(
                n,
                p.x,
                p.v,
                p.w,
                p.r,
                p.m,
                p.inertia,
                p.mat,
                self.params,
                self.wall_table,
                self._whist,
                self._wactive,
                nl["row"],
                nl["pj"],
                nl["pi"],
                nl["rev_row"],
                nl["rev"],
                nl["hist"],
                nl["active"],
                nl["pf"],
                nl["pti"],
                nl["ptj"],
                nl["pm"],
                self._x_ref,
                self._frozen,
                self._calm,
                self._fstate,
                self._fprm,
                self.steps,
                self.gravity,
                self.dt,
                self.reach,
                self.trigger**2,
                self.lo,
                self.cell,
                self.dims,
                self.max_overlap,
                4 * use,
                use,
                ids.encode(*self.model.ids, self.wall_mask, freeze=self.freeze is not None),
                self._need_rebuild,
            )
        done, status, value, rebuilds, need, integrated, visits = out[:7]
        keys = ("row", "pj", "pi", "rev_row", "rev", "hist", "active") + self.PAIR_FORCES
        for key, arr in zip(keys, out[7:]):
            nl[key] = arr
        if self.freeze is None:
            self._forget_forces()
        self.integrated += int(integrated)
        self.pair_visits += int(visits)
        if self.freeze is not None:
            self.freeze_energy += float(self._fstate[:, F_EREMOVED].sum())
            self._fstate[:, F_EREMOVED] = 0.0
        self._need_rebuild = need
        self.rebuilds += rebuilds
        self.steps += done
        self.time += done * self.dt
        if status == ids.NONFINITE:
            raise InstabilityError(
                f"non-finite positions or velocities at step {self.steps}: the time step "
                f"dt = {self.dt:.3e} s is too large for the contact stiffness; lower dt or E "
                "(youngs_modulus)",
                "nonfinite",
                self.steps,
                "dt",
            )
        if status == ids.OVERLAP:
            # fewer than ~10 steps per Hertz contact at the fastest relative speed means the
            # time step, not the stiffness, is at fault
            steps_per_contact = self._steps_per_contact()
            speed, peak = self._impact_overlap(min(speed0, self._top_speed()))
            if peak > self.max_overlap:
                # the stiffness, not the step: even an exact integration would overlap this much
                knob, advice = (
                    "youngs_modulus",
                    (
                        f"a Hertz impact at the top speed {speed:.3g} m/s overlaps {peak:.2g} "
                        "of the radius at this stiffness, whatever dt: raise E "
                        "(youngs_modulus) or lower the impact speeds"
                    ),
                )
            elif steps_per_contact < 10.0:
                knob, advice = (
                    "dt",
                    (
                        f"the fastest contacts last only {steps_per_contact:.2g} steps: lower "
                        f"dt (dt = {self.dt:.3e} s)"
                    ),
                )
                if peak > 0.8 * self.max_overlap:
                    # near the limit even when exactly integrated: a smaller step may not do
                    advice += (
                        f"; but a Hertz impact at the top speed {speed:.3g} m/s already "
                        f"overlaps {peak:.2g} of the radius at this stiffness, so raising E "
                        "(youngs_modulus) or lowering the impact speeds may be what helps"
                    )
            else:
                knob, advice = (
                    "youngs_modulus",
                    (
                        "contacts are too soft for the impact speeds: raise E (youngs_modulus) "
                        "or lower the impact speeds"
                    ),
                )
            raise InstabilityError(
                f"overlap {value:.3g} of the smaller radius at step {self.steps} exceeds "
                f"max_overlap = {self.max_overlap}; {advice} (or raise max_overlap)",
                "overlap",
                self.steps,
                knob,
            )
        return done

    def _top_speed(self):
        return float(np.sqrt((self.p.v**2).sum(axis=1)).max()) if self.p.n else 0.0

    def _impact_overlap(self, speed):
        """``speed`` and the peak overlap / radius of an undamped Hertz impact at ``speed``
        [m/s] of two of the smallest particles (size-independent for Hertz): an overlap
        beyond ``max_overlap`` that no time step would avoid. The guard passes the lower
        of the top speeds before and after the chunk, so that the speeds an unstable
        integration made up are not read as impact speeds."""
        if not np.isfinite(speed) or speed <= 0.0:
            return speed, 0.0
        k = int(np.argmin(self.p.r))
        estar = float(np.nanmin(self.params[..., ids.P_ESTAR]))
        r = float(self.p.r[k])
        return speed, hertz_peak_overlap(r / 2, self.p.m[k] / 2, estar, speed) / r

    def _steps_per_contact(self):
        """Time steps per Hertz impact of the smallest particles at twice the top speed."""
        vmax = 2.0 * float(np.sqrt((self.p.v**2).sum(axis=1)).max())
        if not vmax > 0.0 or not np.isfinite(vmax):
            return 0.0 if not np.isfinite(vmax) else np.inf
        k = int(np.argmin(self.p.r))
        estar = float(np.nanmin(self.params[..., ids.P_ESTAR]))
        tc = hertz_contact_time(self.p.r[k] / 2, self.p.m[k] / 2, estar, vmax)
        return tc / self.dt

    def _remove_outside(self):
        inside = np.all((self.p.x >= self.lo) & (self.p.x <= self.hi), axis=1)
        if not inside.all():
            self.remove(~inside)

    def remove(self, mask: np.ndarray) -> None:
        """Delete the particles where ``mask`` is True, keeping every other contact's
        history (and, with freezing, the per-pair forces; a frozen partner of a deleted
        particle wakes)."""
        mask = np.asarray(mask, dtype=bool)
        keep = ~mask
        new_index = np.where(keep, np.cumsum(keep) - 1, -1).astype(np.int64)
        nl = self._nl
        if self.freeze is not None and mask.any():
            # a frozen partner of a deleted particle loses a force without being touched:
            # it wakes (and starts again from rest)
            pi = np.repeat(np.arange(len(mask)), np.diff(nl["row"]))
            cut = mask[pi] | mask[nl["pj"]]
            partners = np.zeros(len(mask), dtype=bool)
            partners[pi[cut]] = True
            partners[nl["pj"][cut]] = True
            wake = partners & keep & (self._frozen[:, 0] != ACTIVE)
            self._frozen[wake, 0] = ACTIVE
            self._calm[wake] = 0
            self._fstate[wake, F_IMPULSE : F_IMPULSE + 3] = 0.0
        if nl["pf"].shape[0] == nl["pj"].shape[0] and nl["pj"].shape[0]:
            for k in self.PAIR_FORCES:
                if nl[k].shape[0] == nl["pj"].shape[0]:
                    nl[k] = remap_values(nl["row"], nl["pj"], nl[k], new_index)
        else:
            self._forget_forces()
        row, pj, hist, act = remap_pairs(nl["row"], nl["pj"], nl["hist"], nl["active"], new_index)
        self.removed += int(mask.sum())
        self.p = self.p.take(keep)
        self._whist = np.ascontiguousarray(self._whist[keep])
        self._wactive = np.ascontiguousarray(self._wactive[keep])
        self._frozen = np.ascontiguousarray(self._frozen[keep])
        self._calm = np.ascontiguousarray(self._calm[keep])
        self._fstate = np.ascontiguousarray(self._fstate[keep])
        nl.update(row=row, pj=pj, hist=hist, active=act)
        self._x_ref = self._x_ref[keep].copy()
        self._need_rebuild = True  # pi and the reverse index are rebuilt with the list

    def add(self, particles: Particles) -> None:
        """Append particles (e.g. fed through an orifice). Existing contacts keep their
        history. The new particles are validated as in the constructor: finite values,
        material ids in range, inside the domain, not coincident with or overlapping any
        particle by more than ``max_overlap``."""
        if not isinstance(particles, Particles):
            raise DemInputError("add: particles must be dem.Particles (see Particles.spheres)")
        particles.check(self.materials)
        old_n = self.p.n
        self._check_inside(particles.x, old_n)
        self._check_overlaps(
            np.concatenate([self.p.x, particles.x]), np.concatenate([self.p.r, particles.r]), old_n
        )
        particles.ids = particles.ids + (int(self.p.ids.max()) + 1 if old_n else 0)
        self.p = self.p.concat(particles)
        nw, h = len(self.walls), self.model.history_size
        self._whist = np.concatenate([self._whist, np.zeros((particles.n, nw, h))])
        self._wactive = np.concatenate([self._wactive, np.zeros((particles.n, nw), dtype=np.uint8)])
        self._frozen, self._calm, self._fstate = (
            np.concatenate([a, b])
            for a, b in zip(
                (self._frozen, self._calm, self._fstate), self._freeze_arrays(particles.n)
            )
        )
        nl = self._nl
        nl["row"] = np.concatenate([nl["row"], np.full(particles.n, nl["row"][-1])])
        self._x_ref = np.concatenate([self._x_ref, particles.x])
        old_model = self.model
        self._configure()
        if self.model != old_model:
            raise DemInputError(
                "added particles change the contact model in use; create "
                "the simulation with all materials present"
            )
        self._need_rebuild = True
        self._energy_min = None

    # ----------------------------------------------------------------- diagnostics
    def contacts(self) -> int:
        """Number of active particle-particle contacts (pairs)."""
        return int(self._nl["active"].sum())

    def wall_contacts(self) -> int:
        """Number of active particle-wall contacts."""
        return int(self._wactive.sum())

    def energy(self) -> dict[str, float]:
        """Energies [J]: kinetic (translational, rotational), gravitational (relative to z=0
        along gravity), Hertz elastic (normal springs only), and their sum.

        Velocities are synchronised to the positions' time level (v_n = v_{n-1/2} + dt/2
        F(x_n)/m) with the conservative Hertz forces only, which is exact for an undamped,
        frictionless, cohesionless system and a close estimate otherwise. Frozen particles
        are at rest (no synchronisation). ``frozen_out`` is the kinetic energy freezing has
        set to zero since the start (not part of ``total``).
        """
        p = self.p
        with self._threads():
            pot, f = potential_and_forces(
                p.x,
                p.r,
                self.params,
                p.mat,
                self.wall_table,
                self.reach,
                self.lo,
                self.cell,
                self.dims,
            )
        f = f + p.m[:, None] * self.gravity
        f[self.frozen()] = 0.0
        vs = p.v + 0.5 * self.dt * f / p.m[:, None]
        kin = 0.5 * float(np.sum(p.m * np.sum(vs**2, axis=1)))
        rot = 0.5 * float(np.sum(p.inertia * np.sum(p.w**2, axis=1)))
        grav = -float(np.sum(p.m * (p.x @ self.gravity)))
        return dict(
            kinetic=kin,
            rotational=rot,
            gravitational=grav,
            elastic=float(pot),
            total=kin + rot + grav + float(pot),
            frozen_out=self.freeze_energy,
        )

    #: steps between two evaluations of the energy guard
    energy_check_interval = 500

    def _check_energy(self):
        if (
            self.energy_guard is None
            or not self.model.energy_guarded
            or self.p.n == 0
            or self.steps - self._energy_checked < self.energy_check_interval
        ):
            return
        self._energy_checked = self.steps
        e = self.energy()
        span = (
            float(np.sum(self.p.m))
            * float(np.linalg.norm(self.gravity))
            * float(np.max(self.hi - self.lo))
        )
        scale = e["kinetic"] + e["rotational"] + e["elastic"] + span
        if self._energy_min is None or e["total"] < self._energy_min[0]:
            self._energy_min = (e["total"], scale)
            return
        emin, scale0 = self._energy_min
        if e["total"] - emin > self.energy_guard * max(scale0, scale):
            raise InstabilityError(
                f"total energy grew by {e['total'] - emin:.3e} J (> {self.energy_guard} of the "
                f"energy scale {max(scale0, scale):.3e} J) at step {self.steps} in a system "
                "without energy sources: the integration is unstable; lower dt (dt = "
                f"{self.dt:.3e} s) or E (youngs_modulus)",
                "energy",
                self.steps,
                "dt",
            )

    # ----------------------------------------------------------------- checkpoints
    def save(self, path: str | os.PathLike, extra: dict | None = None) -> None:
        """Write the complete state to one ``.npz`` file, atomically (a crash leaves the old
        file intact). :meth:`load` restores it exactly; ``extra`` (JSON-able) comes back as
        the loaded simulation's :attr:`extra`, e.g. the state of a scene's phases."""
        config = dict(
            format=CHECKPOINT_FORMAT,
            materials=self.materials.to_dict(),
            walls=[wall_to_dict(w) for w in self.walls],
            model=self.requested_model.to_dict(),
            dt=self.dt,
            lo=self.lo.tolist(),
            hi=self.hi.tolist(),
            gravity=self.gravity.tolist(),
            skin=self._skin,
            max_overlap=self.max_overlap,
            energy_guard=self.energy_guard,
            force_dt=self.force_dt,
            time=self.time,
            steps=self.steps,
            removed=self.removed,
            rebuilds=self.rebuilds,
            integrated=self.integrated,
            pair_visits=self.pair_visits,
            freeze=None if self.freeze is None else self.freeze.to_dict(),
            freeze_energy=self.freeze_energy,
            need_rebuild=bool(self._need_rebuild),
            extra=extra,
        )
        arrays = {f"p_{f}": getattr(self.p, f) for f in FIELDS}
        arrays.update({f"nl_{k}": v for k, v in self._nl.items()})
        arrays.update(
            whist=self._whist,
            wactive=self._wactive,
            x_ref=self._x_ref,
            frozen=self._frozen,
            calm=self._calm,
            fstate=self._fstate,
            config=np.array(json.dumps(config)),
        )
        path = os.fspath(path)
        d = os.path.dirname(os.path.abspath(path))
        fd, tmp = tempfile.mkstemp(dir=d, suffix=".tmp.npz")
        os.close(fd)
        try:
            np.savez(tmp, **arrays)
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Simulation:
        """Restore a simulation written by :meth:`save`."""
        try:
            z = np.load(path, allow_pickle=False)
            config = json.loads(str(z["config"]))
        except (OSError, KeyError, ValueError) as exc:
            raise DemInputError(f"{path}: not a dem checkpoint ({exc})") from None
        if config.get("format") != CHECKPOINT_FORMAT:
            raise DemInputError(f"{path}: unknown checkpoint format {config.get('format')!r}")
        p = Particles(*(z[f"p_{f}"] for f in FIELDS))
        sim = cls(
            p,
            MaterialSet.from_dict(config["materials"]),
            config["dt"],
            (config["lo"], config["hi"]),
            [wall_from_dict(w) for w in config["walls"]],
            ContactModel(**config["model"]),
            config["gravity"],
            config["skin"],
            config["max_overlap"],
            config["energy_guard"],
            config["force_dt"],
            check_start=False,
            freeze=Freezing(**config["freeze"]) if config.get("freeze") else None,
        )
        sim._nl = {k: z[f"nl_{k}"] for k in ("row", "pj", "pi", "rev_row", "rev", "hist", "active")}
        sim._nl["hist"] = sim._history_of(z["nl_hist"], path)
        sim._forget_forces()
        if "nl_pf" in z:  # files written before the forces were kept hold none
            sim._nl.update({k: z[f"nl_{k}"] for k in sim.PAIR_FORCES})
        sim._whist = sim._history_of(z["whist"], path)
        sim._wactive = z["wactive"]
        sim._x_ref = z["x_ref"]
        sim._need_rebuild = config["need_rebuild"]
        for k in ("time", "steps", "removed", "rebuilds"):
            setattr(sim, k, config[k])
        sim.integrated = config.get("integrated", 0)
        sim.pair_visits = config.get("pair_visits", 0)
        sim.freeze_energy = config.get("freeze_energy", 0.0)
        if "frozen" in z:  # files written before freezing existed hold none
            sim._frozen, sim._calm, sim._fstate = z["frozen"], z["calm"], z["fstate"]
        sim.extra = config.get("extra")
        return sim

    def _history_of(self, hist, path):
        """A checkpoint's history array (last axis: columns) in this model's layout. A file
        written before the JKR warm start had a column lacks it: the column is inserted,
        empty (the next step solves the contact radius from the safe start)."""
        need = self.model.history_size
        have = hist.shape[-1]
        normal = self.model.row("normal").history
        if have == need:
            return hist
        if normal and have == need - normal:
            at = self.model.history_offsets()["normal"]
            return np.insert(hist, [at] * normal, 0.0, axis=-1)
        raise DemInputError(
            f"{path}: the checkpoint's contacts have {have} history columns, "
            f"the contact model {self.model} needs {need}"
        )
