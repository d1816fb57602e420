"""Powder calibration: the one place where pidim's Π groups, surrogates and inverse meet the
DEM engine's datasets and scenes.

``pidim`` knows nothing of DEM and ``dem`` nothing of Π groups; this package joins them:

* :mod:`calibration.data` reads a sweep dataset (:mod:`dem.dataset`) and a powder's
  targets (Table 4, :mod:`dem.powders`), or a user's own, and chooses each scene's fidelity
  level (one, or a cheap one corrected by a few finer rows);
* :mod:`calibration.fit` fits the surrogates (Gaussian processes of the angle of repose
  and the bulk density over mu_r and w_jkr) and the Π-group collapses of both conventions;
* :mod:`calibration.solve` inverts them: (mu_r, w_jkr) jointly, or w_jkr for a chosen mu_r,
  with Monte Carlo intervals, coverage and identifiability;
* :mod:`calibration.plots` draws the pi diagram, the rho_s(w) lines (the paper's Fig. 8)
  and the confidence region;
* :mod:`calibration.runs` runs the DEM at a calibrated point (``--verify``) and the
  adaptive design (``--adaptive``);
* :mod:`calibration.cli` is ``pidim calibrate``.

A calibrated w_jkr and mu_r belong to this engine and to the rolling model they were
calibrated with (the engine's cohesion is stronger than the paper's EDEM at equal w).
"""

from .data import CalibrationData, Target, load
from .solve import Calibration, calibrate

__all__ = ["Calibration", "CalibrationData", "Target", "calibrate", "load"]
