"""Completeness checks and changes of basis between sets of Π groups."""

from __future__ import annotations

from collections.abc import Mapping

import sympy

from ._linalg import rank, solve, to_fraction_rows
from .check import as_group
from .errors import BasisError
from .matrix import DimensionalMatrix
from .variables import as_variables

__all__ = ["check_complete", "change_basis"]


def _as_groups(groups, variables, prefix):
    """Normalise a list/mapping of products into named PiGroups."""
    if isinstance(groups, Mapping):
        items = list(groups.items())
    else:
        items = [(getattr(g, "name", None), g) for g in groups]
    out = []
    for i, (name, g) in enumerate(items):
        out.append(as_group(g, variables, name=name or f"{prefix}{i + 1}"))
    return out


def _matrix(groups, names):
    """Exponent matrix: rows = variable names, columns = groups (Fractions)."""
    return to_fraction_rows([[g.exponents.get(n, 0) for g in groups] for n in names])


def _names_of(groups):
    names = []
    for g in groups:
        names.extend(n for n in g.exponents if n not in names)
    return names


def check_complete(groups, variables) -> None:
    """Verify that ``groups`` is a complete, independent set of Π groups.

    Complete means ``n - rank`` groups for the ``n`` variables; independent
    means the exponent matrix has full rank; every group must be
    dimensionless.

    Args:
        groups: list (or mapping name -> product) of PiGroups, dicts or strings.
        variables: anything :func:`~pidim.as_variables` accepts.

    Raises:
        BasisError: naming the groups that are not dimensionless, or giving the
            expected and actual counts, or reporting dependence.
    """
    pool = as_variables(variables)
    gs = _as_groups(groups, pool, "G")
    bad = [f"{g.name} ({g.residual})" for g in gs if not g.is_dimensionless]
    if bad:
        raise BasisError(f"not dimensionless: {', '.join(bad)}")
    expected = DimensionalMatrix(pool).n_groups
    if len(gs) != expected:
        raise BasisError(f"incomplete set: {len(gs)} groups given, n - rank = {expected} needed")
    names = [v.name for v in pool]
    r = rank(_matrix(gs, names)) if gs else 0
    if r < len(gs):
        raise BasisError(f"groups are not independent: exponent matrix has rank {r} < {len(gs)}")


def change_basis(new, old, variables=None) -> dict[str, dict[str, sympy.Rational]]:
    """Express each group of ``new`` as a product of powers of the groups of ``old``.

    Args:
        new: groups to express (list or mapping of PiGroups, dicts, strings).
        old: the basis, independent groups (same forms).
        variables: needed when groups are given as dicts or strings.

    Returns:
        ``{new_name: {old_name: exponent}}`` with exact rational exponents
        (zeros omitted), so ``new = prod(old_i ** exponent_i)``.

    Raises:
        BasisError: if ``old`` is dependent or some new group is not a product
            of powers of ``old`` (the group is named).
    """
    olds = _as_groups(old, variables, "A")
    news = _as_groups(new, variables, "B")
    names = _names_of(olds + news)
    a = _matrix(olds, names)
    if olds and rank(a) < len(olds):
        raise BasisError("the old groups are not independent")
    result = {}
    for g in news:
        b = _matrix([g], names)
        x = solve(a, b) if olds else ([] if not g.exponents else None)
        if x is None:
            raise BasisError(f"group {g.name} is not a product of powers of the old groups")
        result[g.name] = {
            o.name: sympy.Rational(row[0].numerator, row[0].denominator)
            for o, row in zip(olds, x)
            if row[0] != 0
        }
    return result
