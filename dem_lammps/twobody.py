"""Two-body verification: the same two-body set-up in the engine and in LAMMPS.

A :class:`TwoBody` describes one set-up (two equal spheres, or one sphere on the floor plane
z = 0), the material, the coefficients and the engine's sub-models. :class:`Ours` runs it in
:class:`dem.Simulation`, :class:`Lammps` in LAMMPS (serial, through the ``lammps`` Python
module, no MPI launcher), with one interface (``advance``, ``x``, ``v``, ``w``,
``set_gravity``); :func:`run` records a :class:`History` of body 1 in either. The
measurements built on them: :func:`compare` (peak force, contact time, final velocity and
spin), :func:`sticking_speed`, :func:`pull_off_force`, :func:`deceleration`.
:func:`lammps_model` maps the engine's sub-models onto ``pair_style granular`` /
``fix wall/gran granular`` and refuses those without a LAMMPS counterpart (CDT and the
relative rolling model, restitution damping with JKR); our ``jkr`` and ``jkr-fmin`` both map
to LAMMPS's ``jkr``, whose break point is ``jkr-fmin``'s. :data:`CASES` and :func:`case` are
the set-ups of ``tests/test_lammps_twobody.py``; :func:`comparison_rows` runs them all for the
table of ``docs/lammps.md`` (``python -m dem_lammps twobody``).

Both engines see the same set-up: positions, radii, masses, E, nu, time step, gravity. The
contact force on body 1 is estimated identically in both, as ``m (v_{k+1} - v_k) / dt - m g``
over each step (the engine's leapfrog gives the force of that step, LAMMPS's velocity Verlet
the mean of the forces at its two ends: the same to O(dt^2)).

Units: SI throughout (m, s, kg, N, rad/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

#: AlSi10Mg of the shipped tables at E scale 1e-3 (as the bed): E [Pa], nu, rho [kg/m^3],
#: and the median radius [m]
E, NU, RHO, RADIUS = 7.5e7, 0.33, 2670.0, 17e-6


@dataclass(frozen=True)
class TwoBody:
    """One two-body set-up (SI units).

    Parameters
    ----------
    kind : ``"pair"``: two equal spheres on the x axis, body 1 at x < 0 moving with ``v``,
        body 2 mirrored (velocity ``(-vx, -vy, -vz)``, spin ``-w``), so the relative velocity
        is 2 v; ``"wall"``: one sphere above (or on) the plane z = 0, same material.
    v, w : velocity [m/s] and spin [rad/s] of body 1.
    gap : initial surface gap [m] (negative: initial overlap).
    radius, youngs, poisson, density : [m], [Pa], [-], [kg/m^3].
    mu_s, mu_r, c_res, w_jkr, eta_n0, rolling_damping : the :class:`dem.Interaction`
        coefficients (w_jkr the surface energy gamma [J/m^2], eta_n0 [1/(m s)]).
    normal, damping, tangential, rolling, friction_load, twisting : the engine's sub-models.
    gravity : [m/s^2]; dt [s]; steps; every : sampling interval [steps].
    k_roll, gamma_roll : LAMMPS ``rolling sds`` stiffness [N/m] and damping [kg/s]; None:
        mapped from EPSD by :func:`lammps_model`.
    """

    kind: str = "pair"
    v: tuple = (0.1, 0.0, 0.0)
    w: tuple = (0.0, 0.0, 0.0)
    gap: float = 1e-10
    radius: float = RADIUS
    youngs: float = E
    poisson: float = NU
    density: float = RHO
    mu_s: float = 0.0
    mu_r: float = 0.0
    c_res: float = 1.0
    w_jkr: float = 0.0
    eta_n0: float = 0.0
    rolling_damping: float = 0.3
    normal: str = "hertz"
    damping: str = "none"
    tangential: str = "none"
    rolling: str = "none"
    friction_load: str = "thornton"
    twisting: str = "none"
    gravity: tuple = (0.0, 0.0, 0.0)
    dt: float = 1e-9
    steps: int = 3000
    every: int = 1
    k_roll: float | None = None
    gamma_roll: float | None = None

    @property
    def mass(self) -> float:
        """Mass of one sphere [kg]."""
        return self.density * 4.0 / 3.0 * math.pi * self.radius**3

    @property
    def estar(self) -> float:
        """E* = E / (2 (1 - nu^2)) [Pa] (equal materials; the wall is of the same one)."""
        return self.youngs / (2.0 * (1.0 - self.poisson**2))

    @property
    def rstar(self) -> float:
        """Effective radius [m]: R/2 for a pair, R against the wall."""
        return 0.5 * self.radius if self.kind == "pair" else self.radius

    @property
    def mstar(self) -> float:
        """Effective mass [kg]: m/2 for a pair, m against the wall."""
        return 0.5 * self.mass if self.kind == "pair" else self.mass

    def positions(self) -> np.ndarray:
        """Initial centres [m], one row per body."""
        r = self.radius
        if self.kind == "pair":
            return np.array([[-r - 0.5 * self.gap, 0.0, 0.0], [r + 0.5 * self.gap, 0.0, 0.0]])
        return np.array([[0.0, 0.0, r + self.gap]])

    def velocities(self) -> tuple[np.ndarray, np.ndarray]:
        """Initial velocities [m/s] and spins [rad/s], one row per body."""
        v, w = np.array(self.v, float), np.array(self.w, float)
        if self.kind == "pair":
            return np.array([v, -v]), np.array([w, -w])
        return v[None, :], w[None, :]


@dataclass
class History:
    """Samples of body 1 every ``every`` steps: time [s], position [m], velocity [m/s], spin
    [rad/s], and the contact force [N] estimated over the step before each sample."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    w: np.ndarray
    force: np.ndarray
    engine: str
    info: dict = field(default_factory=dict)


def _box(tb: TwoBody) -> tuple[np.ndarray, np.ndarray]:
    span = 40.0 * tb.radius + 2.0 * np.abs(tb.v).max() * tb.dt * tb.steps
    lo = np.array([-span, -span, -span if tb.kind == "pair" else -tb.radius])
    return lo, np.array([span, span, span])


# ------------------------------------------------------------------------------- our engine
class Ours:
    """``tb`` in :class:`dem.Simulation` (the generic step, so that every model shares one
    compiled step): :meth:`advance`, the state of body ``k`` (:meth:`x`, :meth:`v`,
    :meth:`w`) and :meth:`set_gravity`."""

    engine = "pidim"

    def __init__(self, tb: TwoBody):
        import dem  # noqa: PLC0415

        mat = dem.Material("m", tb.youngs, tb.poisson, tb.density)
        inter = dem.Interaction(
            mu_s=tb.mu_s,
            mu_r=tb.mu_r,
            c_res=tb.c_res,
            w_jkr=tb.w_jkr,
            eta_n0=tb.eta_n0,
            rolling_damping=tb.rolling_damping,
            **_our_sds(tb),
        )
        ms = dem.MaterialSet([mat], {("m", "m"): inter})
        v, w = tb.velocities()
        x = tb.positions()
        p = dem.Particles.spheres(x, [tb.radius] * len(x), 0, ms, v=v, w=w)
        walls = [dem.Plane((0, 0, 0), (0, 0, 1), "m")] if tb.kind == "wall" else []
        model = dem.ContactModel(
            normal=tb.normal,
            damping=tb.damping,
            tangential=tb.tangential,
            rolling=tb.rolling,
            friction_load=tb.friction_load,
            twisting=tb.twisting,
        )
        self.sim = dem.Simulation(
            p,
            ms,
            tb.dt,
            _box(tb),
            walls,
            model=model,
            gravity=tb.gravity,
            specialise=False,
            # the set-ups choose their own steps (T_c/1000 and finer) and overlaps; JKR's
            # adhesion is outside the energy guard
            energy_guard=None,
            force_dt=True,
            max_overlap=0.5,
        )
        self.info = {"model": self.sim.model.to_dict()}

    def advance(self, n: int) -> None:
        """``n`` steps."""
        if n > 0:
            self.sim.run(n, chunk=n)

    def x(self, k: int = 0) -> np.ndarray:
        return self.sim.p.x[k].copy()

    def v(self, k: int = 0) -> np.ndarray:
        return self.sim.p.v[k].copy()

    def w(self, k: int = 0) -> np.ndarray:
        return self.sim.p.w[k].copy()

    def set_gravity(self, g) -> None:
        """Gravity [m/s^2] from now on."""
        self.sim.gravity[:] = g

    def close(self) -> None:
        pass


# ------------------------------------------------------------------------------- LAMMPS
def lammps_model(tb: TwoBody) -> str:
    """The ``pair_style granular`` model string of ``tb``'s sub-models.

    - normal ``hertz`` -> ``hertz/material E d nu``; ``jkr`` and ``jkr-fmin`` -> ``jkr E d nu
      gamma`` (LAMMPS breaks at the force minimum: ``jkr-fmin``'s break point);
    - damping ``tsuji`` -> ``coeff_restitution`` (d = c_res; the EDEM/Tsuji form);
      ``viscoelastic`` -> ``viscoelastic`` (d = eta_n0); ``none`` -> ``viscoelastic`` with 0;
    - tangential ``mindlin`` -> ``mindlin NULL x mu_s``, the damping multiplier
      x = sqrt(2 (1 - nu) / (2 - nu)) with ``tsuji`` (the ratio sqrt(S_t / S_n) of EDEM's
      tangential damping) and 1 with ``viscoelastic``; ``none`` -> ``linear_nohistory 0 0``;
    - rolling ``sds`` -> ``sds`` with the same k_roll, gamma_roll (below); ``epsd`` ->
      ``sds k_roll gamma_roll mu_r``: k_roll = 2.25 (2 E* a0) mu_r^2 and
      gamma_roll = 2 eta_r sqrt(I_r k_roll), I_r the contact-point inertia of our EPSD
      (1.4 m R^2 on a wall, the harmonic mean 0.7 m R^2 for a pair), at the contact radius a0
      of the sphere resting under gravity (or of the JKR zero load) unless ``tb.k_roll`` /
      ``tb.gamma_roll`` are given; ``none`` -> nothing;
    - twisting ``marshall`` -> ``twisting marshall`` (its stuck-twist spring differs);
      ``marshall-lammps`` -> ``twisting marshall`` exactly; ``none`` -> nothing.

    Raises :class:`dem_lammps.errors.LammpsInputError` for a sub-model LAMMPS has no
    counterpart of (``cdt``, ``relative`` rolling; the ``net``/``overlap`` friction loads
    with JKR).
    """
    from .errors import LammpsInputError  # noqa: PLC0415

    if tb.normal in ("jkr", "jkr-fmin") and tb.w_jkr > 0 and tb.friction_load != "thornton":
        raise LammpsInputError(
            f"friction_load={tb.friction_load!r}: LAMMPS's JKR loads its limits with "
            "|F_ne + 2 F_c| only (friction_load='thornton')"
        )
    damp = {"tsuji": tb.c_res, "viscoelastic": tb.eta_n0, "none": 0.0}.get(tb.damping)
    if damp is None:
        raise LammpsInputError(f"damping={tb.damping!r} has no LAMMPS counterpart here")
    if tb.normal == "hertz" or tb.w_jkr == 0.0:
        normal = f"hertz/material {tb.youngs:.12g} {damp:.12g} {tb.poisson:.12g}"
    elif tb.normal in ("jkr", "jkr-fmin"):
        if tb.damping == "tsuji":
            raise LammpsInputError(
                "LAMMPS refuses restitution-based damping with jkr: use damping='viscoelastic'"
            )
        normal = f"jkr {tb.youngs:.12g} {damp:.12g} {tb.poisson:.12g} {tb.w_jkr:.12g}"
    else:
        raise LammpsInputError(f"normal={tb.normal!r} has no LAMMPS counterpart here")
    dname = {"tsuji": "coeff_restitution"}.get(tb.damping, "viscoelastic")
    if tb.tangential == "mindlin":
        xt = math.sqrt(2 * (1 - tb.poisson) / (2 - tb.poisson)) if tb.damping == "tsuji" else 1.0
        tang = f"mindlin NULL {xt:.12g} {tb.mu_s:.12g}"
    elif tb.tangential == "none":
        tang = "linear_nohistory 0 0"
    else:
        raise LammpsInputError(f"tangential={tb.tangential!r} has no LAMMPS counterpart here")
    s = f"{normal} damping {dname} tangential {tang}"
    if tb.rolling in ("epsd", "sds"):
        k_roll, gamma_roll = sds_coefficients(tb)
        s += f" rolling sds {k_roll:.12g} {gamma_roll:.12g} {tb.mu_r:.12g}"
    elif tb.rolling != "none":
        raise LammpsInputError(
            f"rolling={tb.rolling!r} has no LAMMPS counterpart: LAMMPS has 'sds', compare it "
            "with rolling='epsd'"
        )
    if tb.twisting in ("marshall", "marshall-lammps"):
        s += " twisting marshall"
    elif tb.twisting != "none":
        raise LammpsInputError(f"twisting={tb.twisting!r} has no LAMMPS counterpart here")
    return s


def resting_contact_radius(tb: TwoBody) -> float:
    """Contact radius a0 [m] of the resting contact: Hertz under the weight m g against the
    wall, or the JKR zero-load radius (9 pi gamma r*^2 / E*)^(1/3) for adhesion without
    weight; the Hertz radius at an overlap of 1e-3 r* when neither applies."""
    g = float(np.linalg.norm(tb.gravity))
    if tb.w_jkr > 0 and tb.normal != "hertz":
        return (9 * math.pi * tb.w_jkr * tb.rstar**2 / tb.estar) ** (1 / 3)
    if g > 0 and tb.kind == "wall":
        return (3 * tb.mass * g * tb.rstar / (4 * tb.estar)) ** (1 / 3)
    return math.sqrt(1e-3) * tb.rstar


def _our_sds(tb: TwoBody) -> dict:
    """The ``k_roll``, ``gamma_roll`` of our ``sds`` rolling: LAMMPS's (:func:`sds_coefficients`);
    none for another rolling model."""
    if tb.rolling != "sds":
        return {}
    k_roll, gamma_roll = sds_coefficients(tb)
    return dict(k_roll=k_roll, gamma_roll=gamma_roll)


def sds_coefficients(tb: TwoBody) -> tuple[float, float]:
    """``(k_roll [N/m], gamma_roll [kg/s])`` of LAMMPS ``rolling sds`` equal to our EPSD at the
    resting contact (:func:`resting_contact_radius`): LAMMPS's torque is R* x F_r with
    F_r = -k_roll xi - gamma_roll v_roll and xi = R* theta, so the torque stiffness is
    k_roll R*^2 = 2.25 (2 E* a0) mu_r^2 R*^2 and the damping gamma_roll R*^2 =
    2 eta_r sqrt(I_r k_r)."""
    if tb.k_roll is not None and tb.gamma_roll is not None:
        return tb.k_roll, tb.gamma_roll
    from dem.materials import sds_like_epsd  # noqa: PLC0415

    i_body = 0.4 * tb.mass * tb.radius**2 + tb.mass * tb.radius**2
    i_r = i_body if tb.kind == "wall" else 0.5 * i_body
    a0 = resting_contact_radius(tb)
    return sds_like_epsd(tb.mu_r, tb.rolling_damping, tb.estar, a0, tb.rstar, i_r)


def lammps_commands(tb: TwoBody) -> list[str]:
    """The LAMMPS commands that set ``tb`` up (serial, SI units, sorting off so that body 1
    is local atom 0)."""
    lo, hi = _box(tb)
    x = tb.positions()
    v, w = tb.velocities()
    model = lammps_model(tb)
    cmds = [
        "units si",
        "atom_style sphere",
        "atom_modify map array sort 0 0",
        "dimension 3",
        "boundary f f f",
        "newton off",
        "comm_modify vel yes",
        f"region box block {lo[0]:.12g} {hi[0]:.12g} {lo[1]:.12g} {hi[1]:.12g} "
        f"{lo[2]:.12g} {hi[2]:.12g}",
        "create_box 1 box",
    ]
    for k in range(len(x)):
        cmds.append(f"create_atoms 1 single {x[k, 0]:.15g} {x[k, 1]:.15g} {x[k, 2]:.15g}")
    cmds += [
        f"set type 1 diameter {2 * tb.radius:.15g}",
        f"set type 1 density {tb.density:.15g}",
    ]
    for k in range(len(x)):
        cmds.append(
            f"set atom {k + 1} vx {v[k, 0]:.15g} vy {v[k, 1]:.15g} vz {v[k, 2]:.15g} "
            f"omega {w[k, 0]:.15g} {w[k, 1]:.15g} {w[k, 2]:.15g}"
        )
    # the default skin is 1 mm in SI units: one radius is plenty for two bodies
    cmds += [
        f"neighbor {tb.radius:.12g} bin",
        "neigh_modify delay 0 every 1 check yes",
        "pair_style granular",
        f"pair_coeff * * {model}",
        f"timestep {tb.dt:.15g}",
        "fix integ all nve/sphere",
    ]
    if tb.kind == "wall":
        cmds.append(f"fix floor all wall/gran granular {model} zplane 0.0 NULL")
    g = np.array(tb.gravity, float)
    gm = float(np.linalg.norm(g))
    if gm > 0:
        u = g / gm
        cmds.append(f"fix grav all gravity {gm:.15g} vector {u[0]:.15g} {u[1]:.15g} {u[2]:.15g}")
    return cmds


class Lammps:
    """``tb`` in a serial LAMMPS instance through the ``lammps`` Python module (no log, no
    screen, no MPI launcher), with the interface of :class:`Ours`."""

    engine = "lammps"

    def __init__(self, tb: TwoBody):
        from .mpi import load_lammps, version_string  # noqa: PLC0415

        self.lmp = load_lammps().lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        for c in lammps_commands(tb):
            self.lmp.command(c)
        self.lmp.command("run 0 post no")
        self._has_gravity = bool(np.linalg.norm(tb.gravity) > 0)
        self.info = {"model": lammps_model(tb), "version": version_string(self.lmp)}

    def advance(self, n: int) -> None:
        """``n`` steps (``pre no``: the set-up of ``run 0`` stays valid)."""
        if n > 0:
            self.lmp.command(f"run {int(n)} pre no post no")

    def _atom(self, name, k):
        return np.array(self.lmp.numpy.extract_atom(name)[k])

    def x(self, k: int = 0) -> np.ndarray:
        return self._atom("x", k)

    def v(self, k: int = 0) -> np.ndarray:
        return self._atom("v", k)

    def w(self, k: int = 0) -> np.ndarray:
        return self._atom("omega", k)

    def set_gravity(self, g) -> None:
        """Gravity [m/s^2] from now on (the fix re-issued; then one ``run 0``)."""
        g = np.asarray(g, float)
        gm = float(np.linalg.norm(g))
        if self._has_gravity:
            self.lmp.command("unfix grav")
        self._has_gravity = gm > 0
        if gm > 0:
            u = g / gm
            self.lmp.command(
                f"fix grav all gravity {gm:.15g} vector {u[0]:.15g} {u[1]:.15g} {u[2]:.15g}"
            )
        self.lmp.command("run 0 post no")

    def close(self) -> None:
        self.lmp.close()


ENGINES = {"pidim": Ours, "lammps": Lammps}


def _empty(n):
    return (np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)))


def _store(out, k, t, x, v, w, v_before, tb, g):
    ts, xs, vs, ws, fs = out
    ts[k] = t
    xs[k] = x
    vs[k] = v
    ws[k] = w
    fs[k] = tb.mass * ((v - v_before) / tb.dt - g)


def run(tb: TwoBody, engine: str) -> History:
    """Run ``tb`` in ``engine`` (``"pidim"`` or ``"lammps"``) for ``tb.steps`` steps and
    record body 1 every ``tb.every`` steps."""
    runner = ENGINES[engine](tb)
    try:
        n = tb.steps // tb.every
        out = _empty(n)
        g = np.array(tb.gravity, float)
        for k in range(n):
            runner.advance(tb.every - 1)
            v0 = runner.v()
            runner.advance(1)
            t = tb.dt * tb.every * (k + 1)
            _store(out, k, t, runner.x(), runner.v(), runner.w(), v0, tb, g)
        return History(*out, engine=engine, info=runner.info)
    finally:
        runner.close()


def run_ours(tb: TwoBody) -> History:
    """:func:`run` in the engine."""
    return run(tb, "pidim")


def run_lammps(tb: TwoBody) -> History:
    """:func:`run` in LAMMPS."""
    return run(tb, "lammps")


# ------------------------------------------------------------------------------- comparison
def compare(h: History, tb: TwoBody, axis: int | None = None) -> dict:
    """Figures of merit of one history: ``peak_force`` [N] (largest abs(F) along ``axis``, the
    normal, default x for a pair and z on the wall), ``contact_time`` [s] (sampled steps with
    a contact force above 1e-9 of the peak, times the step: ``every`` must be 1),
    ``v_end`` and ``w_end`` (the last velocity [m/s] and spin [rad/s])."""
    ax = (0 if tb.kind == "pair" else 2) if axis is None else axis
    fn = h.force[:, ax]
    peak = float(np.abs(fn).max())
    on = np.linalg.norm(h.force, axis=1) > 1e-9 * max(peak, 1e-300)
    return {
        "peak_force": peak,
        "contact_time": float(on.sum() * tb.dt * tb.every),
        "v_end": h.v[-1].copy(),
        "w_end": h.w[-1].copy(),
    }


def hertz_time_step(tb: TwoBody, v_rel: float, per_contact: int = 1000) -> float:
    """``T_c / per_contact`` [s], T_c the Hertz contact time at the relative normal speed
    ``v_rel`` [m/s] (:func:`dem.hertz_contact_time`)."""
    import dem  # noqa: PLC0415

    return dem.hertz_contact_time(tb.rstar, tb.mstar, tb.estar, v_rel) / per_contact


def with_dt(tb: TwoBody, v_rel: float, per_contact: int = 1000, span: float = 1.5) -> TwoBody:
    """``tb`` with dt = T_c / ``per_contact`` and ``span`` T_c of steps."""
    dt = hertz_time_step(tb, v_rel, per_contact)
    return replace(tb, dt=dt, steps=int(span * per_contact))


# ------------------------------------------------------------------------------- measurements
def separated(runner, tb: TwoBody, margin: float) -> bool:
    """Whether body 1 is clear of its partner by more than ``margin`` [m]."""
    if tb.kind == "pair":
        return float(np.linalg.norm(runner.x(1) - runner.x(0))) - 2 * tb.radius > margin
    return float(runner.x(0)[2]) - tb.radius > margin


def jkr_break_gap(tb: TwoBody) -> float:
    """3 a_c^2 / r* [m], the widest gap at which either JKR break point still holds."""
    ac = (math.pi * tb.w_jkr * tb.rstar**2 / (4 * tb.estar)) ** (1 / 3)
    return 3 * ac * ac / tb.rstar


def rebound_speed(tb: TwoBody, engine: str, chunk: int = 2000, max_steps: int = 2_000_000):
    """The relative normal speed [m/s] after an impact of ``tb`` in ``engine`` (run until the
    bodies are apart by 2 (3 a_c^2 / r*) plus 1e-3 R; 0 if they are still in contact after
    ``max_steps``): along x for a pair (body 2 minus body 1), v_z for the wall."""
    runner = ENGINES[engine](tb)
    try:
        margin = 2 * jkr_break_gap(tb) + 1e-3 * tb.radius if tb.w_jkr > 0 else 1e-3 * tb.radius
        done = 0
        while done < max_steps:
            runner.advance(chunk)
            done += chunk
            if separated(runner, tb, margin):
                if tb.kind == "pair":
                    return float(runner.v(1)[0] - runner.v(0)[0])
                return float(runner.v(0)[2])
        return 0.0
    finally:
        runner.close()


def sticking_speed(tb: TwoBody, engine: str) -> float:
    """The undamped sticking speed [m/s] seen in ``engine``: sqrt(v_in^2 - v_out^2) of one
    impact of ``tb`` (relative normal speeds; exact for an undamped contact that loses energy
    only at its break)."""
    v_in = 2 * abs(tb.v[0]) if tb.kind == "pair" else abs(tb.v[2])
    v_out = rebound_speed(tb, engine)
    return math.sqrt(max(v_in**2 - v_out**2, 0.0))


def pull_off_force(
    tb: TwoBody,
    engine: str,
    settle: int = 20_000,
    start: float = 0.97,
    factor: float = 1.001,
    hold: int = 3000,
    stop: float = 1.1,
) -> float:
    """Load-controlled pull-off force [N] of the sphere of a wall ``tb`` in ``engine``:
    settle ``settle`` steps without load, then pull with an upward body force m g that starts
    at ``start`` F_c (F_c = 3 pi gamma R) and grows by ``factor`` every ``hold`` steps until
    the sphere is clear of the wall (by 2 (3 a_c^2/r*)); returns m g at that point, NaN if it
    still holds at ``stop`` F_c. The same protocol in both engines."""
    if tb.kind != "wall":
        from .errors import LammpsInputError  # noqa: PLC0415

        raise LammpsInputError("pull_off_force needs a wall set-up (kind='wall')")
    fc = 3 * math.pi * tb.w_jkr * tb.rstar
    runner = ENGINES[engine](tb)
    try:
        runner.advance(settle)
        f = start * fc
        margin = 2 * jkr_break_gap(tb)
        while f < stop * fc:
            runner.set_gravity((0.0, 0.0, f / tb.mass))
            runner.advance(hold)
            if separated(runner, tb, margin):
                return f
            f *= factor
        return float("nan")
    finally:
        runner.close()


def deceleration(h: History, tb: TwoBody, after: float = 0.5) -> float:
    """Mean deceleration [m/s^2] of v_x over the last ``1 - after`` of the history (least
    squares)."""
    k = int(after * len(h.t))
    return -float(np.polyfit(h.t[k:], h.v[k:, 0], 1)[0])


# ------------------------------------------------------------------------------- the cases
def mapped_eta_n0(tb: TwoBody, c_res: float) -> float:
    """eta_n0 [1/(m s)] of ``damping viscoelastic`` that equals the Tsuji dashpot of
    restitution ``c_res`` at the reference contact of :func:`dem_lammps.coefficients.
    lammps_contact_coeffs` (two spheres of radius ``tb.radius`` at the JKR zero-load radius)."""
    from .coefficients import lammps_contact_coeffs  # noqa: PLC0415

    params = dict(
        E=tb.youngs, nu=tb.poisson, density=tb.density, w_jkr=tb.w_jkr, c_res=c_res
    ) | dict(mu_s=tb.mu_s, mu_r=tb.mu_r)
    return lammps_contact_coeffs(params, [tb.radius, tb.radius])["eta_n0"]


#: AlSi10Mg's restitution, sliding friction (Table 5) and the bed's surface energy [J/m^2]
C_RES, MU_S, GAMMA = 0.54, 0.2, 1e-3


def case(name: str) -> TwoBody:
    """The two-body set-ups of the comparison (AlSi10Mg at E 7.5e7 Pa, R 17 um):

    - ``normal-elastic``: a pair at 0.2 m/s relative, Hertz, undamped;
    - ``normal``: the same with Tsuji damping (c_res 0.54) against ``coeff_restitution``;
    - ``normal-viscoelastic``: the same with viscoelastic damping (eta_n0 mapped from 0.54);
    - ``oblique``: a pair at 0.2 m/s normal and 0.2 m/s tangential relative, Mindlin
      (mu_s 0.2), undamped: stick then slip; ``oblique-damped``: the same with Tsuji damping
      (c_res 0.54; LAMMPS's Coulomb limit is then mu abs(F_ne + F_damp), ours mu abs(F_ne));
    - ``adhesive``: a pair at 0.1 m/s relative, JKR (gamma 1e-3 J/m^2) with viscoelastic
      damping, breaking at the force minimum (``jkr-fmin``, LAMMPS's break point);
      ``adhesive-delta_c``: the same with our default break (``jkr``);
    - ``sticking``, ``sticking-delta_c``: undamped JKR pair at 1.5 times LAMMPS's sticking
      speed (the rebound gives the sticking speed, :func:`sticking_speed`);
    - ``pull-off``: a sphere on the wall, JKR + viscoelastic, for :func:`pull_off_force`;
    - ``rolling``: a sphere rolling without slip at 1 cm/s on the floor under gravity,
      Hertz + Tsuji + Mindlin + EPSD (mu_r 0.1) against ``rolling sds``; ``rolling-cdt``: our
      CDT instead (no LAMMPS counterpart);
    - ``rolling-impact``: a pair at 0.2 m/s relative, Hertz, undamped, spinning oppositely
      about z at 500 rad/s each (a pure relative rolling of 1000 rad/s, no sliding), EPSD
      (mu_r 0.1) against ``rolling sds`` matched at the reference contact: the contact
      grows past it, so EPSD's spring is stiffer there; ``rolling-impact-sds``: our ``sds``,
      LAMMPS's rolling exactly;
    - ``twisting``: a sphere at rest on the floor spinning at 100 rad/s about the normal,
      the rolling case's model with Marshall twisting on both sides, for
      :func:`twist_deceleration` (the slider's (2/3) mu_s a m g over I);
      ``twisting-stuck``: the same undamped, started at a fifth of the slider's torque, so
      that the twist stays on its spring: ours swings back to -w0 after half the period
      2 pi sqrt(I / k_tw); ``twisting-stuck-lammps-spring``: the same with our
      ``marshall-lammps`` (LAMMPS's spring 4 G* a^2), whose history should be LAMMPS's.
    """
    base = TwoBody()
    elastic = with_dt(replace(base, v=(0.1, 0.0, 0.0)), 0.2)
    if name == "normal-elastic":
        return elastic
    if name == "normal":
        return replace(elastic, damping="tsuji", c_res=C_RES)
    if name == "normal-viscoelastic":
        return replace(elastic, damping="viscoelastic", eta_n0=mapped_eta_n0(base, C_RES))
    if name in ("oblique", "oblique-damped"):
        tb = with_dt(replace(base, v=(0.1, 0.1, 0.0)), 0.2)
        tb = replace(tb, tangential="mindlin", mu_s=MU_S)
        return replace(tb, damping="tsuji", c_res=C_RES) if name == "oblique-damped" else tb
    if name in ("adhesive", "adhesive-delta_c"):
        tb = replace(base, v=(0.05, 0.0, 0.0), w_jkr=GAMMA, damping="viscoelastic")
        tb = replace(tb, eta_n0=mapped_eta_n0(tb, C_RES))
        tb = with_dt(tb, 0.1, span=4.0)
        return replace(tb, normal="jkr-fmin" if name == "adhesive" else "jkr")
    if name in ("sticking", "sticking-delta_c"):
        tb = replace(base, w_jkr=GAMMA, normal="jkr-fmin" if name == "sticking" else "jkr")
        v_rel = 1.5 * jkr_sticking_speed(tb, "force_minimum")
        return replace(with_dt(tb, v_rel, per_contact=2000), v=(0.5 * v_rel, 0.0, 0.0))
    if name == "pull-off":
        tb = replace(base, kind="wall", v=(0, 0, 0), gap=-1e-9, w_jkr=GAMMA, normal="jkr-fmin")
        tb = replace(tb, damping="viscoelastic", eta_n0=4 * mapped_eta_n0(tb, 0.1))
        return replace(tb, dt=rayleigh_time(tb) * 0.2)
    if name in ("rolling", "rolling-cdt"):
        u0 = 0.01
        tb = replace(base, kind="wall", v=(u0, 0.0, 0.0), w=(0.0, u0 / RADIUS, 0.0))
        tb = replace(tb, gravity=(0.0, 0.0, -9.81), damping="tsuji", c_res=C_RES)
        tb = replace(tb, tangential="mindlin", mu_s=MU_S, mu_r=0.1)
        tb = replace(tb, rolling="epsd" if name == "rolling" else "cdt")
        g = 9.81
        rest = (3 * tb.mass * g / (4 * tb.estar * math.sqrt(tb.radius))) ** (2 / 3)
        dt = 0.1 * rayleigh_time(tb)
        return replace(tb, gap=-rest, dt=dt, steps=int(round(3e-3 / dt, -2)), every=100)
    if name in ("rolling-impact", "rolling-impact-sds"):
        tb = with_dt(replace(base, v=(0.1, 0.0, 0.0), w=(0.0, 0.0, ROLL_SPIN)), 0.2)
        return replace(tb, mu_r=0.1, rolling="epsd" if name == "rolling-impact" else "sds")
    if name in ("twisting", "twisting-stuck", "twisting-stuck-lammps-spring"):
        tb = replace(base, kind="wall", v=(0.0, 0.0, 0.0), w=(0.0, 0.0, TWIST_SPIN))
        tb = replace(tb, gravity=(0.0, 0.0, -9.81), damping="tsuji", c_res=C_RES)
        tb = replace(tb, tangential="mindlin", mu_s=MU_S, mu_r=0.1, rolling="epsd")
        tb = replace(tb, twisting="marshall")
        rest = resting_contact_radius(tb) ** 2 / tb.rstar
        dt = 0.1 * rayleigh_time(tb)
        tb = replace(tb, gap=-rest, dt=dt, steps=int(round(0.02 / dt, -3)), every=1000)
        if name == "twisting":
            return tb
        # undamped, started at a fifth of the slider's torque: the twist stays stuck
        tb = replace(tb, damping="none", c_res=1.0)
        inertia, k_tw = 0.4 * tb.mass * tb.radius**2, twist_stiffness(tb)
        w0 = 0.2 * twist_limit(tb) / math.sqrt(k_tw * inertia)
        period = 2 * math.pi * math.sqrt(inertia / k_tw)
        every = max(1, int(period / dt / 200))
        steps = every * int(1.5 * period / dt / every)
        tb = replace(tb, w=(0.0, 0.0, w0), steps=steps, every=every)
        if name == "twisting-stuck-lammps-spring":  # ours with LAMMPS's spring 4 G* a^2
            tb = replace(tb, twisting="marshall-lammps")
        return tb
    raise KeyError(f"unknown two-body case {name!r}; known: {CASES}")


CASES = (
    "normal-elastic",
    "normal",
    "normal-viscoelastic",
    "oblique",
    "oblique-damped",
    "adhesive",
    "adhesive-delta_c",
    "sticking",
    "sticking-delta_c",
    "pull-off",
    "rolling",
    "rolling-cdt",
    "rolling-impact",
    "rolling-impact-sds",
    "twisting",
    "twisting-stuck",
    "twisting-stuck-lammps-spring",
)

#: the rolling-impact cases' spin of each body about z [rad/s] (opposite: pure rolling)
ROLL_SPIN = 500.0

#: the twisting case's spin about the normal [rad/s]
TWIST_SPIN = 100.0


def twist_stiffness(tb: TwoBody) -> float:
    """Marshall's torsion spring S_t a0^2 / 2 = 4 G* a0^3 [N m/rad] at the resting contact."""
    g_star = tb.youngs / (2 * (1 + tb.poisson)) / (2 * (2 - tb.poisson))
    return 4 * g_star * resting_contact_radius(tb) ** 3


def twist_limit(tb: TwoBody) -> float:
    """The twist slider (2/3) mu_s a0 m g [N m] of the sphere resting on the floor."""
    return (
        2 / 3 * tb.mu_s * resting_contact_radius(tb) * tb.mass * float(np.linalg.norm(tb.gravity))
    )


def twist_deceleration(h: History, tb: TwoBody) -> float:
    """The spin's mean deceleration [rad/s^2] about the normal over the first half of its
    stop (the slider's torque, constant while it slides)."""
    w = h.w[:, 2]
    half = int(np.argmax(w < 0.5 * w[0])) or len(w) - 1
    return float((w[0] - w[half]) / (h.t[half] - h.t[0]))


def rayleigh_time(tb: TwoBody) -> float:
    """Rayleigh time [s] of the sphere, pi R sqrt(rho / G) / (0.163 nu + 0.8766) (eq. 22)."""
    g = tb.youngs / (2 * (1 + tb.poisson))
    return math.pi * tb.radius * math.sqrt(tb.density / g) / (0.163 * tb.poisson + 0.8766)


def jkr_sticking_speed(tb: TwoBody, break_at: str) -> float:
    """Undamped JKR sticking speed [m/s] (relative normal speed) of ``tb`` from the energy
    balance, in closed form: W = (E* a_c^5 / r*^2) [g(x_b) - g(16^(1/3))] with
    g(x) = 8 x^5/15 - 16 x^(7/2)/3 + 8 x^2 (x = a / a_c; x_b = 1 at delta_c, 9^(1/3) at the
    force minimum) and v_s = sqrt(2 W / m*)."""
    ac = (math.pi * tb.w_jkr * tb.rstar**2 / (4 * tb.estar)) ** (1 / 3)

    def g(x):
        return 8 * x**5 / 15 - 16 * x**3.5 / 3 + 8 * x**2

    xb = {"delta_c": 1.0, "force_minimum": 9 ** (1 / 3)}[break_at]
    work = tb.estar * ac**5 / tb.rstar**2 * (g(xb) - g(16 ** (1 / 3)))
    return math.sqrt(2 * work / tb.mstar)


def comparison_rows() -> list[dict]:
    """Every case of :data:`CASES` in both engines (``rolling-cdt``: ours against LAMMPS's
    sds, the ``rolling`` run): rows ``{case, quantity, unit, ours, lammps, rel_diff,
    theory}`` (``theory`` where a closed form exists, else None), the table of
    ``docs/lammps.md`` (``python -m dem_lammps twobody``)."""
    rows = []

    def add(name, quantity, unit, ours, lammps, theory=None):
        if lammps is None:  # a figure of ours alone (a difference of histories)
            rel = None
        else:
            rel = (ours - lammps) / abs(lammps) if lammps else float("nan")
        rows.append(
            dict(
                case=name,
                quantity=quantity,
                unit=unit,
                ours=ours,
                lammps=lammps,
                rel_diff=rel,
                theory=theory,
            )
        )

    lammps_rolling = None
    for name in CASES:
        tb = case(name)
        if name.startswith("sticking"):
            brk = "force_minimum" if tb.normal == "jkr-fmin" else "delta_c"
            add(
                name,
                "sticking speed",
                "m/s",
                sticking_speed(tb, "pidim"),
                sticking_speed(tb, "lammps"),
                jkr_sticking_speed(tb, brk),
            )
            continue
        if name == "pull-off":
            fc = 3 * math.pi * tb.w_jkr * tb.rstar
            ours_f, lmp_f = pull_off_force(tb, "pidim"), pull_off_force(tb, "lammps")
            add(name, "pull-off force", "N", ours_f, lmp_f, fc)
            continue
        ours = run(tb, "pidim")
        lmp = lammps_rolling if name == "rolling-cdt" else run(tb, "lammps")
        if name == "twisting":
            theory = twist_limit(tb) / (0.4 * tb.mass * tb.radius**2)
            a, b = twist_deceleration(ours, tb), twist_deceleration(lmp, tb)
            add(name, "spin deceleration", "rad/s^2", a, b, theory)
            continue
        if name.startswith("twisting-stuck"):
            a, b = ours.w[:, 2].min() / tb.w[2], lmp.w[:, 2].min() / tb.w[2]
            theory = -1.0 if name == "twisting-stuck" else None
            add(name, "least spin over 1.5 periods / w0", "-", float(a), float(b), theory)
            if name != "twisting-stuck":
                diff = float(np.abs(ours.w[:, 2] - lmp.w[:, 2]).max() / tb.w[2])
                add(name, "max |w_ours - w_lammps| / w0 over the history", "-", diff, None)
            continue
        if name.startswith("rolling-impact"):
            w0 = tb.w[2]
            a, b = float(ours.w[-1, 2] / w0), float(lmp.w[-1, 2] / w0)
            add(name, "spin after / w0", "-", a, b)
            diff = float(np.abs(ours.w[:, 2] - lmp.w[:, 2]).max() / w0)
            add(name, "max |w_ours - w_lammps| / w0 over the history", "-", diff, None)
            continue
        if name == "rolling":
            lammps_rolling = lmp
        if name.startswith("rolling"):
            decel = 5 / 7 * tb.mu_r * float(np.linalg.norm(tb.gravity))
            add(name, "deceleration", "m/s^2", deceleration(ours, tb), deceleration(lmp, tb), decel)
            add(name, "v_x at the end", "m/s", float(ours.v[-1, 0]), float(lmp.v[-1, 0]))
            continue
        a, b = compare(ours, tb), compare(lmp, tb)
        add(name, "peak normal force", "N", a["peak_force"], b["peak_force"])
        add(name, "contact time", "s", a["contact_time"], b["contact_time"])
        e_a, e_b = -a["v_end"][0] / tb.v[0], -b["v_end"][0] / tb.v[0]
        add(name, "rebound ratio", "-", e_a, e_b, tb.c_res if name == "normal" else None)
        speed = float(np.linalg.norm(tb.v))
        rows.append(
            dict(
                case=name,
                quantity="max |v_ours - v_lammps| / |v_0| over the history",
                unit="-",
                ours=float(np.abs(ours.v - lmp.v).max() / speed),
                lammps=None,
                rel_diff=None,
                theory=None,
            )
        )
        if name.startswith("oblique"):
            add(name, "tangential v_y after", "m/s", float(a["v_end"][1]), float(b["v_end"][1]))
            add(name, "spin w_z after", "rad/s", float(a["w_end"][2]), float(b["w_end"][2]))
    return rows
