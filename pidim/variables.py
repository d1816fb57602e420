"""Physical variables: a name, a pint unit and an optional description."""

from __future__ import annotations

import io
import keyword
import math
import tokenize
from collections.abc import Iterable, Mapping
from fractions import Fraction

import pint
import sympy

from .errors import VariableError
from .units import Dimension, ureg

__all__ = ["Variable", "as_variables", "parse_unit", "parse_variable_spec", "canonical_order"]


def _check_name(name) -> str:
    if not isinstance(name, str) or not name.isidentifier() or keyword.iskeyword(name):
        raise VariableError(
            f"invalid variable name {name!r}: use a Python identifier such as 'rho_s'"
        )
    return name


#: Longest unit text accepted (characters).
MAX_UNIT_LENGTH = 200
#: Largest magnitude of an exponent in a unit text.
MAX_UNIT_EXPONENT = 1000


def _check_unit_text(text: str, where: str) -> None:
    """Refuse unit texts that pint would take very long to evaluate (``m**(9**9**9)``):
    every exponent must be a plain number (``2``, ``-1``, ``0.5``, ``(1/2)``, ``(-5/2)``)
    of magnitude at most :data:`MAX_UNIT_EXPONENT`."""
    if len(text) > MAX_UNIT_LENGTH:
        raise VariableError(
            f"unit text{where} is {len(text)} characters long: at most "
            f"{MAX_UNIT_LENGTH} are accepted"
        )
    try:
        toks = [
            t
            for t in tokenize.generate_tokens(io.StringIO(text).readline)
            if t.type
            not in (
                tokenize.NEWLINE,
                tokenize.NL,
                tokenize.ENDMARKER,
                tokenize.INDENT,
                tokenize.DEDENT,
            )
        ]
    except (tokenize.TokenError, SyntaxError):
        return  # pint reports malformed text itself
    strings = [t.string for t in toks]

    def number(k):
        sign = 1
        if k < len(strings) and strings[k] in "+-" and strings[k]:
            sign = -1 if strings[k] == "-" else 1
            k += 1
        if k < len(toks) and toks[k].type == tokenize.NUMBER:
            try:
                return sign * Fraction(strings[k]), k + 1
            except (ValueError, ZeroDivisionError, OverflowError):
                return None, k
        return None, k

    for i, t in enumerate(strings):
        if t not in ("**", "^"):
            continue
        k = i + 1
        paren = k < len(strings) and strings[k] == "("
        k += paren
        value, k = number(k)
        if value is not None and paren and k < len(strings) and strings[k] == "/":
            den, k = number(k + 1)
            value = None if not den else value / den
        if value is not None and paren:
            value = value if k < len(strings) and strings[k] == ")" else None
        if value is None:
            raise VariableError(
                f"unit {text!r}{where}: an exponent must be a plain number such as 2, -1, "
                "0.5 or (1/2)"
            )
        if abs(value) > MAX_UNIT_EXPONENT:
            digits = len(str(int(abs(value))))
            shown = value if len(str(value)) <= 20 else f"of {digits} digits"
            raise VariableError(
                f"unit {text!r}{where}: exponent {shown} is too "
                f"large (allowed |exponent| <= {MAX_UNIT_EXPONENT})"
            )


def parse_unit(unit, name: str | None = None):
    """Turn a unit specification into ``(pint.Unit, pint.Quantity or None)``.

    ``unit`` may be a string (``"J/m^2"``, ``"9.81 m/s^2"``, ``"dimensionless"``,
    ``""`` or ``"1"``), a pint ``Unit`` or a pint ``Quantity`` (its magnitude is
    kept as the second item, its unit as the first), from :data:`pidim.ureg`
    or from another registry.

    Raises:
        VariableError: if the unit is unknown or malformed; the message names
            the unit and, when given, the variable.
    """
    where = f" for variable '{name}'" if name else ""
    if unit is None:
        unit = ""
    if isinstance(unit, str):
        text = unit.strip()
        if text in ("", "1", "-"):
            return ureg.dimensionless, None
        _check_unit_text(text, where)
        try:
            parsed = ureg.parse_expression(text)
        except pint.errors.UndefinedUnitError as exc:
            raise VariableError(f"unknown unit {text!r}{where}: {_one_line(exc)}") from None
        except Exception as exc:  # pint raises assorted parser errors
            raise VariableError(f"malformed unit {text!r}{where}: {_one_line(exc)}") from None
        if not hasattr(parsed, "units"):
            _check_magnitude(parsed, text, where)
            return ureg.dimensionless, None
        _check_magnitude(parsed.magnitude, text, where)
        quantity = parsed if parsed.magnitude != 1 else None
        return parsed.units, quantity
    if isinstance(unit, (int, float)) and not isinstance(unit, bool):
        return ureg.dimensionless, None
    if hasattr(unit, "units") and hasattr(unit, "magnitude"):
        units, quantity = unit.units, unit
        _check_magnitude(unit.magnitude, str(unit), where)
    elif hasattr(unit, "dimensionality"):
        units, quantity = unit, None
    else:
        raise VariableError(f"not a unit{where}: {unit!r}")
    if getattr(units, "_REGISTRY", ureg) is not ureg:
        try:  # bring units of a foreign registry into pidim's registry
            units = ureg.parse_units(str(units))
        except Exception:  # keep foreign units; only their dimensionality is used
            pass
    return units, quantity


def _one_line(exc) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _check_magnitude(value, text, where):
    try:
        finite = math.isfinite(float(value))
    except (TypeError, ValueError):
        return  # an array magnitude or a non-number: kept as given
    if not finite:
        raise VariableError(f"unit {text!r}{where} has a non-finite magnitude {value!r}")


class Variable:
    """A physical variable of a dimensional analysis.

    Args:
        name: a Python identifier, used as the sympy symbol (``"rho_s"``).
        unit: a pint unit or quantity, or a unit string such as ``"J/m^2"``;
            ``"dimensionless"``, ``""`` and ``"1"`` mean dimensionless.  Any
            pint dimension counts (mass, length, time, temperature, current,
            amount of substance, luminosity).  A temperature *difference*
            should use ``"delta_degC"`` or ``"K"``.
        description: free text shown in tables.

    Raises:
        VariableError: on an invalid name or an unknown unit.

    A dimensionless variable is its own Π group.  The exact dimension is in
    :attr:`dimension`.
    """

    __slots__ = ("name", "units", "quantity", "description", "dimension")

    def __init__(self, name: str, unit="dimensionless", description: str = ""):
        self.name = _check_name(name)
        self.units, self.quantity = parse_unit(unit, name)
        self.description = str(description)
        try:
            self.dimension = Dimension.from_pint(self.units.dimensionality)
        except ValueError as exc:  # a non-finite exponent of a unit built elsewhere
            raise VariableError(f"unit {self.units} of variable '{name}': {exc}") from None

    @property
    def is_dimensionless(self) -> bool:
        """True when the variable has no physical dimension."""
        return self.dimension.is_dimensionless

    @property
    def is_temperature_difference(self) -> bool:
        """True when the unit is a pint ``delta_`` temperature unit."""
        return "delta_" in str(self.units)

    @property
    def symbol(self) -> sympy.Symbol:
        """The positive sympy symbol named after the variable."""
        return sympy.Symbol(self.name, positive=True)

    @property
    def unit_string(self) -> str:
        """Compact unit text, e.g. ``"J/m^2"`` (``"1"`` if dimensionless)."""
        text = f"{self.units:~C}".replace("**", "^")
        return text if text else "1"

    def _key(self):
        return (self.name, str(self.units), self.description)

    def __eq__(self, other):
        if not isinstance(other, Variable):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self):
        return hash(self._key())

    def __repr__(self):
        desc = f", {self.description!r}" if self.description else ""
        return f"Variable({self.name!r}, {str(self.units)!r}{desc})"


def parse_variable_spec(spec: str) -> Variable:
    """Parse ``"name=unit"`` (as on the command line) into a :class:`Variable`.

    Raises:
        VariableError: when the text has no ``=``, nothing after it (write
            ``name=1`` for a dimensionless variable), an invalid name or an
            unknown unit; the message quotes the offending argument.
    """
    name, sep, unit = spec.partition("=")
    name = name.strip()
    if not sep or not name:
        raise VariableError(f"malformed variable {spec!r}: expected name=unit, e.g. rho=kg/m^3")
    try:
        _check_name(name)
    except VariableError:
        raise VariableError(f"invalid variable name {name!r} in {spec!r}") from None
    if not unit.strip():
        raise VariableError(
            f"variable {spec!r} has no unit after '=': write e.g. {name}=m/s, or "
            f"{name}=1 for a dimensionless variable"
        )
    return Variable(name, unit)


def as_variables(variables) -> tuple[Variable, ...]:
    """Normalise many ways of giving variables into a tuple of :class:`Variable`.

    Accepted: an iterable of :class:`Variable`, of ``"name=unit"`` strings or
    of ``(name, unit[, description])`` tuples, or a mapping ``name -> unit``
    (or ``name -> Variable``).  Order is kept.

    Raises:
        VariableError: on duplicate names or malformed entries.
    """
    if isinstance(variables, Variable):
        variables = [variables]
    if isinstance(variables, Mapping):
        items = []
        for name, unit in variables.items():
            if isinstance(unit, Variable):
                if unit.name != name:
                    raise VariableError(f"key {name!r} does not match variable {unit.name!r}")
                items.append(unit)
            else:
                items.append(Variable(name, unit))
    elif isinstance(variables, str):
        raise VariableError("give variables as a list or mapping, not a single string")
    elif isinstance(variables, Iterable):
        items = []
        for item in variables:
            if isinstance(item, Variable):
                items.append(item)
            elif isinstance(item, str):
                items.append(parse_variable_spec(item))
            elif isinstance(item, tuple) and 1 <= len(item) <= 3:
                items.append(Variable(*item))
            else:
                raise VariableError(f"cannot make a variable of {item!r}")
    else:
        raise VariableError(f"cannot make variables of {variables!r}")
    seen = set()
    for v in items:
        if v.name in seen:
            raise VariableError(f"duplicate variable name {v.name!r}")
        seen.add(v.name)
    return tuple(items)


def name_sort_key(name: str) -> tuple[str, str]:
    """Canonical name order: case-insensitive, ties broken by code point."""
    return (name.casefold(), name)


def canonical_order(variables) -> tuple[Variable, ...]:
    """Variables sorted by :func:`name_sort_key` (independent of input order)."""
    return tuple(sorted(as_variables(variables), key=lambda v: name_sort_key(v.name)))
