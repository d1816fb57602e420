"""The ``sds`` rolling model (LAMMPS's spring-dashpot-slider) against EPSD, kernel by kernel:
equal at the contact radius it was matched at, apart where the radius differs, and LAMMPS's
slip rule; and the refusal of an sds contact without a spring."""

import math

import numpy as np
import pytest

import dem
from dem.kernels import ids
from dem.kernels.rolling import epsd, sds
from dem.materials import sds_like_epsd
from dem.units import ureg
from tests.dem_cases import BOX, R, e_star, mass, materials

MU_R, ETA_R = 0.15, 0.3
R_STAR = R / 2
I_R = 0.5 * 1.4 * mass() * R**2  # a pair's harmonic contact-point inertia
A0 = 1e-3 * R


def _prm(k_roll=0.0, gamma_roll=0.0):
    p = np.zeros(ids.NPARAM)
    p[ids.P_ESTAR] = e_star()
    p[ids.P_MUR] = MU_R
    p[ids.P_ROLL_DAMP] = ETA_R
    p[ids.P_K_ROLL] = k_roll
    p[ids.P_GAMMA_ROLL] = gamma_roll
    return tuple(p)


def _torque(kernel, prm, w, a, load, angle=(0.0, 0.0, 0.0), dt=1e-8):
    """One call of a rolling kernel on the contact along z with the rolling angle ``angle``
    in its history: the torque on i and the history after."""
    hist = np.array([angle], dtype=float)
    m = kernel(0.0, 0.0, 1.0, *w, hist, 0, 0, prm, a, R_STAR, I_R, load, dt)
    return np.array(m[:3]), hist[0].copy()


K, G = sds_like_epsd(MU_R, ETA_R, e_star(), A0, R_STAR, I_R)
SDS = _prm(K, G)
LOAD = 1e-3  # [N]: a cap mu_r r* L far above the torques of the stuck cases


def test_sds_matches_epsd_at_the_contact_it_was_matched_at():
    """Stuck (below the cap), at a = a0: the same spring torque and the same damping."""
    for w in [(0.0, 0.0, 0.0), (3.0, -1.0, 0.0), (0.0, 2.0, 5.0)]:
        angle = (2e-4, -1e-4, 0.0)
        m_sds, h_sds = _torque(sds, SDS, w, A0, LOAD, angle)
        m_epsd, h_epsd = _torque(epsd, SDS, w, A0, LOAD, angle)
        assert np.linalg.norm(m_sds) < MU_R * R_STAR * LOAD
        np.testing.assert_allclose(m_sds, m_epsd, rtol=1e-12, atol=1e-30)
        np.testing.assert_allclose(h_sds, h_epsd, rtol=1e-12, atol=1e-30)
    # the twist (spin about the normal) is not the rolling model's: no torque from w_z
    m, _ = _torque(sds, SDS, (0.0, 0.0, 7.0), A0, LOAD)
    assert np.all(m == 0.0)


def test_sds_spring_stays_where_epsds_grows_with_the_contact():
    """At twice the contact radius EPSD's spring is twice as stiff; sds's is unchanged."""
    angle = (1e-4, 0.0, 0.0)
    m_sds, _ = _torque(sds, SDS, (0.0, 0.0, 0.0), 2 * A0, LOAD, angle)
    m_epsd, _ = _torque(epsd, SDS, (0.0, 0.0, 0.0), 2 * A0, LOAD, angle)
    assert m_sds[0] == pytest.approx(-K * R_STAR**2 * 1e-4, rel=1e-12)
    assert m_epsd[0] == pytest.approx(2 * m_sds[0], rel=1e-12)


def test_sds_slides_at_the_cap_with_its_damping_included():
    """Past the cap, the torque is mu_r r* L along spring plus dashpot, and the angle is
    reset so that spring plus dashpot give the cap exactly (LAMMPS's rule)."""
    load = 1e-7
    cap = MU_R * R_STAR * load
    w, dt = (0.0, 40.0, 0.0), 1e-8
    angle = (0.0, 5 * cap / (K * R_STAR**2), 0.0)
    m, h = _torque(sds, SDS, w, A0, load, angle, dt)
    assert np.linalg.norm(m) == pytest.approx(cap, rel=1e-12)
    assert m[1] < 0 and m[0] == 0.0
    spring_and_dashpot = -K * R_STAR**2 * h[1] - G * R_STAR**2 * w[1]
    assert spring_and_dashpot == pytest.approx(m[1], rel=1e-12)
    # EPSD caps the spring alone and drops its dashpot while sliding: the same torque
    # here, but its angle keeps the spring at the cap
    m_e, h_e = _torque(epsd, SDS, w, A0, load, angle, dt)
    assert np.linalg.norm(m_e) == pytest.approx(cap, rel=1e-12)
    assert -K * R_STAR**2 * h_e[1] == pytest.approx(m_e[1], rel=1e-12)
    assert h[1] != pytest.approx(h_e[1], rel=1e-3)


def test_sds_like_epsd_is_eps_stiffness_and_damping_ratio():
    k, g = sds_like_epsd(MU_R, ETA_R, e_star(), A0, R_STAR, I_R)
    kr = 2.25 * 2 * e_star() * A0 * MU_R**2 * R_STAR**2
    assert k * R_STAR**2 == pytest.approx(kr, rel=1e-12)
    assert g * R_STAR**2 == pytest.approx(2 * ETA_R * math.sqrt(I_R * kr), rel=1e-12)
    with pytest.raises(dem.DemInputError, match="contact radius"):
        sds_like_epsd(MU_R, ETA_R, e_star(), 0.0, R_STAR, I_R)


def test_sds_without_a_spring_is_refused_naming_the_pair_and_the_knob():
    ms = materials(mu_s=0.3, mu_r=0.1, c_res=0.5)
    p = dem.Particles.spheres([[0.0, 0.0, R]], [R], 0, ms)
    with pytest.raises(dem.DemInputError, match=r"rolling sds, pair \('m', 'm'\).*k_roll > 0"):
        dem.Simulation(p, ms, 1e-8, BOX, model=dem.ContactModel(cohesion="none", rolling="sds"))
    # without rolling friction the model is not compiled in, and nothing is needed
    ms0 = materials(mu_s=0.3, c_res=0.5)
    sim = dem.Simulation(
        dem.Particles.spheres([[0.0, 0.0, R]], [R], 0, ms0),
        ms0,
        1e-8,
        BOX,
        model=dem.ContactModel(cohesion="none", rolling="sds"),
    )
    assert sim.model.rolling == "none"


@pytest.mark.parametrize("name, unit", [("k_roll", "N/m"), ("gamma_roll", "kg/s")])
def test_sds_coefficients_are_checked_at_the_boundary(name, unit):
    with pytest.raises(dem.DemInputError, match=name):
        dem.Interaction(mu_r=0.1, **{name: -1.0})
    q = ureg.Quantity(2000.0, unit.replace("N/", "mN/").replace("kg/", "g/"))
    assert getattr(dem.Interaction(**{name: q}), name) == pytest.approx(2.0)
    with pytest.raises(dem.DemInputError, match=name):
        dem.Interaction(**{name: ureg.Quantity(2.0, "m")})
