"""The Girnth et al. (2024) convention: dimensional groups, published fit, consistent set."""

import numpy as np
import pytest

import pidim
from pidim import paper

Q = pidim.ureg.Quantity
# a plausible parameter point (SI)
E, W, RHO, A, RHO_S, TAN = 5e6, 0.02, 2500.0, 3e-8, 1400.0, 0.8
C_RES, MU_S, MU_R = 0.5, 0.4, 0.1


def test_paper_groups_are_dimensional_with_exact_residuals():
    groups = {g.name: g for g in paper.paper_groups()}
    assert str(groups["Pi_rho_s"].residual) == "[length]^-3 [time]^3"
    assert str(groups["Pi_alpha_s"].residual) == "[length]^1/2 [time]^-3/2"
    assert not groups["Pi_rho_s"].is_dimensionless
    with pytest.raises(pidim.DimensionError, match=r"\[length\]\^1/2 \[time\]\^-3/2"):
        pidim.check_dimensionless(groups["Pi_alpha_s"])


def test_printed_expression_matches_group():
    pool = paper.paper_variables()
    printed = pidim.as_group("E**(-5/2)*(w*rho)*(A*rho)**(-1/2)*rho_s", pool)
    assert printed == paper.paper_groups()[0]
    printed = pidim.as_group("E**(5/4)*(w*rho)**(-1/2)*(A*rho)**(-1/4)*tan_alpha_s", pool)
    assert printed == paper.paper_groups()[1]


def test_evaluation_in_si_as_printed():
    expected = E**-2.5 * (W * RHO) * (A * RHO) ** -0.5 * RHO_S
    assert paper.pi_rho_s(E, W, RHO, A, RHO_S) == pytest.approx(expected, rel=1e-14)
    expected_a = E**1.25 * (W * RHO) ** -0.5 * (A * RHO) ** -0.25 * TAN
    assert paper.pi_alpha_s(E, W, RHO, A, TAN) == pytest.approx(expected_a, rel=1e-14)
    g_rho, g_alpha = paper.paper_groups()
    data = {"E": E, "w": W, "rho": RHO, "A": A, "rho_s": RHO_S, "tan_alpha_s": TAN}
    assert g_rho.evaluate(data) == pytest.approx(expected, rel=1e-12)
    assert g_alpha.evaluate(data) == pytest.approx(expected_a, rel=1e-12)


def test_quantities_converted_to_si_and_value_depends_on_units():
    si = paper.pi_rho_s(E, W, RHO, A, RHO_S)
    q = paper.pi_rho_s(
        Q(5, "MPa"), Q(20, "mJ/m^2"), Q(2.5, "g/cm^3"), Q(0.03, "mm^2"), Q(1400, "kg/m^3")
    )
    assert q == pytest.approx(si, rel=1e-12)
    # dimensional: the number depends on the unit system (s^3/m^3 -> s^3/mm^3)
    assert Q(si, "s^3/m^3").to("s^3/mm^3").magnitude == pytest.approx(si * 1e-9)


def test_k_and_k_groups_and_fit():
    k = paper.k_factor(C_RES, MU_S, MU_R)
    assert k == pytest.approx(2.0)
    prk = paper.pi_rho_s_k(E, W, RHO, A, RHO_S, C_RES, MU_S, MU_R)
    pak = paper.pi_alpha_s_k(E, W, RHO, A, TAN, C_RES, MU_S, MU_R)
    assert prk == pytest.approx(paper.pi_rho_s(E, W, RHO, A, RHO_S) ** 2, rel=1e-12)
    assert pak == pytest.approx(paper.pi_alpha_s(E, W, RHO, A, TAN) ** 2, rel=1e-12)
    assert paper.C1 == 5.0561 and paper.C2 == -1.291
    x = np.array([1.0, 2.0, 10.0])
    np.testing.assert_allclose(paper.fit_pi_rho_s_k(x), 5.0561 * x**-1.291, rtol=1e-14)


def test_vectorised():
    e = np.array([1e6, 5e6, 1e7])
    out = paper.pi_alpha_s(e, W, RHO, A, TAN)
    assert out.shape == (3,)
    assert out[1] == pytest.approx(paper.pi_alpha_s(5e6, W, RHO, A, TAN))


def test_consistent_set_is_complete_and_dimensionless():
    groups = paper.consistent_groups(include_g=True)
    assert [g.name for g in groups] == ["Pi_rho", "Pi_E", "Pi_alpha", "Pi_g"]
    assert all(g.is_dimensionless for g in groups)
    core = [
        v
        for v in paper.paper_variables(include_g=True)
        if v.name in ("E", "w", "rho", "A", "rho_s", "tan_alpha_s", "g")
    ]
    pidim.check_complete(groups, core)
    no_g = [v for v in core if v.name != "g"]
    pidim.check_complete(paper.consistent_groups(include_g=False), no_g)
    # the default pidim groups span the same space
    change = pidim.change_basis(groups, pidim.pi_groups(core))
    assert set(change) == {"Pi_rho", "Pi_E", "Pi_alpha", "Pi_g"}


def test_report_mentions_everything():
    text = paper.paper_report()
    for needle in [
        "[length]^-3 [time]^3",
        "[length]^1/2 [time]^-3/2",
        "5.0561",
        "-1.291",
        "NOT dimensionless",
        "n - rank = 7 - 3 = 4",
        "w/(A*g*rho)",
    ]:
        assert needle in text
