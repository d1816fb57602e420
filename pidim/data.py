"""Conversion of user data (pint quantities, floats, pandas columns) to SI floats."""

from __future__ import annotations

import numpy as np

from .errors import DimensionError, PidimError
from .units import Dimension

__all__ = ["to_si"]


def _is_quantity(value) -> bool:
    return all(hasattr(value, a) for a in ("magnitude", "units", "to_base_units"))


def _is_offset(q) -> bool:
    """True for offset units such as degC (zero does not map to zero kelvin)."""
    try:
        zero = type(q)(0, q.units).to_base_units().magnitude
    except Exception:
        return False
    return bool(np.any(zero != 0))


def _quantity_to_si(q, variable, label):
    if variable is not None:
        got = Dimension.from_pint(q.dimensionality)
        if got != variable.dimension:
            raise DimensionError(
                f"data for {label} has dimension {got}, expected {variable.dimension}"
            )
        if variable.is_temperature_difference and _is_offset(q):
            raise DimensionError(
                f"data for {label} is in the offset unit {q.units}, but the variable is a "
                "temperature difference: give it as delta_degC or K"
            )
    return np.asarray(q.to_base_units().magnitude, dtype=float)


def to_si(value, variable=None):
    """Convert one variable's data to SI base-unit magnitudes (numpy floats).

    Args:
        value: a pint quantity (scalar or array; offset units such as degC are
            converted to kelvin, i.e. taken as absolute temperatures), a float,
            an array of floats (taken as SI already), an array or pandas
            Series whose elements are pint quantities, or a pint-pandas Series.
        variable: the :class:`~pidim.Variable` the data belong to; when given,
            the dimension of quantities is checked against it.

    Returns:
        numpy.ndarray: float array (0-d for scalars) in SI base units.

    Raises:
        DimensionError: if a quantity has the wrong dimension, or an offset
            temperature is given for a temperature-difference variable.
    """
    label = f"'{variable.name}'" if variable is not None else "value"
    array = getattr(value, "array", None)  # pandas Series / Index
    if array is not None and hasattr(array, "quantity"):  # pint-pandas PintArray
        value = array.quantity
    elif hasattr(value, "to_numpy") and not _is_quantity(value):
        value = value.to_numpy()
    if _is_quantity(value):
        return _quantity_to_si(value, variable, label)
    arr = np.asarray(value)
    if arr.dtype == object:
        flat = [
            (_quantity_to_si(x, variable, label) if _is_quantity(x) else np.asarray(x, float))
            for x in arr.ravel()
        ]
        return np.asarray(flat, dtype=float).reshape(arr.shape)
    try:
        return np.asarray(arr, dtype=float)
    except (TypeError, ValueError) as exc:
        raise PidimError(f"data for {label} are not numbers: {exc}") from None
