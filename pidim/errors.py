"""Exceptions raised by :mod:`pidim`.

Every exception is a subclass of :class:`PidimError`, itself a subclass of
:class:`ValueError`, so ``except ValueError`` catches all of them.
"""

from __future__ import annotations

__all__ = [
    "PidimError",
    "VariableError",
    "DimensionError",
    "RepeatingSetError",
    "ExpressionError",
    "BasisError",
]


class PidimError(ValueError):
    """Base class of all errors raised by pidim."""


class VariableError(PidimError):
    """A variable is malformed: bad name, unknown unit, duplicate name."""


class DimensionError(PidimError):
    """A product of powers that should be dimensionless is not.

    The message prints the residual dimension, e.g. ``[length]^-3 [time]^3``;
    the residual itself is in the :attr:`residual` attribute (a
    :class:`~pidim.Dimension`, or ``None`` when not applicable).
    """

    def __init__(self, message: str, residual=None):
        super().__init__(message)
        self.residual = residual


class RepeatingSetError(PidimError):
    """A proposed set of repeating variables is invalid (dependent or not spanning)."""


class ExpressionError(PidimError):
    """An expression is not a product of powers of known variables."""


class BasisError(PidimError):
    """A set of Π groups is not complete, not independent, or not a valid basis."""
