"""Core pidim: variables, dimensions, the dimensional matrix and textbook Π groups."""

import random

import pytest
import sympy
from sympy import Rational

import pidim
from pidim import (
    Dimension,
    PiGroup,
    RepeatingSetError,
    Variable,
    VariableError,
    dimensional_matrix,
    pi_groups,
    repeating_sets,
)

R = Rational


def exps(group):
    return {k: v for k, v in group.exponents.items()}


def by_leading(groups):
    return {g.leading: g for g in groups}


# --- variables and dimensions -------------------------------------------------


def test_variable_units_and_dimension():
    v = Variable("E", "Pa", "Young's modulus")
    assert v.dimension == Dimension({"[mass]": 1, "[length]": -1, "[time]": -2})
    assert str(v.dimension) == "[mass]^1 [length]^-1 [time]^-2"
    assert v.description == "Young's modulus"
    assert v.unit_string == "Pa"


@pytest.mark.parametrize("unit", ["dimensionless", "", "1", None, pidim.ureg.dimensionless])
def test_dimensionless_spellings(unit):
    v = Variable("x", unit)
    assert v.is_dimensionless
    assert str(v.dimension) == "dimensionless"


def test_variable_from_quantity_and_every_base_dimension():
    q = pidim.ureg.Quantity(9.81, "m/s^2")
    v = Variable("g", q)
    assert v.quantity is q and v.dimension == Dimension({"length": 1, "time": -2})
    v7 = Variable("z", "kg*m*s*K*A*mol*cd")
    assert list(v7.dimension) == list(pidim.CANONICAL_DIMENSIONS)


def test_bad_variables():
    with pytest.raises(VariableError, match="foo"):
        Variable("x", "foo")
    with pytest.raises(VariableError, match="invalid variable name"):
        Variable("2x", "m")
    with pytest.raises(VariableError, match="duplicate"):
        pidim.as_variables([Variable("a", "m"), Variable("a", "s")])


def test_fractional_pint_exponents_are_exact():
    d = pidim.dimension_of("m**(1/3) * s**0.5")
    assert d["[length]"] == R(1, 3) and d["[time]"] == R(1, 2)
    assert isinstance(d["[length]"], sympy.Rational)


def test_to_rational():
    assert pidim.to_rational("-5/2") == R(-5, 2)
    assert pidim.to_rational(0.25) == R(1, 4)
    assert pidim.to_rational(1 / 3) == R(1, 3)
    assert pidim.to_rational(3) == 3
    with pytest.raises(ValueError):
        pidim.to_rational("abc")


def test_dimension_algebra_and_format():
    L = Dimension({"length": 1})
    T = Dimension({"time": 1})
    assert str(L ** R(1, 2) / T ** R(3, 2)) == "[length]^1/2 [time]^-3/2"
    assert (L / L).is_dimensionless
    assert str(T**3 / L**3) == "[length]^-3 [time]^3"


# --- dimensional matrix -----------------------------------------------------------


def test_dimensional_matrix_exact_rows_columns_rank():
    dm = dimensional_matrix({"rho": "kg/m^3", "V": "m/s", "A": "m^0.5", "T": "K"})
    assert dm.dimensions == ("[mass]", "[length]", "[time]", "[temperature]")
    assert dm.names == ("rho", "V", "A", "T")
    assert dm.matrix == sympy.Matrix(
        [[1, 0, 0, 0], [-3, 1, R(1, 2), 0], [0, -1, 0, 0], [0, 0, 0, 1]]
    )
    assert all(isinstance(x, sympy.Rational) for x in dm.matrix)
    assert dm.rank == 4 and dm.n_groups == 0


def test_matrix_with_only_dimensionless():
    dm = dimensional_matrix({"a": "", "b": "radian"})
    assert dm.dimensions == () and dm.rank == 0 and dm.n_groups == 2
    groups = pi_groups({"a": "", "b": "radian"})
    assert [exps(g) for g in groups] == [{"a": 1}, {"b": 1}]


# --- textbook problems --------------------------------------------------------------


def test_pendulum_mass_in_no_group():
    v = {"T": "s", "L": "m", "g": "m/s^2", "m": "kg"}
    dm = dimensional_matrix(v)
    assert dm.rank == 3 and dm.n_groups == 1
    (g,) = pi_groups(v)
    # mass is the only variable with [mass]: it is repeating and drops out
    assert exps(g) == {"T": 1, "g": R(1, 2), "L": R(-1, 2)}
    assert "m" in g.repeating and "m" not in g.exponents
    assert exps(g.integer()) == {"T": 2, "g": 1, "L": -1}
    assert g.is_dimensionless


def test_sphere_drag_reynolds_and_drag_coefficient():
    v = {"F": "N", "rho": "kg/m^3", "V": "m/s", "D": "m", "mu": "Pa*s"}
    groups = by_leading(pi_groups(v, repeating=["rho", "V", "D"]))
    assert set(groups) == {"F", "mu"}
    assert exps(groups["F"]) == {"F": 1, "rho": -1, "V": -2, "D": -2}  # drag coefficient
    assert exps(groups["mu"]) == {"mu": 1, "rho": -1, "V": -1, "D": -1}  # 1/Re
    re = pidim.as_group("rho*V*D/mu", v, name="Re")
    cd = pidim.as_group("F/(rho*V**2*D**2)", v, name="Cd")
    change = pidim.change_basis([re, cd], list(groups.values()))
    assert change == {"Re": {"Pi_2": -1}, "Cd": {"Pi_1": 1}}


def test_pipe_flow_with_roughness():
    v = {"dp_L": "Pa/m", "rho": "kg/m^3", "V": "m/s", "D": "m", "mu": "Pa*s", "eps": "mm"}
    assert dimensional_matrix(v).n_groups == 3
    groups = by_leading(pi_groups(v, repeating="rho,V,D"))
    assert exps(groups["dp_L"]) == {"dp_L": 1, "D": 1, "rho": -1, "V": -2}  # friction factor
    assert exps(groups["mu"]) == {"mu": 1, "D": -1, "rho": -1, "V": -1}  # 1/Re
    assert exps(groups["eps"]) == {"eps": 1, "D": -1}  # relative roughness


def test_forced_convection_re_pr_nu():
    v = {
        "h": "W/(m^2*K)",
        "k": "W/(m*K)",
        "cp": "J/(kg*K)",
        "mu": "Pa*s",
        "rho": "kg/m^3",
        "V": "m/s",
        "L": "m",
    }
    dm = dimensional_matrix(v)
    assert "[temperature]" in dm.dimensions and dm.rank == 4
    groups = by_leading(pi_groups(v, repeating=["k", "mu", "L", "V"]))
    assert exps(groups["h"]) == {"h": 1, "k": -1, "L": 1}  # Nusselt
    assert exps(groups["rho"]) == {"rho": 1, "L": 1, "mu": -1, "V": 1}  # Reynolds
    assert exps(groups["cp"]) == {"cp": 1, "k": -1, "mu": 1}  # Prandtl


def test_electrical_resistor_and_capacitor():
    (g,) = pi_groups({"V": "volt", "I": "ampere", "R": "ohm"})
    assert exps(g) == {"V": 1, "I": -1, "R": -1}
    groups = by_leading(
        pi_groups({"t": "s", "R": "ohm", "C": "farad", "U": "V", "U0": "V"}, repeating="R,C,U0")
    )
    assert exps(groups["t"]) == {"t": 1, "C": -1, "R": -1}
    assert exps(groups["U"]) == {"U": 1, "U0": -1}


def test_dimensionless_variable_is_its_own_group():
    v = {"F": "N", "rho": "kg/m^3", "V": "m/s", "D": "m", "theta": "radian"}
    groups = by_leading(pi_groups(v))
    assert exps(groups["theta"]) == {"theta": 1}
    assert len(groups) == 2


# --- repeating sets --------------------------------------------------------------------

PAPER6 = {"E": "Pa", "w": "J/m^2", "rho": "kg/m^3", "A": "m^2", "rho_s": "kg/m^3", "g": "m/s^2"}


def test_fifteen_repeating_sets_for_paper_variables():
    sets = repeating_sets(PAPER6)
    assert len(sets) == 15
    assert len(set(sets)) == 15
    assert ("E", "rho", "rho_s") not in sets and ("A", "E", "w") not in sets
    # a dimensionless extra variable never repeats: the count is unchanged
    assert len(repeating_sets({**PAPER6, "tan_alpha_s": ""})) == 15
    assert sets[0] == pidim.default_repeating(PAPER6)
    for rep in sets:
        groups = pi_groups(PAPER6, rep)
        assert len(groups) == 3 and all(g.is_dimensionless for g in groups)


def test_isolate_keeps_variable_in_exactly_one_group():
    sets = repeating_sets(PAPER6, isolate=["E"])
    assert sets and all("E" not in s for s in sets)
    assert len(sets) == 15 - sum("E" in s for s in repeating_sets(PAPER6))
    groups = pi_groups(PAPER6, isolate="E")
    assert sum("E" in g.exponents for g in groups) == 1
    with pytest.raises(RepeatingSetError, match="isolate"):
        pi_groups({"a": "m", "b": "s"}, isolate="a")


@pytest.mark.parametrize(
    "rep, culprit",
    [
        ("E,rho,rho_s", "rho_s"),
        ("E,w,A", "A"),
        ("E,rho", "rank 2"),
        ("E,rho,nope", "nope"),
        ("E,E,rho", "E"),
    ],
)
def test_bad_repeating_sets_name_culprit(rep, culprit):
    with pytest.raises(RepeatingSetError, match=culprit):
        pi_groups(PAPER6, repeating=rep)


def test_dimensionless_repeating_rejected():
    with pytest.raises(RepeatingSetError, match="theta"):
        pi_groups({"L": "m", "theta": ""}, repeating=["theta"])


def test_given_repeating_order_irrelevant():
    a = pi_groups(PAPER6, repeating=["rho", "A", "E"])
    b = pi_groups(PAPER6, repeating="E,rho,A")
    assert [exps(g) for g in a] == [exps(g) for g in b]
    assert [g.name for g in a] == ["Pi_1", "Pi_2", "Pi_3"]


# --- order independence --------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
def test_shuffled_variables_same_groups(seed):
    items = [
        ("h", "W/(m^2*K)"),
        ("k", "W/(m*K)"),
        ("cp", "J/(kg*K)"),
        ("mu", "Pa*s"),
        ("rho", "kg/m^3"),
        ("V", "m/s"),
        ("L", "m"),
        ("theta", ""),
    ]
    reference = pi_groups(dict(items))
    rng = random.Random(seed)
    rng.shuffle(items)
    shuffled = pi_groups([Variable(n, u) for n, u in items])
    assert [(g.name, list(g.exponents.items())) for g in shuffled] == [
        (g.name, list(g.exponents.items())) for g in reference
    ]
    assert repeating_sets(dict(items)) == repeating_sets(dict(sorted(items)))


# --- PiGroup forms -----------------------------------------------------------------------


def test_pigroup_forms():
    v = {"T": "s", "L": "m", "g": "m/s^2"}
    (g,) = pi_groups(v)
    T, L, gg = sympy.symbols("T L g", positive=True)
    assert sympy.simplify(g.expr - T * sympy.sqrt(gg / L)) == 0
    assert g.latex() == r"\Pi_{1} = \frac{T \sqrt{g}}{\sqrt{L}}"
    assert "√" in g.pretty()
    assert str(g) == "Pi_1 = T*sqrt(g)/sqrt(L)"
    assert g.exponent_string() == "T^1 g^1/2 L^-1/2"
    assert (g**2) == g.integer()
    assert (g * g / g) == g


def test_integer_form_uses_lcm_of_denominators():
    pool = [Variable("a", "m"), Variable("b", "m"), Variable("c", "m")]
    g = PiGroup({"a": 1, "b": R(2, 3), "c": R(-5, 6)}, pool)
    assert g.integer().exponents == {"a": 6, "b": 4, "c": -5}
    assert g.is_dimensionless is False
    assert str(g.residual) == "[length]^5/6"
