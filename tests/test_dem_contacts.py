"""Analytic checks of the contact sub-models (in the manner of Chung & Ooi 2011).

Tolerances: time steps are 1/1000-1/2000 of the contact duration, so the discretisation
error of durations and peak overlaps is ~1e-3; the analytic targets are exact for the
models as specified (docs/physics.md, "Contact model"), so 1 % bounds are tight but safe.
"""

import math

import numpy as np
import pytest

import dem
from dem.kernels.normal import jkr_contact_radius, jkr_critical_overlap
from tests.dem_cases import BOX, R, e_star, mass, material, materials, record, sphere_on_floor

V0 = 0.5  # [m/s] impact speed


def _elastic_pair(v0=V0):
    ms = materials()
    mstar, rstar = mass() / 2, R / 2
    tc = dem.hertz_contact_time(rstar, mstar, e_star(), 2 * v0)
    gap = 1e-9
    p = dem.Particles.spheres(
        [[-R - gap, 0, 0], [R + gap, 0, 0]], [R, R], 0, ms, v=[[v0, 0, 0], [-v0, 0, 0]]
    )
    sim = dem.Simulation(p, ms, tc / 1000, BOX, gravity=(0, 0, 0))
    return sim, tc, dem.hertz_peak_overlap(rstar, mstar, e_star(), 2 * v0)


def test_elastic_pair_duration_peak_overlap_momentum():
    sim, tc, dmax = _elastic_pair()
    assert sim.model.damping == "none" and sim.model.tangential == "none"
    rec = record(
        sim,
        1400,
        lambda s: (
            s.contacts(),
            2 * R - np.linalg.norm(s.p.x[1] - s.p.x[0]),
            *(s.p.m[:, None] * s.p.v).sum(axis=0),
        ),
    )
    duration = rec[:, 0].sum() * sim.dt
    assert duration == pytest.approx(tc, rel=0.01)
    assert rec[:, 1].max() == pytest.approx(dmax, rel=0.01)
    # momentum is conserved to round-off through the whole impact
    assert np.abs(rec[:, 2:]).max() < 1e-12 * mass() * V0
    # and the rebound is elastic
    assert sim.p.v[0, 0] == pytest.approx(-V0, rel=1e-4)


def test_elastic_wall_impact_duration_peak_overlap():
    ms = materials()
    tc = dem.hertz_contact_time(R, mass(), e_star(), V0)
    sim = sphere_on_floor(ms, z=R + 1e-9, v=(0, 0, -V0), dt=tc / 1000, gravity=(0, 0, 0))
    rec = record(sim, 1400, lambda s: (s.wall_contacts(), R - s.p.x[0, 2]))
    assert rec[:, 0].sum() * sim.dt == pytest.approx(tc, rel=0.01)
    assert rec[:, 1].max() == pytest.approx(
        dem.hertz_peak_overlap(R, mass(), e_star(), V0), rel=0.01
    )
    assert sim.p.v[0, 2] == pytest.approx(V0, rel=1e-4)


def restitution(c_res, dt_per_contact=2000, v0=V0):
    """Measured rebound ratio of a normal sphere-wall impact with input ``c_res``."""
    ms = materials(c_res=c_res)
    tc = dem.hertz_contact_time(R, mass(), e_star(), v0)
    sim = sphere_on_floor(ms, z=R + 1e-9, v=(0, 0, -v0), dt=tc / dt_per_contact, gravity=(0, 0, 0))
    sim.run(3 * dt_per_contact, chunk=3 * dt_per_contact)
    return sim.p.v[0, 2] / v0


@pytest.mark.parametrize("c_res", [0.05, 0.2, 0.54, 0.84, 0.99])
def test_restitution_matches_input(c_res):
    # Tsuji damping with the tangent stiffness S_n reproduces c_res for Hertz contacts; the
    # measured error at dt = T_c/2000 is below 2e-4 over [0.05, 0.99] (docs: dem_engine)
    assert restitution(c_res) == pytest.approx(c_res, abs=5e-4)


def test_restitution_independent_of_speed():
    assert restitution(0.5, v0=0.05) == pytest.approx(restitution(0.5, v0=2.0), abs=5e-4)


@pytest.mark.parametrize("c, tol", [(1.0, 1e-3), (0.7, 3e-3)])
def test_oblique_impact_sliding_regime_matches_impulse_solution(c, tol):
    """Rebound against the rigid-body impulse solution dv_t = mu (1+e) v_n,
    dw = 5/2 mu (1+e) v_n / r. Two documented departures bound the tolerance: the torque arm
    is r - delta/2 (peak overlap 0.08 % of r at v_n = 0.01 m/s), and Coulomb's cap uses the
    elastic normal force, without the damping force (0.15 % less friction at c_res = 0.7)."""
    mu = 0.3
    ms = materials(mu_s=mu, c_res=c)
    vn, vt = 0.01, 0.1  # vt > 7/2 mu (1+e) vn: sliding through the whole contact
    tc = dem.hertz_contact_time(R, mass(), e_star(), vn)
    sim = sphere_on_floor(ms, z=R + 1e-10, v=(vt, 0, -vn), dt=tc / 2000, gravity=(0, 0, 0))
    sim.run(5000, chunk=5000)
    e = sim.p.v[0, 2] / vn
    assert e == pytest.approx(c, abs=1e-3)
    jn = (1 + e) * vn  # normal impulse per unit mass
    assert vt - sim.p.v[0, 0] == pytest.approx(mu * jn, rel=tol)
    # friction along -x at the contact point below the centre spins the sphere about +y
    assert sim.p.w[0, 1] == pytest.approx(2.5 * mu * jn / R, rel=tol)


def test_sliding_sphere_ends_rolling_at_five_sevenths():
    ms = materials(mu_s=0.3, c_res=0.5)
    u0 = 0.05
    sim = sphere_on_floor(ms, v=(u0, 0, 0))
    # slip ends after u0 * 2/7 / (mu g) ~ 4.9 ms; run 8 ms
    sim.run(int(8e-3 / sim.dt), chunk=20000)
    assert sim.p.v[0, 0] == pytest.approx(5 / 7 * u0, rel=0.01)
    assert sim.p.w[0, 1] * R == pytest.approx(5 / 7 * u0, rel=0.01)  # rolling: v = w r


def _sds_on_floor(mu_r):
    """sds coefficients equal to EPSD's for a sphere resting on the floor (Hertz contact
    radius under its weight, contact-point inertia 1.4 m R^2)."""
    a = (3 * mass() * 9.81 * R / (4 * e_star())) ** (1 / 3)
    k, g = dem.materials.sds_like_epsd(mu_r, 0.3, e_star(), a, R, 1.4 * mass() * R**2)
    return dict(k_roll=k, gamma_roll=g)


@pytest.mark.parametrize("rolling", ["cdt", "relative", "epsd", "sds"])
def test_rolling_resistance_decelerates_at_five_sevenths_mu_r_g(rolling):
    """A sphere rolling without slip on a floor under a rolling torque of magnitude
    mu_r m g R decelerates at (5/7) mu_r g: CDT (arm R_i = r - delta/2), the relative model
    (arm r* = r against a wall) and EPSD and sds once their springs have reached the slider
    (mu_r r* L); the arms differ from r by < 1e-3 here."""
    mu_r, g, u0 = 0.02, 9.81, 0.02
    extra = _sds_on_floor(mu_r) if rolling == "sds" else {}
    ms = materials(mu_s=0.5, mu_r=mu_r, c_res=0.5, **extra)
    sim = sphere_on_floor(
        ms, v=(u0, 0, 0), w=(0, u0 / R, 0), model=dem.ContactModel(cohesion="none", rolling=rolling)
    )
    assert sim.model.rolling == rolling
    sim.run(int(2e-3 / sim.dt), chunk=20000)  # let the contact settle
    t0, v0 = sim.time, sim.p.v[0, 0]
    sim.run(int(20e-3 / sim.dt), chunk=20000)
    decel = (v0 - sim.p.v[0, 0]) / (sim.time - t0)
    assert decel == pytest.approx(5 / 7 * mu_r * g, rel=0.01)


def test_cdt_torque_never_reverses_spin():
    """A sphere spinning in place on a frictionless floor: only the CDT torque acts on its
    spin, which must fall to exactly zero and stay there (no chatter, no reversal)."""
    mu_r, w0 = 0.1, 50.0
    ms = materials(mu_r=mu_r, c_res=0.5)
    sim = sphere_on_floor(ms, w=(0, w0, 0))
    assert sim.model.tangential == "none" and sim.model.rolling == "cdt"
    t_stop = w0 * 0.4 * mass() * R**2 / (mu_r * mass() * 9.81 * R)
    spins = []
    for _ in range(100):
        sim.run(int(2 * t_stop / sim.dt) // 100 + 1)
        spins.append(sim.p.w[0, 1])
    assert min(spins) >= 0.0
    assert spins[-1] == 0.0 and spins[len(spins) // 4] > 0.0


@pytest.mark.parametrize("rolling", ["relative", "epsd"])
def test_other_rolling_models_stop_a_rolling_sphere(rolling):
    ms = materials(mu_s=0.5, mu_r=0.1, c_res=0.5)
    u0 = 0.005
    sim = sphere_on_floor(
        ms, v=(u0, 0, 0), w=(0, u0 / R, 0), model=dem.ContactModel(cohesion="none", rolling=rolling)
    )
    assert sim.model.rolling == rolling
    sim.run(int(0.02 / sim.dt), chunk=20000)
    assert abs(sim.p.v[0, 0]) < 0.02 * u0
    assert np.all(np.isfinite(sim.p.w))


def test_jkr_force_law_pull_off_is_three_pi_gamma_r():
    estar, rstar, gamma = 5e7, 10e-6, 1e-3
    dc = jkr_critical_overlap(rstar, estar, gamma)
    deltas = np.linspace(dc, 5 * abs(dc), 200001)
    a = np.array([jkr_contact_radius(d, rstar, estar, gamma) for d in deltas[::50]])
    f = 4 * estar * a**3 / (3 * rstar) - 4 * np.sqrt(np.pi * gamma * estar * a**3)
    # each a solves the overlap relation
    resid = a**2 / rstar - 2 * np.sqrt(np.pi * gamma * a / estar) - deltas[::50]
    assert np.abs(resid).max() < 1e-9 * abs(dc)
    assert -f.min() == pytest.approx(3 * np.pi * gamma * rstar, rel=1e-3)
    # the contact radius at breakage is a_c and the force there is -5/9 of the pull-off
    ac = (np.pi * gamma * rstar**2 / (4 * estar)) ** (1 / 3)
    assert a[0] == pytest.approx(ac, rel=1e-3)


def test_jkr_pull_off_under_load_control():
    """Pull a sphere off the floor by ramping a body force (gravity pointing up)."""
    gamma = 1e-3
    ms = materials(c_res=0.1, w_jkr=gamma)
    sim = sphere_on_floor(ms, z=R, gravity=(0, 0, 0), dt=dem.time_step(0.2, R, material()))
    sim.run(20000, chunk=20000)
    assert sim.wall_contacts() == 1
    f_pull = 3 * np.pi * gamma * R
    g_pull = f_pull / mass()
    g = 0.95 * g_pull
    while sim.wall_contacts() and g < 1.1 * g_pull:
        sim.gravity[:] = (0, 0, g)
        sim.run(4000, chunk=4000)
        g *= 1.0005
    assert sim.wall_contacts() == 0
    assert g * mass() == pytest.approx(f_pull, rel=0.01)


def test_jkr_hysteresis_forms_on_touch_breaks_at_delta_c():
    """Displacement control: a very heavy sphere driven slowly into and out of a wall."""
    gamma = 1e-3
    heavy = dem.Material("m", 1e8, 0.3, 2500.0 * 1e8)
    ms = dem.MaterialSet([heavy], {("m", "m"): dem.Interaction(w_jkr=gamma)})
    vz = 1e-4
    dt = dem.time_step(0.2, R, material())
    sim = sphere_on_floor(ms, z=R + 5e-9, v=(0, 0, -vz), dt=dt, gravity=(0, 0, 0))
    gap_in = record(sim, 400, lambda s: (s.wall_contacts(), s.p.x[0, 2] - R))
    first = np.argmax(gap_in[:, 0] > 0)
    # contact forms when the gap closes (no snap-in at a distance)
    assert gap_in[first, 1] <= 0 < gap_in[first - 1, 1] + vz * dt
    sim.p.v[0, 2] = vz
    out = record(sim, 2000, lambda s: (s.wall_contacts(), R - s.p.x[0, 2]))
    last = np.nonzero(out[:, 0])[0].max()
    es = dem.effective_modulus(heavy, heavy)
    dc = jkr_critical_overlap(R, es, gamma)
    # recorded overlaps are after the step's drift; the contact test saw them + vz dt
    seen = out[:, 1] + vz * dt
    assert seen[last] > dc >= seen[last + 1]  # attached above delta_c, broken below
    assert abs(seen[last] - dc) < 2 * vz * dt


def _jkr_sticking_speed(break_at, rstar, mstar, estar, gamma):
    """Undamped sticking speed [m/s] from the energy balance of JKR theory, independent of
    the engine: a contact forms at delta = 0 (a_0 = 16^(1/3) a_c) and is elastic along the
    stable branch, so an impact at v loses only the work W = -int F d(delta) from the break
    point up to delta = 0, and the rebound speed is sqrt(v^2 - 2 W / m*). The integral runs
    over the contact radius (delta(a) = a^2/r* - 2 sqrt(pi gamma a / E*), F(a) = 4 E* a^3 /
    (3 r*) - 4 sqrt(pi gamma E* a^3)) by scipy's quad; the break is at a_c (dd/da = 0,
    delta_c = -3 a_c^2/r*) or at the force minimum 9^(1/3) a_c (dF/da = 0, tension F_c)."""
    from scipy.integrate import quad

    ac = (np.pi * gamma * rstar**2 / (4 * estar)) ** (1 / 3)

    def integrand(a):
        force = 4 * estar * a**3 / (3 * rstar) - 4 * np.sqrt(np.pi * gamma * estar * a**3)
        ddelta = 2 * a / rstar - np.sqrt(np.pi * gamma / (estar * a))
        return -force * ddelta

    a_break = {"delta_c": 1.0, "force_minimum": 9 ** (1 / 3)}[break_at] * ac
    work, _ = quad(integrand, a_break, 16 ** (1 / 3) * ac, epsabs=0, epsrel=1e-12)
    return np.sqrt(2 * work / mstar)


@pytest.mark.parametrize(
    "normal, break_at", [("jkr", "delta_c"), ("jkr-fmin", "force_minimum")], ids=["jkr", "jkr-fmin"]
)
def test_jkr_sticking_speed_matches_the_energy_balance(normal, break_at):
    """Undamped normal sphere-wall impacts with each JKR break point: above the sticking
    speed v_s of the energy balance the sphere leaves at sqrt(v^2 - v_s^2), below it it stays
    (``docs/lammps.md``: the two break points give v_s in the ratio 0.70)."""
    gamma = 1e-3
    ms = materials(w_jkr=gamma)
    vs = _jkr_sticking_speed(break_at, R, mass(), e_star(), gamma)
    model = dem.ContactModel(normal=normal)
    dt = dem.time_step(0.01, R, material())  # v_s within 1e-3 here (9e-3 at 0.05 T_r)
    v_in = 1.5 * vs
    sim = sphere_on_floor(ms, z=R + 1e-10, v=(0, 0, -v_in), dt=dt, gravity=(0, 0, 0), model=model)
    assert sim.model.normal == normal and sim.model.damping == "none"
    sim.run(20_000, chunk=20_000)
    assert sim.wall_contacts() == 0 and sim.p.v[0, 2] > 0
    assert np.sqrt(v_in**2 - sim.p.v[0, 2] ** 2) == pytest.approx(vs, rel=5e-3)
    sim = sphere_on_floor(
        ms, z=R + 1e-10, v=(0, 0, -0.9 * vs), dt=dt, gravity=(0, 0, 0), model=model
    )
    sim.run(20_000, chunk=20_000)
    assert sim.wall_contacts() == 1


def test_jkr_contact_holds_a_sphere_against_gravity_upside_down():
    gamma = 1e-3
    ms = materials(c_res=0.3, w_jkr=gamma)
    g_hold = 0.5 * 3 * np.pi * gamma * R / mass()
    sim = sphere_on_floor(ms, z=R, gravity=(0, 0, g_hold))
    sim.run(50000, chunk=50000)
    assert sim.wall_contacts() == 1
    assert abs(sim.p.v[0, 2]) < 1e-6


def _zero_load_limit_load(friction_load, gamma, rstar, estar):
    """The load [N] of the sliding and rolling limits of a JKR contact at zero net force."""
    a0 = (9 * np.pi * gamma * rstar**2 / estar) ** (1 / 3)
    delta0 = a0**2 / rstar - 2 * np.sqrt(np.pi * gamma * a0 / estar)
    return {
        "net": 0.0,
        "thornton": 2 * 3 * np.pi * gamma * rstar,
        "overlap": 4 / 3 * estar * np.sqrt(rstar) * delta0**1.5,
    }[friction_load]


@pytest.mark.parametrize("friction_load", ["net", "thornton", "overlap"])
def test_adhesion_alone_loads_rolling_friction_as_each_model_states(friction_load):
    """A sphere held to the floor by adhesion alone (no gravity) rolls at u0; the CDT torque
    mu_r L R decelerates it at (5/7) mu_r L / m, where the load L at zero net force is 0 for
    the net JKR force (eq. 16), 2F_c = 6 pi gamma r* for Thornton's |F_n + 2F_c|, and the
    Hertz force of the zero-load overlap for ``overlap``."""
    gamma, mu_r, u0 = 1e-4, 0.05, 0.02
    ms = materials(mu_s=0.5, mu_r=mu_r, c_res=0.3, w_jkr=gamma)
    model = dem.ContactModel(normal="jkr", friction_load=friction_load)
    sim = sphere_on_floor(ms, v=(u0, 0, 0), w=(0, u0 / R, 0), gravity=(0, 0, 0), model=model)
    assert sim.model.friction_load == friction_load
    sim.run(int(1e-3 / sim.dt), chunk=20000)  # the adhesive contact settles
    assert sim.wall_contacts() == 1
    t0, v0 = sim.time, sim.p.v[0, 0]
    sim.run(int(4e-3 / sim.dt), chunk=20000)
    decel = (v0 - sim.p.v[0, 0]) / (sim.time - t0)
    load = _zero_load_limit_load(friction_load, gamma, R, e_star())
    scale = 5 / 7 * mu_r * 2 * 3 * np.pi * gamma * R / mass()  # the Thornton value
    assert decel == pytest.approx(5 / 7 * mu_r * load / mass(), abs=0.02 * scale)


def test_per_pair_coefficients_differ():
    """Two materials whose wall pairs have different restitution: each uses its own."""
    a, b = dem.Material("a", 1e8, 0.3, 2500.0), dem.Material("b", 1e8, 0.3, 2500.0)
    ms = dem.MaterialSet(
        [a, b],
        {
            ("a", "a"): dem.Interaction(c_res=0.3),
            ("a", "b"): dem.Interaction(c_res=0.8),
            ("b", "b"): dem.Interaction(c_res=0.5),
        },
    )
    tc = dem.hertz_contact_time(R, mass(), e_star(), V0)
    p = dem.Particles.spheres(
        [[0, 0, R + 1e-9], [5 * R, 0, R + 1e-9]], [R, R], [0, 1], ms, v=[[0, 0, -V0], [0, 0, -V0]]
    )
    sim = dem.Simulation(
        p, ms, tc / 2000, BOX, [dem.Plane((0, 0, 0), (0, 0, 1), "a")], gravity=(0, 0, 0)
    )
    sim.run(5000, chunk=5000)
    assert sim.p.v[:, 2] / V0 == pytest.approx([0.3, 0.8], abs=1e-3)


def test_undefined_pair_is_an_error():
    a, b = dem.Material("a", 1e8, 0.3, 2500.0), dem.Material("b", 1e8, 0.3, 2500.0)
    ms = dem.MaterialSet([a, b], {("a", "a"): dem.Interaction()})
    p = dem.Particles.spheres([[0, 0, 0]], [R], 0, ms)
    with pytest.raises(dem.DemInputError, match=r"no interaction defined .*\(a, b\)"):
        dem.Simulation(p, ms, 1e-8, BOX, [dem.Plane((0, 0, -R), (0, 0, 1), "b")])


def test_restitution_curve_at_scene_time_steps_is_bounded():
    """At the coarse steps of the scenes (f T_r) the error grows; bound stated in the docs."""
    errs = []
    for c in (0.1, 0.54, 0.9):
        ms = materials(c_res=c)
        sim = sphere_on_floor(
            ms, z=R + 1e-9, v=(0, 0, -V0), gravity=(0, 0, 0), dt=dem.time_step(0.4, R, material())
        )
        sim.run(int(3 * dem.hertz_contact_time(R, mass(), e_star(), V0) / sim.dt) + 10)
        errs.append(sim.p.v[0, 2] / V0 - c)
    assert max(abs(e) for e in errs) < 0.02
    assert not math.isnan(sum(errs))
