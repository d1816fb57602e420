"""Property tests: random variable sets over the 7 SI base dimensions."""

import numpy as np
import pytest
import sympy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sympy import QQ
from sympy.polys.matrices import DomainMatrix

import pidim
from pidim import Variable, dimensional_matrix, pi_groups, repeating_sets, residual_dimension

SI = ("kg", "m", "s", "K", "A", "mol", "cd")
OTHER = ("g", "mm", "ms", "K", "mA", "mmol", "millicandela")  # same dimensions, other scales


def unit_string(vector, base=SI):
    parts = [f"{u}**{e}" for u, e in zip(base, vector) if e]
    return "*".join(parts) if parts else "dimensionless"


exponent_vectors = st.lists(
    st.lists(st.integers(-3, 3), min_size=7, max_size=7),
    min_size=1,
    max_size=9,
)


def make_variables(vectors):
    return [Variable(f"x{i}", unit_string(v)) for i, v in enumerate(vectors)]


def _exponent_rank(groups, names):
    if not groups:
        return 0
    m = sympy.Matrix([g.vector(names) for g in groups])
    return DomainMatrix.from_Matrix(m).convert_to(QQ).rank()  # independent of pidim


def assert_valid_groups(variables, groups):
    names = [v.name for v in variables]
    n, r = len(variables), dimensional_matrix(variables).rank
    assert len(groups) == n - r
    for g in groups:
        assert residual_dimension(g.exponents, variables).is_dimensionless
        assert g.residual.is_dimensionless and g.integer().residual.is_dimensionless
        assert all(isinstance(e, sympy.Rational) for e in g.exponents.values())
        assert all(e.q == 1 for e in g.integer().exponents.values())
    assert _exponent_rank(groups, names) == len(groups)
    if not groups:
        return
    rep = set(groups[0].repeating)
    for name in names:
        if name in rep:
            continue
        holders = [g for g in groups if name in g.exponents]
        assert len(holders) == 1 and holders[0].exponents[name] == 1


@settings(max_examples=60, deadline=None)
@given(exponent_vectors)
def test_default_groups_are_valid(vectors):
    variables = make_variables(vectors)
    assert_valid_groups(variables, pi_groups(variables))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(exponent_vectors, st.data())
def test_any_repeating_set_gives_valid_groups(vectors, data):
    variables = make_variables(vectors)
    sets = repeating_sets(variables, limit=50)
    rep = data.draw(st.sampled_from(sets))
    assert_valid_groups(variables, pi_groups(variables, rep))


@settings(max_examples=40, deadline=None)
@given(exponent_vectors, st.randoms(use_true_random=False))
def test_order_independence(vectors, rnd):
    variables = make_variables(vectors)
    shuffled = list(variables)
    rnd.shuffle(shuffled)
    a = [(g.name, list(g.exponents.items())) for g in pi_groups(variables)]
    b = [(g.name, list(g.exponents.items())) for g in pi_groups(shuffled)]
    assert a == b


@settings(max_examples=40, deadline=None)
@given(exponent_vectors, st.data())
def test_values_unchanged_in_other_units(vectors, data):
    variables = make_variables(vectors)
    n = len(variables)
    values = data.draw(
        st.lists(st.lists(st.floats(0.1, 10.0), min_size=3, max_size=3), min_size=n, max_size=n)
    )
    si = {v.name: np.array(x) for v, x in zip(variables, values)}
    other = {
        v.name: pidim.ureg.Quantity(np.array(x), unit_string(vec)).to(unit_string(vec, OTHER))
        for v, x, vec in zip(variables, values, vectors)
    }
    for g in pi_groups(variables):
        a = g.evaluate(si)
        b = g.evaluate(other)
        np.testing.assert_allclose(b, a, rtol=1e-9)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(200.0, 400.0), min_size=1, max_size=5), st.floats(1e-6, 1e-3))
def test_absolute_temperature_celsius_vs_kelvin(temps, alpha):
    # thermal expansion coefficient times absolute temperature
    variables = [Variable("alpha", "1/K"), Variable("T", "K")]
    (g,) = pi_groups(variables, repeating=["T"])
    kelvin = {
        "alpha": pidim.ureg.Quantity(alpha, "1/K"),
        "T": pidim.ureg.Quantity(np.array(temps), "K"),
    }
    celsius = {
        "alpha": pidim.ureg.Quantity(alpha, "1/delta_degC"),
        "T": pidim.ureg.Quantity(np.array(temps) - 273.15, "degC"),
    }
    np.testing.assert_allclose(g.evaluate(celsius), g.evaluate(kelvin), rtol=1e-9)
    np.testing.assert_allclose(g.evaluate(kelvin), alpha * np.array(temps), rtol=1e-12)


def test_pathological_half_integer_case_is_exact():
    # a case where clearing by the largest denominator would not give integers
    variables = [
        Variable("a", "m**2"),
        Variable("b", "m**3"),
        Variable("c", "m*s"),
        Variable("d", "s**2"),
    ]
    for rep in repeating_sets(variables):
        for g in pi_groups(variables, rep):
            assert g.is_dimensionless
            assert all(e.q == 1 for e in g.integer().exponents.values())


@pytest.mark.parametrize("n", [30])
def test_thirty_variables_fast(n):
    rng = np.random.default_rng(1)
    variables = [Variable(f"v{i:02d}", unit_string(rng.integers(-2, 3, 7))) for i in range(n)]
    groups = pi_groups(variables)
    assert_valid_groups(variables, groups)
