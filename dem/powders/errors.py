"""The error of the powder data: a subclass of :class:`dem.errors.DemInputError`."""

from ..errors import DemInputError


class PowderDataError(DemInputError):
    """A powder data file is missing, malformed, has a wrong unit or an out-of-range value."""
