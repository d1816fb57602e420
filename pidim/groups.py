"""Π groups (Buckingham): the :class:`PiGroup` type and :func:`pi_groups`.

Rule for choosing repeating variables when none are given: variables are
sorted by name (case-insensitive, ties by code point), dimensionless
variables and the ones to ``isolate`` are skipped, and the first valid
repeating set in lexicographic order of that sorting is taken.  This is
computed greedily: walk the sorted names and keep a variable when it raises
the rank.  The result does not depend on the order the variables are given.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping
from math import lcm
from numbers import Integral

import numpy as np
import sympy

from ._linalg import columns, rank, rref, solve
from .data import to_si
from .errors import PidimError, RepeatingSetError
from .matrix import DimensionalMatrix
from .units import Dimension, to_rational
from .variables import Variable, as_variables, name_sort_key

__all__ = ["PiGroup", "pi_groups", "repeating_sets", "default_repeating"]


def _format_exponents(exponents: Mapping) -> str:
    return " ".join(f"{n}^{e}" for n, e in exponents.items()) or "1"


class PiGroup:
    """A product of powers of variables, ``prod(v_i ** e_i)``, with exact exponents.

    Args:
        exponents: mapping variable name -> exponent (int, ``Fraction``, sympy
            ``Rational`` or a string like ``"-1/2"``); zeros are dropped, order
            is kept.
        variables: the variables (anything :func:`~pidim.as_variables`
            accepts); every name in ``exponents`` must be among them.
        name: label, e.g. ``"Pi_1"``.
        repeating: names of the repeating variables the group was built from,
            if any.

    Groups from :func:`~pidim.pi_groups` are normalised: their non-repeating
    variable (:attr:`leading`) has exponent 1 and the other exponents are
    exact rationals.  :meth:`integer` gives the integer-cleared form.
    Two groups compare equal when their exponents are equal (names ignored).
    """

    def __init__(
        self,
        exponents: Mapping,
        variables,
        name: str | None = None,
        repeating: Iterable[str] | None = None,
    ):
        pool = {v.name: v for v in as_variables(variables)}
        exps = {}
        for key, value in exponents.items():
            key = key.name if isinstance(key, (Variable, sympy.Symbol)) else str(key)
            if key not in pool:
                raise PidimError(f"group uses unknown variable {key!r}")
            try:
                e = to_rational(value)
            except ValueError as exc:
                raise PidimError(f"exponent of {key!r}: {exc}") from None
            if e != 0:
                exps[key] = exps.get(key, sympy.Integer(0)) + e
        self._exponents = {k: e for k, e in exps.items() if e != 0}
        self._variables = {k: pool[k] for k in self._exponents}
        self.name = name
        self.repeating = tuple(repeating) if repeating is not None else None

    # --- basic views -------------------------------------------------------
    @property
    def exponents(self) -> dict[str, sympy.Rational]:
        """Mapping variable name -> exact ``Rational`` exponent (a copy)."""
        return dict(self._exponents)

    @property
    def variables(self) -> dict[str, Variable]:
        """The variables that appear in the group, by name."""
        return dict(self._variables)

    @property
    def leading(self) -> str | None:
        """The non-repeating variable (exponent 1), when built by ``pi_groups``."""
        if self.repeating is None:
            return None
        others = [n for n in self._exponents if n not in self.repeating]
        return others[0] if len(others) == 1 else None

    @property
    def expr(self) -> sympy.Expr:
        """The group as a sympy expression of positive symbols."""
        return sympy.Mul(*[sympy.Symbol(n, positive=True) ** e for n, e in self._exponents.items()])

    @property
    def residual(self) -> Dimension:
        """Dimension of the product; empty (dimensionless) for a true Π group."""
        result = Dimension()
        for n, e in self._exponents.items():
            result = result * self._variables[n].dimension ** e
        return result

    @property
    def is_dimensionless(self) -> bool:
        """True when :attr:`residual` is dimensionless."""
        return self.residual.is_dimensionless

    def vector(self, names: Iterable[str]) -> list[sympy.Rational]:
        """Exponents in the order of ``names`` (zero where absent)."""
        return [self._exponents.get(n, sympy.Integer(0)) for n in names]

    # --- forms ---------------------------------------------------------------
    def integer(self) -> PiGroup:
        """Integer-cleared form: exponents times the LCM of their denominators.

        Still a valid group (a power of this one); the leading variable then
        has exponent equal to that LCM.
        """
        factor = lcm(*[int(e.q) for e in self._exponents.values()]) if self._exponents else 1
        return self._scaled(factor, self.name)

    def _scaled(self, factor, name):
        exps = {n: e * factor for n, e in self._exponents.items()}
        return PiGroup(exps, self._variables.values(), name=name, repeating=self.repeating)

    def __pow__(self, power) -> PiGroup:
        return self._scaled(to_rational(power), None)

    def __mul__(self, other: PiGroup) -> PiGroup:
        if not isinstance(other, PiGroup):
            return NotImplemented
        exps = dict(self._exponents)
        for n, e in other._exponents.items():
            exps[n] = exps.get(n, 0) + e
        pool = {**self._variables, **other._variables}
        return PiGroup(exps, pool.values())

    def __truediv__(self, other: PiGroup) -> PiGroup:
        if not isinstance(other, PiGroup):
            return NotImplemented
        return self * other**-1

    def exponent_string(self) -> str:
        """Exponents as text, e.g. ``"T^1 g^1/2 L^-1/2"``."""
        return _format_exponents(self._exponents)

    def pretty(self) -> str:
        """Unicode pretty-printed expression (sympy ``pretty``)."""
        return sympy.pretty(self.expr, use_unicode=True)

    def latex(self) -> str:
        """LaTeX of the expression, preceded by ``name =`` when the group is named."""
        body = sympy.latex(self.expr)
        if self.name:
            return f"{sympy.latex(sympy.Symbol(self.name))} = {body}"
        return body

    def __str__(self):
        return f"{self.name} = {self.expr}" if self.name else str(self.expr)

    def __repr__(self):
        return f"PiGroup({self.name!r}, {self.exponent_string()!r})"

    def __eq__(self, other):
        if not isinstance(other, PiGroup):
            return NotImplemented
        return self._exponents == other._exponents

    def __hash__(self):
        return hash(frozenset(self._exponents.items()))

    # --- numbers -------------------------------------------------------------
    def evaluate(self, data):
        """Value of the group for the given data (vectorised).

        Args:
            data: a mapping name -> values or a pandas ``DataFrame``.  Values
                are pint quantities (converted to SI base units first; degC
                becomes kelvin), plain floats or arrays (taken as SI), or
                columns holding pint quantities.

        Returns:
            A float numpy array (0-d for scalar data); a pandas ``Series``
            named after the group when ``data`` is a ``DataFrame``.

        Raises:
            PidimError: when a variable is missing, or when a value would give a
                result that is not a real number (a negative value to a
                fractional power); DimensionError
                when a quantity has the wrong dimension.
        """
        result = np.asarray(1.0)
        for n, e in self._exponents.items():
            try:
                raw = data[n]
            except (KeyError, IndexError, TypeError):
                keys = [str(k) for k in data.keys()] if hasattr(data, "keys") else None
                extra = ""
                if keys is not None:
                    extra = f" (data has {', '.join(keys[:10])}{', ...' if len(keys) > 10 else ''})"
                raise PidimError(f"no data for variable {n!r}{extra}") from None
            value = to_si(raw, self._variables[n])
            _check_power_domain(value, n, e)
            result = result * (value ** int(e) if e.q == 1 else np.power(value, float(e)))
        if hasattr(data, "columns") and hasattr(data, "index"):
            import pandas as pd

            return pd.Series(
                np.broadcast_to(result, (len(data.index),)).copy(), index=data.index, name=self.name
            )
        return result


def _check_power_domain(value, name, e):
    """Refuse negative values under a fractional power (numpy would give a silent NaN)."""
    flat = np.ravel(value)
    if e.q != 1:
        bad = np.flatnonzero(flat < 0)
        if bad.size:
            raise PidimError(
                f"data for {name!r} has a negative value ({flat[bad[0]]!r} at position "
                f"{int(bad[0])}) but its exponent {e} is fractional: the group is not real"
            )


# --- choosing repeating variables -------------------------------------------


def _names(spec) -> list[str]:
    if spec is None:
        return []
    if isinstance(spec, str):
        return [s.strip() for s in spec.split(",") if s.strip()]
    return [s.name if isinstance(s, Variable) else str(s) for s in spec]


class _Analysis:
    """Internal: variables in canonical order with their reduced matrix."""

    def __init__(self, variables):
        self.variables = tuple(sorted(as_variables(variables), key=lambda v: name_sort_key(v.name)))
        self.dm = DimensionalMatrix(self.variables)
        self.names = self.dm.names
        self.index = {n: i for i, n in enumerate(self.names)}
        self.reduced, _ = rref(self.dm.rows)
        self.rank = len(self.reduced)

    def is_dimensionless(self, name):
        return self.variables[self.index[name]].is_dimensionless

    def sub_rank(self, names):
        if not names or not self.reduced:
            return 0
        return rank(columns(self.reduced, [self.index[n] for n in names]))

    def check_names(self, names, what):
        unknown = [n for n in names if n not in self.index]
        if unknown:
            raise RepeatingSetError(f"unknown variable(s) in {what}: {', '.join(unknown)}")


def default_repeating(variables, isolate=()) -> tuple[str, ...]:
    """The default repeating set: first valid set in canonical name order.

    Names are sorted case-insensitively (ties by code point); dimensionless
    variables and those in ``isolate`` are skipped; a variable is kept when it
    raises the rank.  For a matroid this greedy pick is the lexicographically
    first basis, i.e. the first entry of :func:`repeating_sets`.

    Raises:
        RepeatingSetError: if the non-isolated variables cannot span the rank.
    """
    a = variables if isinstance(variables, _Analysis) else _Analysis(variables)
    iso = _names(isolate)
    a.check_names(iso, "isolate")
    chosen: list[str] = []
    for n in a.names:
        if n in iso or a.is_dimensionless(n):
            continue
        if a.sub_rank(chosen + [n]) > len(chosen):
            chosen.append(n)
        if len(chosen) == a.rank:
            break
    if len(chosen) < a.rank:
        raise RepeatingSetError(
            f"cannot isolate {', '.join(iso)}: the other variables span rank "
            f"{len(chosen)} < {a.rank}"
        )
    return tuple(chosen)


def _validate_repeating(a: _Analysis, rep: list[str], iso: list[str]) -> None:
    a.check_names(rep, "repeating set")
    dup = sorted({n for n in rep if rep.count(n) > 1})
    if dup:
        raise RepeatingSetError(f"repeating variable(s) given twice: {', '.join(dup)}")
    both = [n for n in rep if n in iso]
    if both:
        raise RepeatingSetError(f"variable(s) both repeating and isolated: {', '.join(both)}")
    dimless = [n for n in rep if a.is_dimensionless(n)]
    if dimless:
        raise RepeatingSetError(
            f"dimensionless variable(s) cannot be repeating: {', '.join(dimless)}"
        )
    dependent, kept = [], []
    for n in rep:
        if a.sub_rank(kept + [n]) > len(kept):
            kept.append(n)
        else:
            dependent.append(n)
    if dependent:
        raise RepeatingSetError(
            f"repeating variables are not dimensionally independent: {', '.join(dependent)} "
            f"depend(s) on {', '.join(kept) or 'nothing'}"
        )
    if len(kept) < a.rank:
        missing = [
            n
            for n in a.names
            if n not in kept and not a.is_dimensionless(n) and a.sub_rank(kept + [n]) > len(kept)
        ]
        raise RepeatingSetError(
            f"repeating set {', '.join(rep) or '(empty)'} has rank {len(kept)} but the "
            f"dimensional matrix has rank {a.rank}: it does not span the dimensions of "
            f"{', '.join(missing)} (add one of them)"
        )


def pi_groups(variables, repeating=None, *, isolate=(), prefix: str = "Pi_") -> list[PiGroup]:
    """Buckingham Π groups of ``variables``: ``n - rank`` of them, exact exponents.

    Args:
        variables: anything :func:`~pidim.as_variables` accepts.
        repeating: names of the repeating variables (list or ``"E,rho,A"``).
            They must be dimensionally independent and span the rank of the
            dimensional matrix.  ``None`` picks :func:`default_repeating`.
        isolate: names that must appear in exactly one group; they are kept
            out of the repeating set.
        prefix: group names are ``prefix + "1"``, ``prefix + "2"``, ...

    Returns:
        list of :class:`PiGroup`, one per non-repeating variable, ordered by
        that variable's canonical name.  Each non-repeating variable appears in
        exactly one group, with exponent 1; the repeating variables carry exact
        rational exponents (see :meth:`PiGroup.integer` for integers).  A
        dimensionless variable is its own group.  A variable whose dimension
        nobody else shares may appear in no group (e.g. the mass of a
        pendulum).  The result does not depend on the order of ``variables``.

    Raises:
        RepeatingSetError: if ``repeating`` is invalid; the message names the
            offending variables.
    """
    a = _Analysis(variables)
    iso = _names(isolate)
    a.check_names(iso, "isolate")
    if repeating is None:
        rep = list(default_repeating(a, iso))
    else:
        rep = _names(repeating)
        _validate_repeating(a, rep, iso)
    rep_sorted = sorted(rep, key=name_sort_key)
    others = [n for n in a.names if n not in rep]
    square = columns(a.reduced, [a.index[n] for n in rep_sorted])
    rhs = columns(a.reduced, [a.index[n] for n in others])
    sol = solve(square, [[-x for x in row] for row in rhs]) if rep_sorted else [[]]
    groups = []
    for j, n in enumerate(others):
        exps = {n: 1}
        for i, r in enumerate(rep_sorted):
            exps[r] = sol[i][j]
        groups.append(PiGroup(exps, a.variables, name=f"{prefix}{j + 1}", repeating=rep_sorted))
    return groups


def repeating_sets(variables, *, isolate=(), limit: int | None = None) -> list[tuple[str, ...]]:
    """Every valid repeating set, in lexicographic canonical-name order.

    A set is valid when it has ``rank`` dimensionally independent variables
    (dimensionless and ``isolate`` variables excluded).  The count grows
    combinatorially with the number of variables; ``limit`` stops after that
    many sets.

    Returns:
        list of tuples of names, each sorted canonically; the first equals
        :func:`default_repeating`.

    Raises:
        PidimError: if ``limit`` is not ``None`` or an integer >= 1.
    """
    if limit is not None and (
        isinstance(limit, bool) or not isinstance(limit, Integral) or limit < 1
    ):
        raise PidimError(f"limit = {limit!r} must be None or an integer >= 1")
    a = _Analysis(variables)
    iso = _names(isolate)
    a.check_names(iso, "isolate")
    pool = [n for n in a.names if n not in iso and not a.is_dimensionless(n)]
    found = []
    if a.rank == 0:
        return [()]
    for combo in itertools.combinations(pool, a.rank):
        if a.sub_rank(list(combo)) == a.rank:
            found.append(combo)
            if limit is not None and len(found) >= limit:
                break
    return found
