"""Dimension checks of user products and basis changes between group sets."""

import pytest
import sympy
from sympy import Rational as R

import pidim
from pidim import (
    BasisError,
    DimensionError,
    ExpressionError,
    change_basis,
    check_complete,
    check_dimensionless,
    pi_groups,
    residual_dimension,
)

PAPER = {
    "E": "Pa",
    "w": "J/m^2",
    "rho": "kg/m^3",
    "A": "m^2",
    "rho_s": "kg/m^3",
    "tan_alpha_s": "",
    "g": "m/s^2",
}


def test_residual_of_string_dict_and_sympy_expression():
    s = "E**(-5/2)*w*rho*(A*rho)**(-1/2)*rho_s"
    assert str(residual_dimension(s, PAPER)) == "[length]^-3 [time]^3"
    d = {"E": "-5/2", "w": 1, "rho": R(1, 2), "A": -0.5, "rho_s": 1}
    assert residual_dimension(d, PAPER) == residual_dimension(s, PAPER)
    E, w, rho, A = sympy.symbols("E w rho A")  # plain symbols, no assumptions
    expr = E ** R(5, 4) * (w * rho) ** R(-1, 2) * (A * rho) ** R(-1, 4)
    assert str(residual_dimension(expr, PAPER)) == "[length]^1/2 [time]^-3/2"
    assert (
        str(residual_dimension("E^(5/4)*(w*rho)^(-1/2)*(A*rho)^(-1/4)", PAPER))
        == "[length]^1/2 [time]^-3/2"
    )


def test_check_dimensionless_message_and_type():
    with pytest.raises(DimensionError) as info:
        check_dimensionless("E**(-5/2)*w*rho*(A*rho)**(-1/2)*rho_s", PAPER)
    assert isinstance(info.value, ValueError)
    assert str(info.value).endswith("[length]^-3 [time]^3")
    assert str(info.value.residual) == "[length]^-3 [time]^3"
    assert check_dimensionless("rho_s/rho", PAPER) is None
    assert check_dimensionless("2*pi*sqrt(A)*E/w", PAPER) is None  # numbers are fine


@pytest.mark.parametrize(
    "expr, culprit",
    [
        ("E*x", "x"),
        ("E + w", "product of powers"),
        ("exp(E)", "exp"),
        ("E**w", "exponent"),
        ("E**(", "malformed"),
    ],
)
def test_bad_expressions(expr, culprit):
    with pytest.raises(ExpressionError, match=culprit):
        residual_dimension(expr, PAPER)


def test_as_group_rejects_numeric_factor():
    with pytest.raises(ExpressionError, match="factor"):
        pidim.as_group("2*rho_s/rho", PAPER)
    assert pidim.as_group("rho_s/rho", PAPER).exponents == {"rho": -1, "rho_s": 1}


def test_check_complete():
    groups = pi_groups(PAPER)
    check_complete(groups, PAPER)
    good = ["rho_s/rho", "E*A**(1/2)/w", "tan_alpha_s", "w/(rho*g*A)"]
    check_complete(good, PAPER)
    with pytest.raises(BasisError, match="incomplete"):
        check_complete(good[:3], PAPER)
    with pytest.raises(BasisError, match="not independent"):
        check_complete(good[:3] + ["rho/rho_s"], PAPER)
    with pytest.raises(BasisError, match=r"G2 \(\[mass\]"):
        check_complete(["rho_s/rho", "E", "tan_alpha_s", "w/(rho*g*A)"], PAPER)


def test_change_basis_round_trip():
    a = pi_groups(PAPER)
    b = {
        "Pi_rho": "rho_s/rho",
        "Pi_E": "E*A**(1/2)/w",
        "Pi_alpha": "tan_alpha_s",
        "Pi_g": "w/(rho*g*A)",
    }
    b_in_a = change_basis(b, a, PAPER)
    a_in_b = change_basis(a, b, PAPER)
    names = {g.name: g for g in a}
    bg = {k: pidim.as_group(v, PAPER, name=k) for k, v in b.items()}
    for bname, combo in b_in_a.items():  # rebuild B from A
        product = None
        for aname, e in combo.items():
            term = names[aname] ** e
            product = term if product is None else product * term
        assert product == bg[bname]
        assert all(isinstance(e, sympy.Rational) for e in combo.values())
    # compose A -> B -> A: identity
    for aname, combo in a_in_b.items():
        total = {}
        for bname, e in combo.items():
            for a2, e2 in b_in_a[bname].items():
                total[a2] = total.get(a2, 0) + e * e2
        assert {k: v for k, v in total.items() if v != 0} == {aname: 1}


def test_change_basis_not_in_span():
    with pytest.raises(BasisError, match="X"):
        change_basis({"X": "w/(rho*g*A)"}, ["rho_s/rho"], PAPER)
