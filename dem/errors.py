"""Errors raised by the engine. Every message names the cause and the parameter to change."""


class DemInputError(ValueError):
    """An input is out of its allowed range, has the wrong units, or a file is malformed."""


class InstabilityError(RuntimeError):
    """The simulation became unstable; the run stopped before writing a wrong result.

    Attributes
    ----------
    cause : str
        ``"nonfinite"``, ``"overlap"`` or ``"energy"``.
    step : int
        The step at which the violation was detected.
    knob : str
        The parameter to change.
    """

    def __init__(self, message: str, cause: str, step: int, knob: str):
        super().__init__(message)
        self.cause = cause
        self.step = step
        self.knob = knob


class BackendError(RuntimeError):
    """A run handed to an external engine (LAMMPS, through the ``dem_lammps`` package) could
    not be launched or failed; the message carries what the program reported."""
