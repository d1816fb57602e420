"""Errors of the LAMMPS peer, inside the project's hierarchy (:mod:`dem.errors`).

- :class:`LammpsInputError` (a :class:`dem.errors.DemInputError`, so a ``ValueError``): a bed
  or run argument is wrong (positions not ``(N, 3)``, an unknown bed method, a box narrower
  than one particle).
- :class:`MpiNotFoundError` (a :class:`dem.errors.BackendError`): no ``mpiexec`` to launch the
  ranks with.
- :class:`LammpsRunError` (a :class:`dem.errors.BackendError`, so a ``RuntimeError``): the
  LAMMPS worker failed or wrote no result; the message holds the end of its output.

A missing ``lammps`` package stays an ``ImportError`` (:func:`dem_lammps.mpi.load_lammps`), so
that ``pytest.importorskip`` and ``except ImportError`` keep working.
"""

from dem.errors import BackendError, DemInputError


class LammpsInputError(DemInputError):
    """An argument of the LAMMPS bed or driver is out of its allowed form or range."""


class MpiNotFoundError(BackendError):
    """No MPI launcher (``mpiexec``) was found for the LAMMPS ranks."""


class LammpsRunError(BackendError):
    """The LAMMPS worker exited with an error or wrote no result."""
