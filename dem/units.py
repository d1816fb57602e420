"""Unit handling at the engine's boundary: SI floats or pint quantities in, SI floats out."""

import pint

from .errors import DemInputError

ureg = pint.get_application_registry()


def to_si(value, unit, name):
    """Return ``value`` in the SI unit ``unit`` (e.g. ``"Pa"``) as a float.

    Plain numbers are taken as already in SI. A pint quantity is converted; one with the wrong
    dimension raises :class:`DemInputError` naming the parameter.
    """
    if isinstance(value, pint.Quantity):
        try:
            return float(value.to(unit).magnitude)
        except pint.DimensionalityError:
            raise DemInputError(
                f"{name}: expected a quantity in {unit} ({ureg.Unit(unit).dimensionality}), "
                f"got {value.units} ({value.dimensionality})") from None
    try:
        return float(value)
    except (TypeError, ValueError):
        raise DemInputError(f"{name}: expected a number in {unit}, got {value!r}") from None


def check_range(value, name, low=None, high=None, low_open=False, high_open=False):
    """Raise :class:`DemInputError` unless ``low (<|<=) value (<|<=) high``; return value."""
    ok = value == value  # NaN fails
    if low is not None:
        ok = ok and (value > low if low_open else value >= low)
    if high is not None:
        ok = ok and (value < high if high_open else value <= high)
    if not ok:
        lo = "" if low is None else f"{low} {'<' if low_open else '<='} "
        hi = "" if high is None else f" {'<' if high_open else '<='} {high}"
        raise DemInputError(f"{name} = {value!r} is out of range: allowed {lo}{name}{hi}")
    return value
