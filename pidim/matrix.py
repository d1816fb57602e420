"""The dimensional matrix: exact exponents of base dimensions per variable."""

from __future__ import annotations

from functools import cached_property

import sympy

from ._linalg import rank as _rank
from ._linalg import to_fraction_rows
from .units import dimension_sort_key
from .variables import as_variables

__all__ = ["DimensionalMatrix", "dimensional_matrix"]


class DimensionalMatrix:
    """Dimensional matrix of a set of variables.

    Rows are the base dimensions present, in the canonical order
    (mass, length, time, temperature, current, substance, luminosity, then any
    other pint dimension alphabetically); columns are the variables in the
    order given.  Entries are exact sympy rationals.

    Args:
        variables: anything :func:`~pidim.as_variables` accepts.
    """

    def __init__(self, variables):
        self.variables = as_variables(variables)
        dims = set()
        for v in self.variables:
            dims.update(v.dimension)
        #: Base dimensions present (row labels), canonical order.
        self.dimensions = tuple(sorted(dims, key=dimension_sort_key))
        #: Variable names (column labels), in the order given.
        self.names = tuple(v.name for v in self.variables)
        #: The exact matrix (``sympy.Matrix``).
        self.matrix = sympy.Matrix(
            len(self.dimensions),
            len(self.variables),
            lambda i, j: self.variables[j].dimension.get(self.dimensions[i], sympy.Integer(0)),
        )

    @cached_property
    def rows(self):
        """The matrix as lists of :class:`fractions.Fraction` (internal use)."""
        return to_fraction_rows(self.matrix.tolist())

    @cached_property
    def rank(self) -> int:
        """Exact rank of the matrix (number of independent dimensions)."""
        return _rank(self.rows) if self.dimensions else 0

    @property
    def n_groups(self) -> int:
        """Number of independent Π groups, ``n - rank`` (Buckingham)."""
        return len(self.variables) - self.rank

    def column(self, name: str) -> sympy.Matrix:
        """Column of one variable."""
        return self.matrix[:, self.names.index(name)]

    def __str__(self):
        width = max([len(d) for d in self.dimensions] + [9])
        cols = [max(len(n), 4) for n in self.names]
        head = " " * width + "  " + "  ".join(n.rjust(w) for n, w in zip(self.names, cols))
        lines = [head.rstrip()]
        for i, d in enumerate(self.dimensions):
            cells = "  ".join(str(self.matrix[i, j]).rjust(w) for j, w in enumerate(cols))
            lines.append(d.ljust(width) + "  " + cells)
        return "\n".join(lines)

    def __repr__(self):
        return (
            f"DimensionalMatrix(names={self.names}, dimensions={self.dimensions}, rank={self.rank})"
        )


def dimensional_matrix(variables) -> DimensionalMatrix:
    """Build the :class:`DimensionalMatrix` of ``variables``."""
    return DimensionalMatrix(variables)
