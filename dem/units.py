"""Unit handling at the engine's boundary: SI floats or pint quantities in, SI floats out."""

import math

import pint

from .errors import DemInputError

ureg = pint.get_application_registry()


def to_si(value, unit, name):
    """Return ``value`` in the SI unit ``unit`` (e.g. ``"Pa"``) as a float.

    Plain numbers are taken as already in SI. A pint quantity is converted; one with the wrong
    dimension raises :class:`DemInputError` naming the parameter. Booleans, strings and other
    non-numbers are refused.
    """
    if isinstance(value, pint.Quantity):
        try:
            return float(value.to(unit).magnitude)
        except pint.DimensionalityError:
            raise DemInputError(
                f"{name}: expected a quantity in {unit or 'dimensionless'} "
                f"({ureg.Unit(unit).dimensionality}), got {value.units} "
                f"({value.dimensionality})"
            ) from None
        except (TypeError, ValueError):
            raise DemInputError(
                f"{name}: expected a single number in {unit or 'dimensionless'}, got {value!r}"
            ) from None
    if isinstance(value, (bool, str, bytes)) or value is None:
        raise DemInputError(
            f"{name}: expected a number in {unit or 'dimensionless'}, got {value!r}"
        )
    try:
        return float(value)
    except (TypeError, ValueError):
        raise DemInputError(
            f"{name}: expected a number in {unit or 'dimensionless'}, got {value!r}"
        ) from None


def range_text(
    name: str,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> str:
    """The allowed range as text, e.g. ``"0 < nu < 0.5"`` or ``"0 <= mu_s"`` (the form
    :func:`check_range` names in its message); a ``None`` bound is left out."""
    lo = "" if low is None else f"{low} {'<' if low_open else '<='} "
    hi = "" if high is None else f" {'<' if high_open else '<='} {high}"
    return f"{lo}{name}{hi}"


def check_range(
    value,
    name: str,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    finite: bool = True,
):
    """Raise :class:`DemInputError` unless ``low (<|<=) value (<|<=) high``; return value.

    NaN always fails. With ``finite`` (the default) so do +-inf, even where a bound is
    ``None``; pass ``finite=False`` where infinity is a meaningful value (e.g. "no limit").
    Non-numbers (strings, booleans, None) fail with a message naming ``name``.
    """
    if isinstance(value, (bool, str, bytes)) or value is None:
        raise DemInputError(f"{name} = {value!r} is not a number")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise DemInputError(f"{name} = {value!r} is not a number") from None
    shown = repr(value) if type(value) in (int, float) else repr(x)
    if finite and not math.isfinite(x):
        raise DemInputError(f"{name} = {shown} is not finite: give a finite number")
    ok = x == x  # NaN fails
    if low is not None:
        ok = ok and (x > low if low_open else x >= low)
    if high is not None:
        ok = ok and (x < high if high_open else x <= high)
    if not ok:
        raise DemInputError(
            f"{name} = {shown} is out of range: allowed "
            f"{range_text(name, low, high, low_open, high_open)}"
        )
    return value
