"""Two fidelity levels in one surrogate: many cheap samples corrected by a few expensive ones.

:class:`TwoFidelity` is the autoregressive model of Kennedy & O'Hagan (2000) in log space::

    ln y_high(x) = rho * ln y_low(x) + delta(x)

``ln y_low`` is a :class:`~pidim.GPSurrogate` fitted to the cheap samples; ``rho`` (a scale
factor) and ``delta`` (a Gaussian process of the discrepancy, constant mean) are learnt from
the expensive samples, with ``ln y_low`` evaluated at their inputs. Prediction is at the
high level, with the log-space std ``sqrt(rho^2 s_low^2 + s_delta^2)`` (the two GPs'
uncertainties taken as independent).

The level of each sample is the **last column** of ``X``: 0 for the cheap level, 1 for the
expensive one; ``predict`` takes ``X`` without that column and answers for the expensive
level. With few expensive samples the discrepancy GP is kept smooth (its length scales are
bounded below by the spread of its inputs) so that it corrects a trend rather than
interpolating noise; :func:`holdout_error` measures what it gains, leaving out one
expensive sample at a time.
"""

from __future__ import annotations

import warnings

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from sklearn.utils import metadata_routing
from sklearn.utils.validation import check_is_fitted, validate_data

from .errors import PidimError
from .surrogates import GPSurrogate

__all__ = ["TwoFidelity", "holdout_error"]


class TwoFidelity(RegressorMixin, BaseEstimator):
    """Kennedy–O'Hagan two-level surrogate in log space (see the module docstring).

    Args:
        low: the unfitted estimator of the cheap level (default ``GPSurrogate()``); it must
            predict ``(median, log-space std)`` like pidim's estimators.
        fit_rho: learn the scale ``rho`` by least squares (True), or keep ``rho = 1`` (a
            pure additive correction; safer with fewer than about 5 expensive samples).
        random_state: seed of the GP optimisers.

    Attributes:
        low_: the fitted cheap-level estimator.
        rho_: the scale factor.
        delta_: the fitted discrepancy ``GaussianProcessRegressor`` (on the logged,
            standardised inputs of ``low_``).
        n_low_, n_high_: the number of samples of each level.
        input_range_: the box of the cheap samples (where the model is trusted).
        output_range_: the range of the expensive outputs.
    """

    # return_std is an option of predict, not metadata to route (no set_predict_request)
    __metadata_request__predict = {"return_std": metadata_routing.UNUSED}

    def __init__(self, low=None, fit_rho: bool = True, random_state=None):
        self.low = low
        self.fit_rho = fit_rho
        self.random_state = random_state

    def _split(self, X, y):
        level = X[:, -1]
        if not np.all(np.isin(level, (0, 1))):
            raise PidimError(
                "the last column of X is the fidelity level: 0 (cheap) or 1 "
                f"(expensive); got {sorted(set(level.tolist()))[:5]}"
            )
        lo, hi = level == 0, level == 1
        if lo.sum() < 3 or hi.sum() < 2:
            raise PidimError(
                f"TwoFidelity needs >= 3 cheap and >= 2 expensive samples, got "
                f"{int(lo.sum())} and {int(hi.sum())}"
            )
        return X[lo, :-1], y[lo], X[hi, :-1], y[hi]

    def fit(self, X, y) -> TwoFidelity:
        """Fit both levels: X (n, p + 1) with the level in the last column, y (n,) > 0."""
        X, y = validate_data(self, X, y, y_numeric=True)
        if np.any(y <= 0):
            raise PidimError("TwoFidelity models ln y: every output must be > 0")
        Xl, yl, Xh, yh = self._split(X, y)
        low = GPSurrogate(random_state=self.random_state) if self.low is None else self.low
        self.low_ = clone(low).fit(Xl, yl)
        m, _ = self.low_._log_predict(Xh)
        t = np.log(yh)
        if self.fit_rho and len(t) >= 3 and np.std(m) > 0:
            self.rho_ = float(np.polyfit(m, t, 1)[0])
        else:
            self.rho_ = 1.0
        r = t - self.rho_ * m
        Z = self._z(Xh)
        spread = np.maximum(np.ptp(Z, axis=0), 1e-6)
        kernel = ConstantKernel(0.1, (1e-6, 1e2)) * RBF(
            length_scale=spread, length_scale_bounds=[(max(s, 0.5), 1e3) for s in spread]
        ) + WhiteKernel(1e-3, (1e-10, 1.0))
        with warnings.catch_warnings():  # a handful of samples: the optimiser may stop early
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.delta_ = GaussianProcessRegressor(
                kernel, normalize_y=True, n_restarts_optimizer=2, random_state=self.random_state
            ).fit(Z, r)
        self.n_low_, self.n_high_ = len(yl), len(yh)
        self.input_range_ = self.low_.input_range_
        self.output_range_ = np.array([yh.min(), yh.max()])
        return self

    def _z(self, X):
        """Inputs as the cheap GP sees them: logged where it logs, standardised."""
        low = self.low_
        Z = np.where(low.log_mask_, np.log(np.where(low.log_mask_, X, 1.0)), X)
        return (Z - low.x_mean_) / low.x_scale_

    def _log_predict(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(ln y_high, log-space std)`` for rows ``X`` (without the level column)."""
        m, s = self.low_._log_predict(X)
        d, sd = self.delta_.predict(self._z(X), return_std=True)
        noise = np.sqrt(self.delta_.kernel_.k2.noise_level) * self.delta_._y_train_std
        sd = np.sqrt(np.maximum(sd**2 - noise**2, 0.0))
        return self.rho_ * m + d, np.sqrt((self.rho_ * s) ** 2 + sd**2)

    def predict(self, X, return_std: bool = False):
        """The expensive level's prediction (linear space; with ``return_std`` also the
        log-space std). ``X`` has no level column."""
        check_is_fitted(self, "delta_")
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.n_features_in_ - 1:
            raise PidimError(
                f"predict takes the {self.n_features_in_ - 1} inputs without the "
                f"level column; got shape {X.shape}"
            )
        ln, sd = self._log_predict(X)
        return (np.exp(ln), sd) if return_std else np.exp(ln)


def holdout_error(model, X, y):
    """Leave-one-out over the expensive samples: the log-space errors at each one of the
    two-level model refitted without it, and of the cheap level alone (``(two_level,
    cheap_only)``, arrays). The second says what the correction gains."""
    X = np.asarray(X, float)
    y = np.asarray(y, float)
    hi = np.flatnonzero(X[:, -1] == 1)
    two, cheap = [], []
    for k in hi:
        keep = np.ones(len(y), bool)
        keep[k] = False
        m = clone(model).fit(X[keep], y[keep])
        x = X[k : k + 1, :-1]
        two.append(float(np.log(m.predict(x))[0] - np.log(y[k])))
        cheap.append(float(np.log(m.low_.predict(x))[0] - np.log(y[k])))
    return np.array(two), np.array(cheap)
