"""Evaluating groups on data: SI floats, pint quantities, pandas, temperatures."""

import numpy as np
import pandas as pd
import pytest

import pidim
from pidim import DimensionError, PidimError, Variable, pi_groups

Q = pidim.ureg.Quantity
DRAG = {"F": "N", "rho": "kg/m^3", "V": "m/s", "D": "m", "mu": "Pa*s"}


def groups():
    return {g.leading: g for g in pi_groups(DRAG, repeating="rho,V,D")}


def test_scalar_si_floats():
    g = groups()["mu"]  # mu/(rho V D) = 1/Re
    value = g.evaluate({"mu": 1e-3, "rho": 1000.0, "V": 2.0, "D": 0.05})
    assert value == pytest.approx(1e-3 / (1000 * 2 * 0.05), rel=1e-14)
    assert np.ndim(value) == 0


def test_quantities_in_other_units_equal_si():
    g = groups()["F"]
    si = g.evaluate({"F": 3.0, "rho": 1.2, "V": 10.0, "D": 0.1})
    other = g.evaluate(
        {
            "F": Q(3000.0, "mN"),
            "rho": Q(1.2e-3, "g/cm^3"),
            "V": Q(36.0, "km/h"),
            "D": Q(100.0, "mm"),
        }
    )
    assert other == pytest.approx(si, rel=1e-12)


def test_dataframe_of_floats_and_of_quantity_objects():
    g = groups()["mu"]
    df = pd.DataFrame(
        {"mu": [1e-3, 2e-3], "rho": [1000.0, 800.0], "V": [1.0, 2.0], "D": [0.1, 0.2]},
        index=["a", "b"],
    )
    out = g.evaluate(df)
    assert isinstance(out, pd.Series) and out.name == "Pi_2" and list(out.index) == ["a", "b"]
    np.testing.assert_allclose(out.to_numpy(), df.mu / (df.rho * df.V * df.D), rtol=1e-14)
    dfq = df.astype(object)
    dfq["D"] = [Q(100.0, "mm"), Q(20.0, "cm")]
    np.testing.assert_allclose(g.evaluate(dfq).to_numpy(), out.to_numpy(), rtol=1e-12)


def test_array_quantity_vectorised():
    g = groups()["mu"]
    data = {
        "mu": Q(np.array([1.0, 2.0, 4.0]), "mPa*s"),
        "rho": 1000.0,
        "V": 1.0,
        "D": Q(np.array([10.0, 20.0, 40.0]), "mm"),
    }
    np.testing.assert_allclose(g.evaluate(data), [1e-4, 1e-4, 1e-4], rtol=1e-12)


def test_wrong_dimension_and_missing_data():
    g = groups()["mu"]
    with pytest.raises(DimensionError, match="'D'"):
        g.evaluate({"mu": 1e-3, "rho": 1000.0, "V": 2.0, "D": Q(1.0, "s")})
    with pytest.raises(PidimError, match="'D'"):
        g.evaluate({"mu": 1e-3, "rho": 1000.0, "V": 2.0})


def test_absolute_temperature_group_celsius_vs_kelvin():
    # beta * T: thermal expansion coefficient times an absolute temperature
    (g,) = pi_groups([Variable("beta", "1/K"), Variable("T", "K")], repeating="T")
    k = g.evaluate({"beta": Q(3.4e-3, "1/K"), "T": Q(293.15, "K")})
    c = g.evaluate({"beta": Q(3.4e-3, "1/K"), "T": Q(20.0, "degC")})
    assert c == pytest.approx(k, rel=1e-12)
    assert k == pytest.approx(3.4e-3 * 293.15, rel=1e-12)
    # a naive magnitude-only use of degC would be off by a factor ~15
    assert abs(c - 3.4e-3 * 20.0) > 0.5


def test_temperature_difference_group():
    # beta * dT: a temperature *difference*, declared with delta_degC
    (g,) = pi_groups([Variable("beta", "1/K"), Variable("dT", "delta_degC")], repeating="dT")
    a = g.evaluate({"beta": 2e-3, "dT": Q(10.0, "delta_degC")})
    b = g.evaluate({"beta": 2e-3, "dT": Q(10.0, "K")})
    assert a == pytest.approx(b) == pytest.approx(0.02)
    with pytest.raises(DimensionError, match="difference"):
        g.evaluate({"beta": 2e-3, "dT": Q(10.0, "degC")})


def test_to_si_helpers():
    assert float(pidim.to_si(Q(20, "degC"))) == pytest.approx(293.15)
    assert float(pidim.to_si(Q(5, "percent"))) == pytest.approx(0.05)
    np.testing.assert_allclose(pidim.to_si(pd.Series([Q(1, "km"), Q(2, "m")])), [1000.0, 2.0])
