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

:class:`SizeTrend` is the other route: the size of the experiment as one more Π group ``s``
(a scene's diameter over its particles', say), on which the output depends through a
common log-linear trend::

    ln y(x, s) = f(x) + beta * (g(s) - g(s_ref)),    g(s) = 1/s by default

``beta`` is learnt from the inputs ``x`` that were run at two or more sizes, each giving its
own slope; ``f`` is a GP of every sample moved to the reference size. Unlike the two-level
model it predicts at any size, a larger one included, as far as the trend holds (a wall
layer whose share falls as 1/s is the case it is made for); :func:`size_holdout` measures
how well the slope carries over from one input point to another.
"""

from __future__ import annotations

import math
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

__all__ = ["SizeTrend", "SizeTrendAt", "TwoFidelity", "holdout_error", "size_holdout"]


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
        output_range_: the range the model covers: the expensive outputs and the cheap
            samples' predictions at the expensive level.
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
        # what the model covers: the expensive outputs, and the cheap samples corrected to
        # the expensive level (a few expensive samples span less than the model reaches)
        ln_at_low, _ = self._log_predict(Xl)
        moved = np.exp(ln_at_low)
        self.output_range_ = np.array([min(yh.min(), moved.min()), max(yh.max(), moved.max())])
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


# ----------------------------------------------------------------------------- SizeTrend
_SIZE_MAPS = {
    "inverse": lambda s: 1.0 / s,
    "log": np.log,
    "linear": lambda s: s,
}


class SizeTrend(RegressorMixin, BaseEstimator):
    """A surrogate with the size of the experiment as its last input, through a common
    log-linear trend (see the module docstring).

    The slope: the samples are grouped by their other inputs (equal to 9 significant
    digits). Each group run at two or more sizes gives a least-squares slope of ``ln y``
    on ``g(s)``, with its variance from the pure error: the spread of ``ln y`` between
    repeats at the same inputs and size (seeds), pooled over every such cell. The groups'
    slopes are combined as a random-effects mean (DerSimonian–Laird): their scatter beyond
    the pure error, ``tau``, is how much the slope varies over the inputs, and it widens
    the slope's standard error. With one group, ``tau`` is unknown (``nan``) and the
    standard error is that group's alone.

    Args:
        base: the unfitted estimator of ``f`` (default ``GPSurrogate()``); it must predict
            ``(median, log-space std)`` like pidim's estimators.
        transform: ``g``: ``"inverse"`` (1/s, default), ``"log"`` or ``"linear"``.
        reference: the size ``f`` is fitted at (default: the size most samples have, so
            that most of them are not moved).
        random_state: seed of the GP optimiser.

    Attributes:
        base_: the fitted ``f``.
        slope_, slope_se_: ``beta`` in ln y per unit of ``g(s)``, and its standard error.
        tau_: the slope's sd over the input points beyond the pure error (``nan`` with one
            group).
        pure_error_: the pooled sd of ``ln y`` between repeats (``nan`` without repeats).
        group_slopes_: ``(n_groups, 3)``: each group's slope, its standard error and its
            number of samples.
        reference_: the reference size.
        input_range_: ``(2, n_features)`` box of the training inputs, the size included.
        output_range_: range of the training outputs.
    """

    __metadata_request__predict = {"return_std": metadata_routing.UNUSED}

    def __init__(self, base=None, transform: str = "inverse", reference=None, random_state=None):
        self.base = base
        self.transform = transform
        self.reference = reference
        self.random_state = random_state

    def _g(self, s):
        if self.transform not in _SIZE_MAPS:
            raise PidimError(
                f"SizeTrend transform {self.transform!r} is unknown; allowed: {sorted(_SIZE_MAPS)}"
            )
        return _SIZE_MAPS[self.transform](np.asarray(s, float))

    def fit(self, X, y) -> SizeTrend:
        """Fit the slope and ``f``: X (n, p + 1) with the size (> 0) in the last column,
        y (n,) > 0."""
        X, y = validate_data(self, X, y, y_numeric=True)
        if X.shape[1] < 2:
            raise PidimError("SizeTrend needs the inputs and the size as the last column of X")
        if np.any(y <= 0) or np.any(X[:, -1] <= 0):
            raise PidimError("SizeTrend models ln y of a size s: every output and s must be > 0")
        ln, g = np.log(y), self._g(X[:, -1])
        point = _row_keys(X[:, :-1])
        cell = _row_keys(X)
        self.pure_error_ = _pooled_sd(ln, cell)
        slopes = _group_slopes(ln, g, point, self.pure_error_)
        if not len(slopes):
            raise PidimError(
                "SizeTrend needs at least one input point run at two or more sizes "
                "(the same inputs, another last column) to learn the size slope"
            )
        self.group_slopes_ = slopes
        self.slope_, self.slope_se_, self.tau_ = _random_effects(slopes)
        self.reference_ = _reference(X[:, -1], self.reference)
        moved = y * np.exp(-self.slope_ * (g - self._g(self.reference_)))
        base = GPSurrogate(random_state=self.random_state) if self.base is None else self.base
        self.base_ = clone(base).fit(X[:, :-1], moved)
        sizes = [X[:, -1].min(), X[:, -1].max()]
        self.input_range_ = np.column_stack([self.base_.input_range_, sizes])
        self.output_range_ = np.array([y.min(), y.max()])
        return self

    def shift(self, s):
        """``(beta * (g(s) - g(s_ref)), its sd)``: what moving to size ``s`` adds to ln y."""
        check_is_fitted(self, "base_")
        d = self._g(s) - self._g(self.reference_)
        return self.slope_ * d, np.abs(d) * self.slope_se_

    def _log_predict(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m, sd = self.base_._log_predict(X[:, :-1])
        shift, ssd = self.shift(X[:, -1])
        return m + shift, np.sqrt(sd**2 + ssd**2)

    def predict(self, X, return_std: bool = False):
        """The prediction at each row's size (last column; linear space, with
        ``return_std`` also the log-space std, the slope's uncertainty included)."""
        check_is_fitted(self, "base_")
        X = validate_data(self, X, reset=False)
        ln, sd = self._log_predict(X)
        return (np.exp(ln), sd) if return_std else np.exp(ln)

    def at(self, size: float) -> SizeTrendAt:
        """This fitted model read at one size: an estimator whose ``predict`` takes the
        other inputs alone (what an inverse problem over those inputs needs)."""
        check_is_fitted(self, "base_")
        return SizeTrendAt(self, size)._take(self)


class SizeTrendAt(RegressorMixin, BaseEstimator):
    """A :class:`SizeTrend` asked at one size ``size``: ``predict`` takes the inputs
    without the size column. ``fit`` fits a clone of ``trend`` on data with the size
    column (:meth:`SizeTrend.at` gives one from a fitted model without refitting).

    Attributes:
        trend_: the fitted :class:`SizeTrend`.
        input_range_: the box of the other inputs; ``log_mask_``: which are logged.
        output_range_: the training outputs' range, moved to ``size``.
    """

    __metadata_request__predict = {"return_std": metadata_routing.UNUSED}

    def __init__(self, trend=None, size=None):
        self.trend = trend
        self.size = size

    def fit(self, X, y) -> SizeTrendAt:
        """Fit ``trend`` on X with the size in the last column."""
        return self._take(clone(self.trend if self.trend is not None else SizeTrend()).fit(X, y))

    def _take(self, fitted):
        if self.size is None or not float(self.size) > 0:
            raise PidimError(f"SizeTrendAt needs a size > 0, got {self.size!r}")
        self.trend_ = fitted
        self.input_range_ = fitted.base_.input_range_
        self.log_mask_ = getattr(fitted.base_, "log_mask_", None)
        self.output_range_ = fitted.output_range_ * np.exp(fitted.shift(self.size)[0])
        self.n_features_in_ = fitted.n_features_in_ - 1
        return self

    def _log_predict(self, X):
        X = np.asarray(X, float)
        return self.trend_._log_predict(np.column_stack([X, np.full(len(X), float(self.size))]))

    def predict(self, X, return_std: bool = False):
        """The prediction at ``size`` (linear space; with ``return_std`` also the
        log-space std)."""
        check_is_fitted(self, "trend_")
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.n_features_in_:
            raise PidimError(
                f"predict takes the {self.n_features_in_} inputs without the size "
                f"column; got shape {X.shape}"
            )
        ln, sd = self._log_predict(X)
        return (np.exp(ln), sd) if return_std else np.exp(ln)


def _reference(sizes, given=None):
    """The reference size: ``given``, else the size most samples have."""
    if given is not None:
        return float(given)
    values, counts = np.unique(np.asarray(sizes, float), return_counts=True)
    return float(values[np.argmax(counts)])


def _row_keys(X):
    """One label per distinct row of X (values to 9 significant digits)."""
    text = ["|".join(f"{v:.9g}" for v in row) for row in np.asarray(X, float)]
    return np.unique(text, return_inverse=True)[1]


def _pooled_sd(values, labels):
    """The sd of ``values`` between members of the same label, pooled over the labels with
    two or more members (nan if none)."""
    ss, dof = 0.0, 0
    for k in np.unique(labels):
        v = values[labels == k]
        if len(v) > 1:
            ss += float(np.sum((v - v.mean()) ** 2))
            dof += len(v) - 1
    return math.sqrt(ss / dof) if dof else float("nan")


def _group_slopes(ln, g, point, pure_sd):
    """Rows ``(slope, se, n)`` of each point run at two or more sizes; ``se`` from the pure
    error when known, else from the point's own residuals (nan with two sizes and no
    repeats)."""
    out = []
    for k in np.unique(point):
        i = point == k
        gi, li = g[i], ln[i]
        if len(np.unique(np.round(gi, 12))) < 2:
            continue
        sxx = float(np.sum((gi - gi.mean()) ** 2))
        b = float(np.sum((gi - gi.mean()) * (li - li.mean())) / sxx)
        if math.isfinite(pure_sd):
            sd = pure_sd
        elif len(li) > 2:
            r = li - li.mean() - b * (gi - gi.mean())
            sd = math.sqrt(float(np.sum(r**2)) / (len(li) - 2))
        else:
            sd = float("nan")
        out.append((b, sd / math.sqrt(sxx), float(i.sum())))
    return np.array(out).reshape(-1, 3)


def _random_effects(slopes):
    """``(mean, se, tau)`` of the groups' slopes: DerSimonian–Laird with known standard
    errors; the plain mean (and its standard error from the groups' scatter) when the
    errors are unknown."""
    b, se = slopes[:, 0], slopes[:, 1]
    k = len(b)
    if k == 1:
        return float(b[0]), float(se[0]), float("nan")
    if not np.all(np.isfinite(se) & (se > 0)):
        sd = float(np.std(b, ddof=1))
        return float(b.mean()), sd / math.sqrt(k), sd
    w = 1.0 / se**2
    fixed = float(np.sum(w * b) / np.sum(w))
    q = float(np.sum(w * (b - fixed) ** 2))
    tau2 = max(0.0, (q - (k - 1)) / (np.sum(w) - np.sum(w**2) / np.sum(w)))
    w = 1.0 / (se**2 + tau2)
    return float(np.sum(w * b) / np.sum(w)), float(1.0 / math.sqrt(np.sum(w))), math.sqrt(tau2)


def size_holdout(model, X, y):
    """How well the size slope carries over between input points: for each point run at
    two or more sizes, the model refitted without that point's samples away from the
    reference size (its reference-size samples kept, as a cheap twin would be), then
    asked at the held-out samples. Returns ``(trend, unshifted, points)``: the log-space
    errors of the prediction, of the same model without the size shift (``f`` alone, what
    ignoring the size gets wrong), and the point label of each held-out sample. A point
    whose slope is the only one is skipped (nothing would be left to learn it from)."""
    X = np.asarray(X, float)
    y = np.asarray(y, float)
    ref = _reference(X[:, -1], model.get_params().get("reference"))
    point = _row_keys(X[:, :-1])
    trend, flat, label = [], [], []
    for k in np.unique(point):
        away = (point == k) & ~np.isclose(X[:, -1], ref, rtol=1e-9)
        if not away.any() or len(np.unique(X[point == k, -1])) < 2:
            continue
        try:
            m = clone(model).set_params(reference=ref).fit(X[~away], y[~away])
        except PidimError:
            continue
        ln_pred = np.log(m.predict(X[away]))
        trend += list(ln_pred - np.log(y[away]))
        flat += list(np.log(m.base_.predict(X[away, :-1])) - np.log(y[away]))
        label += [int(k)] * int(away.sum())
    return np.array(trend), np.array(flat), np.array(label, int)
