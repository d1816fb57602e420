"""Two-body verification of the engine against LAMMPS (``dem_lammps.twobody``).

The same set-ups run in both engines (serial LAMMPS through its Python module: no MPI
launcher). Where the sub-models map exactly (Hertz + Tsuji against ``hertz/material`` +
``coeff_restitution``, viscoelastic against viscoelastic, Mindlin with the damping multiplier
sqrt(2(1-nu)/(2-nu)), JKR breaking at the force minimum against LAMMPS's ``jkr``, EPSD against
``rolling sds`` in its slider regime) peak force and contact time agree within 1 % and the
velocities within 1 % of the impact speed; each engine is also checked against theory where it
has a closed form (Hertz, the restitution input, the JKR energy balance, the pull-off force
3 pi gamma R, the rolling deceleration 5/7 mu_r g). Where the mapping is not exact (our default
JKR break at delta_c) the test states the direction and size of the gap
(``docs/lammps.md`` has the measured table).

LAMMPS tests are skipped where the ``lammps`` pip wheel is absent
(``pip install "lammps>=2025.7.22" mpich``).
"""

import math

import numpy as np
import pytest

from dem_lammps import twobody as tb_mod
from dem_lammps.errors import LammpsInputError
from dem_lammps.twobody import TwoBody, case, compare, lammps_model, run
from tests.test_dem_contacts import _jkr_sticking_speed


@pytest.fixture(scope="module")
def lammps_mod():
    pytest.importorskip("lammps")
    import dem_lammps as lp

    return lp.load_lammps()


@pytest.fixture(scope="module")
def runs(lammps_mod):
    """Histories of each impact case in both engines, run once per module."""
    cache = {}

    def get(name):
        if name not in cache:
            tb = case(name)
            cache[name] = (tb, run(tb, "pidim"), run(tb, "lammps"))
        return cache[name]

    return get


# --------------------------------------------------------------------- mapping (no LAMMPS)
def test_lammps_model_maps_each_submodel():
    nu = 0.33
    tb = case("oblique-damped")
    s = lammps_model(tb)
    assert s.startswith(f"hertz/material {tb.youngs:.12g} 0.54 0.33 damping coeff_restitution")
    # EDEM's tangential damping is beta sqrt(S_t m*) against beta sqrt(S_n m*) for the normal:
    # S_t / S_n = 8 G* / (2 E*) = 2 (1 - nu) / (2 - nu) for equal materials
    xt = float(s.split("tangential mindlin NULL ")[1].split()[0])
    assert xt == pytest.approx(math.sqrt(2 * (1 - nu) / (2 - nu)), rel=1e-10)
    s = lammps_model(case("adhesive"))
    assert s.startswith("jkr ") and " damping viscoelastic " in s
    assert float(s.split()[4]) == 1e-3  # LAMMPS's cohesion is the surface energy gamma
    assert "tangential linear_nohistory 0 0" in s
    with pytest.raises(LammpsInputError, match="sds"):
        lammps_model(case("rolling-cdt"))
    with pytest.raises(LammpsInputError, match="viscoelastic"):
        lammps_model(TwoBody(normal="jkr", w_jkr=1e-3, damping="tsuji", c_res=0.5))
    with pytest.raises(LammpsInputError, match="thornton"):
        lammps_model(TwoBody(normal="jkr", w_jkr=1e-3, friction_load="net"))
    assert lammps_model(case("twisting")).endswith(" twisting marshall")
    assert "twisting" not in lammps_model(case("rolling"))


def test_sds_coefficients_are_epsd_at_the_resting_contact():
    """LAMMPS's sds torque is R* x F_r with F_r = -k xi - gamma v_roll, xi = R* theta: its
    torque stiffness k R*^2 equals EPSD's 2.25 (2 E* a) mu_r^2 R*^2 at the Hertz contact
    radius a = (3 m g R / (4 E*))^(1/3) of the resting sphere, and gamma R*^2 equals EPSD's
    2 eta_r sqrt(I_r k_r) with I_r = I + m R^2 = 1.4 m R^2."""
    tb = case("rolling")
    k_roll, gamma_roll = tb_mod.sds_coefficients(tb)
    m, r = tb.mass, tb.radius
    a = (3 * m * 9.81 * r / (4 * tb.estar)) ** (1 / 3)
    k_r = 2.25 * 2 * tb.estar * a * tb.mu_r**2 * r**2
    assert k_roll * r**2 == pytest.approx(k_r, rel=1e-12)
    assert gamma_roll * r**2 == pytest.approx(2 * 0.3 * math.sqrt(1.4 * m * r**2 * k_r), rel=1e-12)


@pytest.mark.parametrize("break_at", ["delta_c", "force_minimum"])
def test_sticking_speed_closed_form_matches_the_quadrature(break_at):
    """The module's closed form of the energy balance against the test's quadrature
    (``tests/test_dem_contacts.py``); at E = 7.5e7 Pa, R = 17 um, gamma = 1e-3 J/m^2 (a pair)
    they give the 4.8 and 3.4 mm/s measured in issue 12."""
    tb = case("sticking")
    ref = _jkr_sticking_speed(break_at, tb.rstar, tb.mstar, tb.estar, tb.w_jkr)
    assert tb_mod.jkr_sticking_speed(tb, break_at) == pytest.approx(ref, rel=1e-9)
    assert ref == pytest.approx({"delta_c": 4.8e-3, "force_minimum": 3.4e-3}[break_at], abs=5e-5)


# --------------------------------------------------------------------- both engines
def test_normal_elastic_impact_matches_hertz_in_both_engines(runs):
    tb, ours, lmp = runs("normal-elastic")
    v_rel = 2 * tb.v[0]
    k = 4 / 3 * tb.estar * math.sqrt(tb.rstar)
    dmax = (15 * tb.mstar * v_rel**2 / (16 * tb.estar * math.sqrt(tb.rstar))) ** 0.4
    # T_c = 2 (dmax / v) int_0^1 dx / sqrt(1 - x^(5/2)) = 2.9432 dmax / v (Hertz 1882)
    tc = 2.943 * dmax / v_rel
    for h in (ours, lmp):
        c = compare(h, tb)
        assert c["peak_force"] == pytest.approx(k * dmax**1.5, rel=1e-3), h.engine
        assert c["contact_time"] == pytest.approx(tc, rel=2e-3), h.engine
        assert c["v_end"][0] == pytest.approx(-tb.v[0], rel=1e-4), h.engine


@pytest.mark.parametrize("name", ["normal", "normal-viscoelastic", "oblique", "adhesive"])
def test_histories_agree_where_the_mapping_is_exact(runs, name):
    """Peak normal force and contact time within 1 %, and the velocity and spin histories
    within 1 % of their scale (the impact speed; the largest spin) at every sample."""
    tb, ours, lmp = runs(name)
    a, b = compare(ours, tb), compare(lmp, tb)
    assert a["peak_force"] == pytest.approx(b["peak_force"], rel=0.01)
    assert a["contact_time"] == pytest.approx(b["contact_time"], rel=0.01)
    speed = float(np.linalg.norm(tb.v))
    assert np.abs(ours.v - lmp.v).max() < 0.01 * speed
    spin = max(np.abs(lmp.w).max(), 1e-300)
    assert np.abs(ours.w - lmp.w).max() <= 0.01 * spin
    if name == "normal":  # the Tsuji/EDEM dashpot gives the restitution c_res in both
        for c in (a, b):
            assert -c["v_end"][0] / tb.v[0] == pytest.approx(tb.c_res, abs=2e-3)


def test_default_jkr_break_loses_more_than_lammps(runs):
    """Our default JKR (holds down to delta_c) against LAMMPS (breaks at the force minimum):
    the contact lasts longer and the rebound is slower; ``jkr-fmin`` closes the gap (the
    test above). The energy lost at the break is larger by W(delta_c) - W(delta_f), the
    difference of the two sticking energies: the rebound ratios obey
    e_ours^2 ~ e_lammps^2 - (v_s,c^2 - v_s,f^2) / v^2 up to the damping's share."""
    tb, ours, lmp = runs("adhesive-delta_c")
    a, b = compare(ours, tb), compare(lmp, tb)
    assert a["contact_time"] > 1.01 * b["contact_time"]
    e_ours, e_lmp = -a["v_end"][0] / tb.v[0], -b["v_end"][0] / tb.v[0]
    assert e_ours < e_lmp
    v_rel = 2 * tb.v[0]
    extra = (
        tb_mod.jkr_sticking_speed(tb, "delta_c") ** 2
        - tb_mod.jkr_sticking_speed(tb, "force_minimum") ** 2
    ) / v_rel**2
    # measured: 3.8 times the undamped difference (the damping works longer, in tension)
    assert e_lmp**2 - e_ours**2 > extra


@pytest.mark.parametrize(
    "name, engine, break_at",
    [
        ("sticking", "lammps", "force_minimum"),
        ("sticking", "pidim", "force_minimum"),
        ("sticking-delta_c", "pidim", "delta_c"),
    ],
)
def test_sticking_speed_matches_the_energy_balance(lammps_mod, name, engine, break_at):
    """Undamped JKR pair at 1.5 times LAMMPS's sticking speed: sqrt(v_in^2 - v_out^2) is each
    engine's sticking speed, against the energy balance of its break point."""
    tb = case(name)
    ref = _jkr_sticking_speed(break_at, tb.rstar, tb.mstar, tb.estar, tb.w_jkr)
    assert tb_mod.sticking_speed(tb, engine) == pytest.approx(ref, rel=5e-3)


@pytest.mark.parametrize("engine", ["lammps", "pidim"])
def test_pull_off_force_is_three_pi_gamma_r_in_both_engines(lammps_mod, engine):
    """Load control: an upward body force ramped by 0.1 % steps pulls the sphere off the wall
    at F_c = 3 pi gamma R (either break point: the force minimum comes first)."""
    tb = case("pull-off")
    f = tb_mod.pull_off_force(tb, engine)
    assert f == pytest.approx(3 * math.pi * tb.w_jkr * tb.radius, rel=0.01)


def test_damped_oblique_impact_differs_in_the_coulomb_load(runs):
    """With Hertz, LAMMPS loads the Coulomb limit with |F_ne + F_damp| (its Fn,crit is the
    total normal force), ours with |F_ne|: the total passes through zero during restitution,
    where LAMMPS's tangential spring slips. The normal impact still agrees within 1 %; the
    tangential rebound does not (measured: v_y 4.4 % and the spin 12 % apart)."""
    tb, ours, lmp = runs("oblique-damped")
    a, b = compare(ours, tb), compare(lmp, tb)
    assert a["peak_force"] == pytest.approx(b["peak_force"], rel=0.01)
    assert a["contact_time"] == pytest.approx(b["contact_time"], rel=0.01)
    assert a["v_end"][0] == pytest.approx(b["v_end"][0], rel=0.01)
    # LAMMPS takes less tangential impulse, so less spin
    assert b["v_end"][1] > a["v_end"][1] and abs(b["w_end"][2]) < abs(a["w_end"][2])


def test_rolling_on_a_plane(runs):
    """A sphere rolling on the floor: EPSD and LAMMPS's sds reach their slider, mu_r R m g,
    and decelerate at 5/7 mu_r g; the velocity histories agree within 1 % of u0. Our CDT
    (no LAMMPS counterpart) decelerates at the same rate (arm R - delta/2)."""
    tb, ours, lmp = runs("rolling")
    target = 5 / 7 * tb.mu_r * 9.81
    for h in (ours, lmp):
        assert tb_mod.deceleration(h, tb) == pytest.approx(target, rel=0.01), h.engine
    assert np.abs(ours.v[:, 0] - lmp.v[:, 0]).max() < 0.01 * tb.v[0]
    cdt = case("rolling-cdt")
    assert tb_mod.deceleration(run(cdt, "pidim"), cdt) == pytest.approx(target, rel=0.01)


def test_twisting_on_a_plane(runs):
    """A sphere spinning about the normal of its floor contact under Marshall twisting, ours
    against LAMMPS's ``twisting marshall``: while the twist slides both spin down at the
    slider's (2/3) mu_s a m g / I."""
    tb, ours, lmp = runs("twisting")
    target = tb_mod.twist_limit(tb) / (0.4 * tb.mass * tb.radius**2)
    a, b = tb_mod.twist_deceleration(ours, tb), tb_mod.twist_deceleration(lmp, tb)
    assert a == pytest.approx(target, rel=0.01) and b == pytest.approx(target, rel=0.01)
    assert a == pytest.approx(b, rel=2e-3)


def test_stuck_twist_swings_in_ours_and_not_in_lammps(runs):
    """Below the slider, undamped: our Marshall spring (4 G* a^3) swings the spin back to
    -w0 after half its period; LAMMPS's ``twisting marshall`` does not swing back (its
    spring is far stiffer, docs/lammps.md): the documented gap, in its direction."""
    tb, ours, lmp = runs("twisting-stuck")
    assert ours.w[:, 2].min() / tb.w[2] == pytest.approx(-1.0, abs=0.01)
    assert lmp.w[:, 2].min() / tb.w[2] > -0.1


def test_lammps_spring_in_ours_reproduces_lammps_stuck_twist(runs):
    """Our ``marshall-lammps`` (the spring LAMMPS builds, 4 G* a^2) against LAMMPS's
    ``twisting marshall`` in the stuck-twist case: the spin histories agree to 1e-3 w0,
    so the rigid twist of the table above is that spring and nothing else."""
    tb, ours, lmp = runs("twisting-stuck-lammps-spring")
    assert tb.twisting == "marshall-lammps"
    assert np.abs(ours.w[:, 2] - lmp.w[:, 2]).max() < 1e-3 * tb.w[2]
    assert lmp.w[:, 2].min() / tb.w[2] > -0.01


def test_our_sds_rolling_is_lammps_rolling_in_an_impact(runs):
    """A pair colliding while rolling on each other (opposite spins, no sliding): our ``sds``
    against LAMMPS's ``rolling sds`` with the same spring and dashpot gives the same spin
    history to 1e-3 w0 (measured 2.4e-5) and the same spin after to 1e-9. EPSD, matched to
    sds at the reference contact, is stiffer over the impact's larger contact: it takes 43 %
    of the spin where sds takes 2.5 % (the gap in its direction: at least 10 % more)."""
    tb, ours, lmp = runs("rolling-impact-sds")
    assert tb.rolling == "sds"
    w0 = tb.w[2]
    assert np.abs(ours.w[:, 2] - lmp.w[:, 2]).max() < 1e-3 * w0
    assert ours.w[-1, 2] == pytest.approx(lmp.w[-1, 2], rel=1e-9)
    assert 0.5 < lmp.w[-1, 2] / w0 < 0.999  # the rolling spring took some, not all
    tb_e, ours_e, lmp_e = runs("rolling-impact")
    assert lmp_e.w[-1, 2] == pytest.approx(lmp.w[-1, 2], rel=1e-12)  # the same LAMMPS deck
    assert ours_e.w[-1, 2] / w0 < lmp.w[-1, 2] / w0 - 0.1
