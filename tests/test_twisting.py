"""The twisting slot against its analytic cases: a sphere spinning about the normal of its
only contact (a floor under gravity, a Hertz contact of radius a = (3 m g R / 4 E*)^(1/3))."""

import math

import numpy as np
import pytest

import dem
from tests.dem_cases import R, e_star, mass, material, materials, sphere_on_floor

G = 9.81
MU_S = 0.3


def _contact_radius():
    return (3.0 * mass() * G * R / (4.0 * e_star())) ** (1.0 / 3.0)


def _spinning(twisting, w0, rolling="epsd", c_res=0.95):
    ms = materials(mu_s=MU_S, mu_r=0.05, c_res=c_res)
    model = dem.ContactModel(cohesion="none", rolling=rolling, twisting=twisting)
    sim = sphere_on_floor(ms, z=R - _contact_radius() ** 2 / R, model=model)  # at rest
    sim.run(int(2e-4 / sim.dt), chunk=20000)  # the contact settles (no spin yet)
    sim.p.w[0] = (0.0, 0.0, w0)
    return sim


def test_without_twisting_a_spin_about_the_normal_persists():
    """EPSD acts in the contact plane: a spin about the normal meets no torque at all (what
    keeps a heap under EPSD from settling, docs/lammps.md)."""
    sim = _spinning("none", 30.0)
    assert sim.model.twisting == "none"
    sim.run(int(5e-3 / sim.dt), chunk=20000)
    assert sim.p.w[0, 2] == pytest.approx(30.0, rel=1e-9)


def test_marshall_stops_a_spinning_sphere_at_its_friction_limit():
    """Sliding twist: the torque is the slider's (2/3) mu_s a m g, so the spin falls
    linearly; once it has stopped only the spring's stored twist swings on, at most
    M_crit / sqrt(k_tw I) (the elastic release of the torque at the limit)."""
    w0 = 16.0
    sim = _spinning("marshall", w0)
    assert sim.model.twisting == "marshall"
    m_crit = 2.0 / 3.0 * MU_S * _contact_radius() * mass() * G
    t_stop = w0 * 0.4 * mass() * R**2 / m_crit
    t0 = sim.time
    sim.run(int(0.5 * t_stop / sim.dt), chunk=20000)
    decel = (w0 - sim.p.w[0, 2]) / (sim.time - t0)
    assert decel == pytest.approx(m_crit / (0.4 * mass() * R**2), rel=0.01)
    sim.run(int(t_stop / sim.dt), chunk=20000)
    m = material()
    k_tw = 4.0 * dem.effective_shear_modulus(m, m) * _contact_radius() ** 3
    release = m_crit / math.sqrt(k_tw * 0.4 * mass() * R**2)
    assert release < 0.05 * w0
    assert abs(sim.p.w[0, 2]) <= 1.01 * release


def test_marshall_stuck_twist_oscillates_at_its_spring_frequency():
    """Below the limit the contact twists elastically: the spin oscillates with the period
    2 pi sqrt(I / k_tw), k_tw = 4 G* a^3 (c_res = 0.95: the damping ratio is about 0.02,
    which lengthens the period by 2e-4)."""
    m = material()
    g_star = dem.effective_shear_modulus(m, m)
    a = _contact_radius()
    k_tw = 4.0 * g_star * a**3
    inertia = 0.4 * mass() * R**2
    period = 2 * math.pi * math.sqrt(inertia / k_tw)
    m_crit = 2.0 / 3.0 * MU_S * a * mass() * G
    w0 = 0.2 * m_crit / math.sqrt(k_tw * inertia)  # the torque peaks at a fifth of the limit
    sim = _spinning("marshall", w0)
    n = max(1, int(period / sim.dt / 200))  # 200 samples a period, crossings interpolated
    crossings, t_last, last = [], sim.time, sim.p.w[0, 2]
    while len(crossings) < 5:
        sim.run(n, chunk=n)
        now = sim.p.w[0, 2]
        if (last > 0) != (now > 0):
            crossings.append(t_last + (sim.time - t_last) * last / (last - now))
        t_last, last = sim.time, now
    measured = (crossings[4] - crossings[0]) / 2
    assert measured == pytest.approx(period, rel=0.01)


def test_marshall_lammps_holds_a_stuck_twist_rigidly():
    """LAMMPS's spring (4 G* a^2, 1/a times Marshall's): a spin that Marshall's spring would
    carry elastically (a fifth of the slider's torque) meets the slider at once, falls at
    its deceleration (2/3) mu_s a m g / I and stops, never swinging back past 1 % of w0."""
    m = material()
    a = _contact_radius()
    inertia = 0.4 * mass() * R**2
    m_crit = 2.0 / 3.0 * MU_S * a * mass() * G
    w0 = 0.2 * m_crit / math.sqrt(4.0 * dem.effective_shear_modulus(m, m) * a**3 * inertia)
    sim = _spinning("marshall-lammps", w0)
    t_stop = w0 * inertia / m_crit
    t0 = sim.time
    sim.run(max(1, int(0.5 * t_stop / sim.dt)), chunk=20000)
    decel = (w0 - sim.p.w[0, 2]) / (sim.time - t0)
    assert decel == pytest.approx(m_crit / inertia, rel=0.02)
    least = w0
    for _ in range(40):  # five stopping times, sampled
        sim.run(max(1, int(t_stop / 8 / sim.dt)), chunk=20000)
        least = min(least, sim.p.w[0, 2])
    assert -0.01 * w0 < least and abs(sim.p.w[0, 2]) < 0.01 * w0


def test_twisting_is_left_out_of_the_records_when_none():
    """A later slot at its default leaves the record (and so the key) of every earlier
    configuration as it was; a chosen model is recorded and read back."""
    plain = dem.ContactModel()
    assert "twisting" not in plain.to_dict()
    chosen = dem.ContactModel(rolling="epsd", twisting="marshall")
    assert chosen.to_dict()["twisting"] == "marshall"
    assert dem.ContactModel(**chosen.to_dict()) == chosen
    # frictionless pairs have nothing to twist against: the model is not compiled in
    assert chosen.reduced_to([dem.Interaction(mu_s=0.0)]).twisting == "none"


def test_free_twists_names_the_particles_spinning_on_one_contact():
    """The diagnosis of an unfinished settle: of the fast particles, those on one contact
    turning only about its normal (the first), not one that is free (the third)."""
    from dem.scenes.conditions import free_twists

    x = [[0.0, 0, 0], [2 * R, 0, 0], [1e-3, 0, 0]]
    v = [[0, 0.02, 0], [0, 0, 0], [0.05, 0, 0]]
    w = [[300.0, 1.0, 0], [0, 0, 0], [0, 0, 50.0]]
    assert free_twists(x, [R] * 3, v, w, 0.01) == (2, 1, 300.0)


def _twister(twisting):
    """Two spheres stacked on one contact, the upper one moving at 0.02 m/s and spinning
    about the bond at 300 rad/s, and a stand-in scene that counts every particle (settle
    speed 0.01 m/s)."""
    from types import SimpleNamespace

    ms = materials(mu_s=MU_S, mu_r=0.05, c_res=0.95)
    p = dem.Particles.spheres(
        [[0, 0, R], [0, 0, 3 * R]], [R, R], 0, ms, v=[[0, 0, 0], [0.02, 0, 0]],
        w=[[0, 0, 0], [0, 0, 300.0]],
    )  # fmt: skip
    model = dem.ContactModel(cohesion="none", rolling="epsd", twisting=twisting)
    sim = dem.Simulation(p, ms, 1e-8, ((-1e-3,) * 3, (1e-3,) * 3), model=model)
    scene = SimpleNamespace(
        measured=lambda s: np.ones(s.p.n, bool), config=SimpleNamespace(settle_speed=0.01),
        name="cup",
    )  # fmt: skip
    return scene, sim


def _twist_hint(twisting):
    """:func:`dem.scenes.runner.twist_hint` of :func:`_twister`."""
    from dem.scenes.runner import twist_hint

    return twist_hint(*_twister(twisting))


def test_a_settle_held_up_by_the_same_free_twist_is_stopped():
    """The watch starts on the first sight of the twister, and after TWIST_STALL of
    simulated time in which every fast particle was a free twister, the fastest at no less
    than half its rate, the stall is named with its flag; a rate that has halved restarts
    the watch; a fast particle that is not twisting, or Marshall twisting, ends it."""
    from dem.scenes import conditions
    from dem.scenes.scene import Scene

    scene, sim = _twister("none")
    state = {}

    def settle_step():  # Scene.settle_step on the stand-in scene
        sel = scene.measured(sim)
        state["settled_speed"] = conditions.max_speed(sim.p.v[sel])
        Scene.watch_free_twists(scene, sim, state, sel)

    settle_step()
    assert state["twist_watch"]["ids"] == [int(sim.p.ids[1])] and "stalled" not in state
    sim.time += 0.5 * conditions.TWIST_STALL
    settle_step()
    assert "stalled" not in state
    sim.time += 0.5 * conditions.TWIST_STALL
    settle_step()
    assert "the settle cannot end (free twists); for 10 ms" in state["stalled"]
    assert "(1 in all)" in state["stalled"]
    assert "300 rad/s" in state["stalled"] and "--twisting marshall" in state["stalled"]
    state.pop("stalled")
    sim.p.w[1, 2] = 100.0  # the twist slows to a third: a new watch from now
    settle_step()
    assert state["twist_watch"]["since"] == sim.time and "stalled" not in state
    sim.p.v[0], sim.p.w[0] = (0.03, 0.0, 0.0), (500.0, 0.0, 0.0)  # a roll: not a twist alone
    settle_step()
    assert "twist_watch" not in state
    sim.p.v[:] = 0.0  # settled: nothing to watch
    settle_step()
    assert "twist_watch" not in state and "stalled" not in state
    scene, sim = _twister("marshall")
    settle_step()
    assert "twist_watch" not in state


def test_a_stalled_settle_stops_the_run_with_a_checkpoint(tmp_path, monkeypatch):
    """The runner stops a run whose settle is stalled with the stall's reason, leaving a
    checkpoint to inspect."""
    from dem.errors import DemInputError
    from dem.scenes import BulkDensity, BulkDensityConfig
    from dem.scenes.scene import Scene

    def stall(self, sim, state, sel):
        state["stalled"] = "cup: the settle cannot end (a test)"

    monkeypatch.setattr(Scene, "watch_free_twists", stall)
    cfg = BulkDensityConfig(
        mu_r=0.05, w_jkr=5e-4, seed=3, scale=0.2, coarse_graining=2.0, feed_rate=2e-3,
        max_time=0.3, chunk=1000, settle_speed=0.05,
    )  # fmt: skip
    with pytest.raises(DemInputError, match="the settle cannot end"):
        BulkDensity(cfg).run(tmp_path / "run", progress=False)
    assert (tmp_path / "run" / "checkpoint.npz").exists()
    assert not (tmp_path / "run" / "result.json").exists()


def test_an_unfinished_settle_under_epsd_names_the_twist():
    """The max_time error of a settle held up by a free twist says so and names the flag;
    with Marshall twisting it adds nothing."""
    hint = _twist_hint("none")
    assert "1 of the 1 particles" in hint and "300 rad/s" in hint
    assert "--twisting marshall" in hint
    assert _twist_hint("marshall") == ""
