"""The shared pint registry, exact exponents and the :class:`Dimension` type.

All of pidim uses one registry, :data:`ureg`, which is also installed as
pint's application registry, so ``pint.Quantity(...)`` and
``pidim.ureg.Quantity(...)`` are interchangeable.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from fractions import Fraction
from numbers import Integral

import pint
import sympy

__all__ = ["ureg", "CANONICAL_DIMENSIONS", "to_rational", "Dimension", "dimension_of"]

ureg = pint.UnitRegistry()
pint.set_application_registry(ureg)

#: Base dimensions in pidim's canonical order (rows of the dimensional matrix).
#: Any other pint base dimension is placed after these, alphabetically.
CANONICAL_DIMENSIONS = (
    "[mass]",
    "[length]",
    "[time]",
    "[temperature]",
    "[current]",
    "[substance]",
    "[luminosity]",
)


def dimension_sort_key(name: str) -> tuple[int, str]:
    """Sort key putting base dimensions in the canonical order."""
    try:
        return (CANONICAL_DIMENSIONS.index(name), "")
    except ValueError:
        return (len(CANONICAL_DIMENSIONS), name)


def to_rational(x) -> sympy.Rational:
    """Convert an exponent to an exact sympy ``Rational``.

    Integers, :class:`fractions.Fraction`, sympy rationals and strings such as
    ``"-5/2"`` or ``"0.25"`` convert exactly.  Floats (as pint stores
    fractional exponents) are mapped to the simplest fraction with a
    denominator of at most 10**6 that equals them to 1e-12; otherwise their
    exact decimal value is used.

    Raises:
        ValueError: if ``x`` is not a finite real number.
    """
    if isinstance(x, sympy.Rational):
        return x
    if isinstance(x, bool):
        raise ValueError(f"not a number: {x!r}")
    if isinstance(x, Integral):
        return sympy.Integer(int(x))
    if isinstance(x, Fraction):
        return sympy.Rational(x.numerator, x.denominator)
    if isinstance(x, str):
        try:
            value = sympy.Rational(x.strip())
        except (TypeError, ValueError, SyntaxError) as exc:
            raise ValueError(f"not a rational number: {x!r}") from exc
        return value
    if isinstance(x, sympy.Basic):
        if not x.is_number or not x.is_real:
            raise ValueError(f"not a real number: {x}")
        if x.is_Rational:
            return x
        x = float(x)
    try:
        f = float(x)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"not a number: {x!r}") from exc
    if not math.isfinite(f):
        raise ValueError(f"not a finite number: {x!r}")
    if f.is_integer():
        return sympy.Integer(int(f))
    approx = Fraction(f).limit_denominator(10**6)
    if abs(float(approx) - f) <= 1e-12 * max(1.0, abs(f)):
        return sympy.Rational(approx.numerator, approx.denominator)
    return sympy.Rational(repr(f))


def _format_exponent(e: sympy.Rational) -> str:
    return str(e)


class Dimension(Mapping):
    """An exact physical dimension: base dimension name -> ``Rational`` exponent.

    Base dimensions use pint's names (``"[mass]"``, ``"[length]"``,
    ``"[time]"``, ``"[temperature]"``, ``"[current]"``, ``"[substance]"``,
    ``"[luminosity]"``).  Zero exponents are dropped, so an empty dimension is
    dimensionless.  Iteration follows :data:`CANONICAL_DIMENSIONS`.

    ``str(Dimension)`` gives ``"[length]^-3 [time]^3"`` (exponents as exact
    rationals, e.g. ``"[length]^1/2 [time]^-3/2"``) or ``"dimensionless"``.

    Dimensions multiply, divide and take rational powers::

        Dimension({"[length]": 1}) / Dimension({"[time]": 1})
    """

    __slots__ = ("_items",)

    def __init__(self, exponents: Mapping | None = None):
        items = {}
        for key, value in (exponents or {}).items():
            key = str(key)
            if not (key.startswith("[") and key.endswith("]")):
                key = f"[{key}]"
            e = to_rational(value)
            if e != 0:
                items[key] = items.get(key, sympy.Integer(0)) + e
        ordered = sorted(items, key=dimension_sort_key)
        self._items = tuple((k, items[k]) for k in ordered if items[k] != 0)

    @classmethod
    def from_pint(cls, dimensionality) -> Dimension:
        """Build from a pint dimensionality (``UnitsContainer``) or unit/quantity."""
        if hasattr(dimensionality, "dimensionality"):
            dimensionality = dimensionality.dimensionality
        return cls(dict(dimensionality))

    def __getitem__(self, key):
        for k, v in self._items:
            if k == key:
                return v
        raise KeyError(key)

    def __iter__(self):
        return (k for k, _ in self._items)

    def __len__(self):
        return len(self._items)

    def __eq__(self, other):
        if isinstance(other, Dimension):
            return self._items == other._items
        if isinstance(other, Mapping):
            return self == Dimension(other)
        return NotImplemented

    def __hash__(self):
        return hash(self._items)

    def __mul__(self, other: Dimension) -> Dimension:
        merged = dict(self._items)
        for k, v in other.items():
            merged[k] = merged.get(k, 0) + v
        return Dimension(merged)

    def __truediv__(self, other: Dimension) -> Dimension:
        return self * other**-1

    def __pow__(self, power) -> Dimension:
        p = to_rational(power)
        return Dimension({k: v * p for k, v in self._items})

    @property
    def is_dimensionless(self) -> bool:
        """True when every exponent is zero."""
        return not self._items

    def __str__(self):
        if not self._items:
            return "dimensionless"
        return " ".join(f"{k}^{_format_exponent(v)}" for k, v in self._items)

    def __repr__(self):
        return f"Dimension('{self}')"


def dimension_of(unit) -> Dimension:
    """Exact :class:`Dimension` of a pint unit, quantity or unit string."""
    if isinstance(unit, str):
        unit = ureg.parse_expression(unit) if unit.strip() else ureg.dimensionless
    if isinstance(unit, (int, float)):
        return Dimension()
    return Dimension.from_pint(unit.dimensionality)
