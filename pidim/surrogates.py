"""Surrogate models of Π-group data: a power law and a Gaussian process, both in log space.

Both estimators follow the scikit-learn contract (``__init__`` stores
hyperparameters, ``fit(X, y)`` learns attributes ending in ``_`` and returns
``self``) and work in **log space**: they model ``ln y`` as a function of
``ln x`` (per input column for :class:`GPSurrogate`, see ``log_inputs``).
``predict(X)`` returns the prediction in **linear** space, ``exp`` of the
log-space mean (the median of a log-normal prediction); ``predict(X,
return_std=True)`` adds the standard deviation of ``ln y`` of the *mean
relation* (the surrogate's own uncertainty, not the scatter of single
samples, which is ``sigma_log_``).  :func:`predict_interval` turns that into a
multiplicative interval in linear space.

* :class:`PowerLaw` -- ``y = C1 * prod(x_i ** a_i)`` by least squares in log-log
  space, with t-distribution confidence intervals; with one input this is
  ``y = C1 x^C2`` (eq. 39 of Girnth et al. 2024).
* :class:`GPSurrogate` -- scikit-learn's ``GaussianProcessRegressor`` on
  ``ln X -> ln y`` with ``ConstantKernel * RBF(ARD) + WhiteKernel``.
* :class:`PiSurrogate` -- evaluates :class:`~pidim.PiGroup` inputs and output on
  a pandas ``DataFrame`` (units handled by :meth:`~pidim.PiGroup.evaluate`)
  and fits a clone of either estimator.
* :func:`collapse_quality` -- how well a set of groups collapses the data:
  R² and K-fold cross-validated RMSE, both in log space.

Every estimator stores the box its training data cover (``input_range_``,
``output_range_``, linear space); :mod:`pidim.inverse` uses it to refuse
extrapolation.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats
from scipy.linalg import solve_triangular
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from sklearn.metrics import make_scorer, r2_score
from sklearn.model_selection import KFold, cross_val_score
from sklearn.utils import metadata_routing
from sklearn.utils.validation import check_is_fitted, validate_data
from threadpoolctl import threadpool_limits

from .data import to_si
from .errors import PidimError
from .groups import PiGroup

__all__ = [
    "PowerLaw",
    "GPSurrogate",
    "PiSurrogate",
    "CollapseQuality",
    "collapse_quality",
    "predict_interval",
]


# --- helpers -----------------------------------------------------------------


def _column_names(estimator, n: int) -> list[str]:
    names = getattr(estimator, "feature_names_in_", None)
    return [str(c) for c in names] if names is not None else [f"x{i}" for i in range(n)]


def _check_positive(values: np.ndarray, label: str, owner: str) -> None:
    """Raise a PidimError naming ``label`` when ``values`` are not all > 0."""
    bad = ~(values > 0)
    if not bad.any():
        return
    kind = "Negative" if (values < 0).any() else "Zero"
    raise PidimError(
        f"{kind} values in data passed to {owner}: {label} has {int(bad.sum())} value(s) <= 0 "
        f"(min {values.min():.6g}); the model is fitted in log space, so every value must be "
        "positive (drop or shift those rows, or do not log that column)"
    )


def _check_positive_columns(X: np.ndarray, mask, names, owner: str) -> None:
    for j in np.flatnonzero(mask):
        _check_positive(X[:, j], f"input {names[j]!r}", owner)


def _z(confidence: float) -> float:
    if not 0 < confidence < 1:
        raise PidimError(f"confidence must be between 0 and 1 (exclusive), got {confidence!r}")
    return float(stats.norm.ppf(0.5 + confidence / 2))


def single_blas_thread(n_samples: int = 0):
    """Context limiting BLAS to one thread for small problems (``n_samples <= 2000``).

    The matrices of a GP on a few hundred samples, and of an inverse solve, are
    small: several BLAS threads only add synchronisation, which on a loaded
    machine makes a fit ten times slower.
    """
    if n_samples > 2000:
        return contextlib.nullcontext()
    return threadpool_limits(1, user_api="blas")


def _ranges(X: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.vstack([X.min(axis=0), X.max(axis=0)]), np.array([y.min(), y.max()])


# --- power law ---------------------------------------------------------------


class PowerLaw(RegressorMixin, BaseEstimator):
    """Power law ``y = C1 * prod_i x_i ** a_i``, least squares in log-log space.

    The fit is ordinary least squares of ``ln y = ln C1 + sum_i a_i ln x_i``.
    With one input, ``y = C1 x^C2`` (``c2_`` is the exponent).  All inputs and
    outputs must be positive.

    Args:
        confidence: level of the confidence intervals of the coefficients
            (two-sided, from the t distribution of the log-space OLS with
            ``n_samples - n_features - 1`` degrees of freedom).

    Attributes:
        coef_: exponents ``a_i``, shape ``(n_features,)``.
        intercept_: ``ln C1``.
        c1_: ``C1 = exp(intercept_)`` (linear space).
        c2_: exponent of the first input, ``coef_[0]`` (the only one for the
            paper's one-input law).
        c1_interval_: ``(low, high)`` confidence interval of ``C1`` (the
            log-space interval of ``ln C1``, exponentiated; asymmetric).
        c2_interval_: ``(low, high)`` interval of ``c2_``.
        coef_interval_: intervals of all exponents, shape ``(n_features, 2)``.
        cov_: covariance of ``(ln C1, a_1, ..., a_n)``, shape ``(n+1, n+1)``.
        r2_: coefficient of determination in log space.
        sigma_log_: residual standard deviation of ``ln y`` (scatter of single
            samples about the law; ``nan`` without residual degrees of freedom).
        dof_: residual degrees of freedom.
        input_range_: ``(2, n_features)`` min and max of the training inputs.
        output_range_: ``(2,)`` min and max of the training outputs.
    """

    # return_std is an option of predict, not metadata for a meta-estimator to route
    __metadata_request__predict = {"return_std": metadata_routing.UNUSED}

    def __init__(self, confidence: float = 0.95):
        self.confidence = confidence

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.positive_only = True
        tags.target_tags.positive_only = True
        return tags

    def fit(self, X, y) -> PowerLaw:
        """Fit ``ln y = ln C1 + sum a_i ln x_i`` (X: (n, p) positive, y: (n,) positive)."""
        y_label = f"output {y.name!r}" if getattr(y, "name", None) is not None else "output y"
        X, y = validate_data(self, X, y, y_numeric=True)
        n, p = X.shape
        if n < p + 1:
            raise PidimError(
                f"PowerLaw needs at least {p + 1} samples to fit {p + 1} coefficients, "
                f"got n_samples = {n}"
            )
        _check_positive_columns(X, np.ones(p, bool), _column_names(self, p), "PowerLaw")
        _check_positive(y, y_label, "PowerLaw")
        design = np.column_stack([np.ones(n), np.log(X)])
        t = np.log(y)
        beta, *_ = np.linalg.lstsq(design, t, rcond=None)
        resid = t - design @ beta
        self.dof_ = n - p - 1
        s2 = float(resid @ resid / self.dof_) if self.dof_ > 0 else np.nan
        self.cov_ = s2 * np.linalg.pinv(design.T @ design)
        half = stats.t.ppf(0.5 + self.confidence / 2, self.dof_) if self.dof_ > 0 else np.nan
        se = np.sqrt(np.diag(self.cov_))
        self.intercept_ = float(beta[0])
        self.coef_ = beta[1:].copy()
        self.c1_ = float(np.exp(beta[0]))
        self.c2_ = float(beta[1])
        self.coef_interval_ = np.column_stack([beta[1:] - half * se[1:], beta[1:] + half * se[1:]])
        self.c1_interval_ = tuple(np.exp([beta[0] - half * se[0], beta[0] + half * se[0]]))
        self.c2_interval_ = tuple(self.coef_interval_[0])
        self.r2_ = float(r2_score(t, design @ beta))
        self.sigma_log_ = float(np.sqrt(s2))
        self.input_range_, self.output_range_ = _ranges(X, y)
        return self

    def predict(self, X, return_std: bool = False):
        """Median prediction ``C1 prod x_i^a_i`` (linear space).

        With ``return_std``, also the standard deviation of ``ln y`` of the
        fitted law at ``X`` from the coefficient covariance ``cov_`` (log
        space; the scatter of single samples, ``sigma_log_``, is not included).
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        _check_positive_columns(
            X, np.ones(X.shape[1], bool), _column_names(self, X.shape[1]), "PowerLaw"
        )
        ln_mean, std = self._log_predict(X)
        return (np.exp(ln_mean), std) if return_std else np.exp(ln_mean)

    def _log_predict(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(E[ln y], std of ln y)`` of positive float rows, without validation
        (the fast path :mod:`pidim.inverse` uses)."""
        design = np.column_stack([np.ones(len(X)), np.log(X)])
        var = np.einsum("ij,jk,ik->i", design, self.cov_, design)
        return design @ np.r_[self.intercept_, self.coef_], np.sqrt(np.maximum(var, 0.0))


def _hyperparameters_at_bounds(kernel, rtol: float = 1e-2) -> list[str]:
    """The hyperparameters of a fitted kernel within ``rtol`` (in log) of a bound."""
    out = []
    for hp in kernel.hyperparameters:
        if hp.fixed:
            continue
        values = np.atleast_1d(kernel.get_params()[hp.name])
        lo, hi = np.log(np.asarray(hp.bounds, float)).T
        for i, v in enumerate(np.log(values)):
            name = hp.name.split("__")[-1] + (f"[{i}]" if len(values) > 1 else "")
            if v <= lo[min(i, len(lo) - 1)] + rtol:
                out.append(f"{name} at lower bound")
            elif v >= hi[min(i, len(hi) - 1)] - rtol:
                out.append(f"{name} at upper bound")
    return out


# --- Gaussian process --------------------------------------------------------


class GPSurrogate(RegressorMixin, BaseEstimator):
    """Gaussian process on ``ln X -> ln y`` (scikit-learn ``GaussianProcessRegressor``).

    Preprocessing: the columns selected by ``log_inputs`` are logged, then every
    input column is standardised (zero mean, unit std) and ``ln y`` is
    standardised too (as ``normalize_y=True`` does).  Kernel, on those
    standardised coordinates::

        ConstantKernel(1.0, (1e-3, 1e5)) * RBF(length_scale=[1.0] * n_features, (1e-2, 1e3))
            + WhiteKernel(noise_level, (1e-10, 1.0))

    One length scale per input (ARD); the white kernel absorbs the scatter of
    repeated samples (e.g. seeds of a simulation).  Hyperparameters maximise the
    log marginal likelihood with ``n_restarts_optimizer`` random restarts (on one
    BLAS thread up to 2000 samples, see :func:`single_blas_thread`).

    Args:
        log_inputs: ``True`` (log every input), ``False`` (none) or a sequence of
            booleans, one per input column (e.g. leave a bounded input unlogged).
        noise_level: initial value of the white-noise variance (standardised
            ``ln y`` units).
        n_restarts_optimizer: restarts of the hyperparameter optimiser.
        optimizer: ``"fmin_l_bfgs_b"`` (maximise the log marginal likelihood) or
            ``None`` (keep the initial kernel hyperparameters: fast, for tests).
        random_state: seed of the restarts.

    Attributes:
        gp_: the fitted ``GaussianProcessRegressor``.
        kernel_: its fitted kernel.
        sigma_log_: standard deviation of ``ln y`` of single samples about the
            mean (from the fitted white noise).
        log_marginal_likelihood_: of the fitted hyperparameters.
        at_bounds_: the fitted hyperparameters that sit at a bound of their range,
            e.g. ``["length_scale[1] at upper bound"]`` (an input the output hardly
            depends on) or ``"... at lower bound"`` (a wiggle as short as the data's
            spacing: too few samples, or noise fitted as signal). scikit-learn warns
            about these; the surrogate records them instead.
        optimizer_warnings_: how many restarts of the optimiser stopped unconverged
            (scikit-learn's other ``ConvergenceWarning``; the best restart is kept).
        input_range_, output_range_: training box (linear space).
    """

    __metadata_request__predict = {"return_std": metadata_routing.UNUSED}

    def __init__(
        self,
        log_inputs: bool | Sequence[bool] = True,
        noise_level: float = 1e-2,
        n_restarts_optimizer: int = 3,
        optimizer: str | None = "fmin_l_bfgs_b",
        random_state=None,
    ):
        self.log_inputs = log_inputs
        self.noise_level = noise_level
        self.n_restarts_optimizer = n_restarts_optimizer
        self.optimizer = optimizer
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.positive_only = bool(np.any(self.log_inputs))
        tags.target_tags.positive_only = True
        return tags

    def _log_mask(self, n_features: int) -> np.ndarray:
        if isinstance(self.log_inputs, (bool, np.bool_)):
            return np.full(n_features, bool(self.log_inputs))
        mask = np.asarray(self.log_inputs, dtype=bool).ravel()
        if mask.size != n_features:
            raise PidimError(
                f"log_inputs has {mask.size} entries but X has {n_features} columns: give one "
                "boolean per input column, or True/False for all"
            )
        return mask

    def _logged(self, X: np.ndarray) -> np.ndarray:
        _check_positive_columns(X, self.log_mask_, _column_names(self, X.shape[1]), "GPSurrogate")
        return np.where(self.log_mask_, np.log(np.where(self.log_mask_, X, 1.0)), X)

    def fit(self, X, y) -> GPSurrogate:
        """Fit the GP to ``(X, y)``: X (n, p), y (n,) positive (linear space)."""
        y_label = f"output {y.name!r}" if getattr(y, "name", None) is not None else "output y"
        X, y = validate_data(self, X, y, y_numeric=True)
        self.log_mask_ = self._log_mask(X.shape[1])
        _check_positive(y, y_label, "GPSurrogate")
        Z = self._logged(X)
        self.x_mean_ = Z.mean(axis=0)
        scale = Z.std(axis=0)
        self.x_scale_ = np.where(scale > 0, scale, 1.0)
        Z = (Z - self.x_mean_) / self.x_scale_
        t = np.log(y)
        self.y_mean_ = float(t.mean())
        self.y_scale_ = float(t.std()) or 1.0
        kernel = ConstantKernel(1.0, (1e-3, 1e5)) * RBF(
            length_scale=np.ones(X.shape[1]), length_scale_bounds=(1e-2, 1e3)
        ) + WhiteKernel(self.noise_level, (1e-10, 1.0))
        self.gp_ = GaussianProcessRegressor(
            kernel,
            normalize_y=False,
            optimizer=self.optimizer,
            n_restarts_optimizer=self.n_restarts_optimizer,
            random_state=self.random_state,
        )
        with single_blas_thread(len(Z)), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ConvergenceWarning)
            self.gp_.fit(Z, (t - self.y_mean_) / self.y_scale_)
        self.kernel_ = self.gp_.kernel_
        self.at_bounds_ = _hyperparameters_at_bounds(self.kernel_)
        self.optimizer_warnings_ = 0
        for w in caught:  # convergence notices are recorded, anything else passed on
            if issubclass(w.category, ConvergenceWarning):
                self.optimizer_warnings_ += "bound" not in str(w.message)
            else:
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        self.log_marginal_likelihood_ = float(self.gp_.log_marginal_likelihood_value_)
        self.sigma_log_ = float(np.sqrt(self.kernel_.k2.noise_level) * self.y_scale_)
        self.input_range_, self.output_range_ = _ranges(X, y)
        return self

    def predict(self, X, return_std: bool = False):
        """Median prediction ``exp(E[ln y])`` (linear space).

        With ``return_std``, also the posterior standard deviation of the mean
        ``ln y`` at ``X`` (log space; the white-noise scatter ``sigma_log_`` of
        single samples is excluded).
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        _check_positive_columns(X, self.log_mask_, _column_names(self, X.shape[1]), "GPSurrogate")
        ln_mean, std = self._log_predict(X)
        return (np.exp(ln_mean), std) if return_std else np.exp(ln_mean)

    def _log_predict(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(E[ln y], std of the mean ln y)`` of float rows, without validation
        (the fast path :mod:`pidim.inverse` uses)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            Z = np.where(self.log_mask_, np.log(np.where(self.log_mask_, X, 1.0)), X)
        Z = (Z - self.x_mean_) / self.x_scale_
        # the GP posterior from the fitted regressor's documented attributes; the white
        # noise (k2) adds nothing between distinct points and is left out of the variance
        k_trans = self.kernel_.k1(Z, self.gp_.X_train_)
        v = solve_triangular(self.gp_.L_, k_trans.T, lower=True, check_finite=False)
        var = self.kernel_.k1.diag(Z) - np.einsum("ij,ij->j", v, v)
        mean = k_trans @ self.gp_.alpha_
        return mean * self.y_scale_ + self.y_mean_, np.sqrt(np.maximum(var, 0.0)) * self.y_scale_


def predict_interval(estimator, X, confidence: float = 0.95, scatter: bool = False):
    """Median and multiplicative interval of a log-space surrogate, in linear space.

    ``lower = median / f``, ``upper = median * f`` with
    ``f = exp(z * s)``, ``z`` the normal quantile of ``confidence`` and ``s``
    the log-space std of ``estimator.predict(X, return_std=True)`` (plus the
    single-sample scatter ``sigma_log_`` in quadrature when ``scatter``).

    Returns:
        ``(median, lower, upper, factor)``, arrays of shape ``(n_samples,)``.
    """
    median, std = estimator.predict(X, return_std=True)
    if scatter:
        std = np.hypot(std, estimator.sigma_log_)
    factor = np.exp(_z(confidence) * std)
    return median, median / factor, median * factor, factor


# --- Π groups on data frames ------------------------------------------------


def _label(column) -> str:
    if isinstance(column, PiGroup):
        return column.name or str(column.expr)
    if isinstance(column, str):
        return column
    raise PidimError(f"a surrogate column must be a PiGroup or a column name, got {column!r}")


def _evaluate(frame, column) -> np.ndarray:
    if isinstance(column, PiGroup):
        return np.asarray(column.evaluate(frame), dtype=float)
    if column not in frame.columns:
        known = ", ".join(map(str, frame.columns))
        raise PidimError(f"no column {column!r} in the data (columns: {known})")
    return to_si(frame[column])


class PiSurrogate:
    """An estimator fitted to Π groups (or plain columns) evaluated on a DataFrame.

    Args:
        estimator: an unfitted estimator (e.g. :class:`PowerLaw`,
            :class:`GPSurrogate`); :meth:`fit` fits a clone into ``estimator_``.
        inputs: the input columns, each a :class:`~pidim.PiGroup` (evaluated
            with :meth:`~pidim.PiGroup.evaluate`, so pint units are converted
            to SI) or the name of a column of plain numbers.
        output: the output, a ``PiGroup`` or a column name.

    The input matrix is a DataFrame whose columns are the group names, so the
    fitted estimator's ``feature_names_in_`` and error messages name groups.
    """

    def __init__(self, estimator, inputs: Sequence[PiGroup | str], output: PiGroup | str):
        self.estimator = estimator
        self.inputs = list(inputs)
        self.output = output
        names = [_label(c) for c in self.inputs]
        if len(set(names)) != len(names):
            raise PidimError(f"input names must be unique, got {names}")

    @property
    def input_names(self) -> list[str]:
        """Names of the input columns (group names or column names)."""
        return [_label(c) for c in self.inputs]

    @property
    def output_name(self) -> str:
        """Name of the output column."""
        return _label(self.output)

    def design(self, frame):
        """The inputs evaluated on ``frame`` as a DataFrame (columns ``input_names``)."""
        import pandas as pd

        return pd.DataFrame(
            {n: _evaluate(frame, c) for n, c in zip(self.input_names, self.inputs)},
            index=frame.index,
        )

    def target(self, frame):
        """The output evaluated on ``frame`` as a Series named ``output_name``."""
        import pandas as pd

        return pd.Series(_evaluate(frame, self.output), index=frame.index, name=self.output_name)

    def fit(self, frame) -> PiSurrogate:
        """Evaluate the groups on ``frame`` and fit a clone of ``estimator``."""
        self.estimator_ = clone(self.estimator).fit(self.design(frame), self.target(frame))
        return self

    def predict(self, frame, return_std: bool = False):
        """Predict the output group for ``frame`` (see the estimator's ``predict``)."""
        if not hasattr(self, "estimator_"):
            raise PidimError("this PiSurrogate is not fitted yet: call fit(frame) first")
        return self.estimator_.predict(self.design(frame), return_std=return_std)

    def collapse_quality(self, frame, n_splits: int = 5, random_state=0) -> CollapseQuality:
        """:func:`collapse_quality` of the estimator on the groups of ``frame``."""
        return collapse_quality(
            self.estimator,
            self.design(frame),
            self.target(frame),
            n_splits=n_splits,
            random_state=random_state,
        )

    def __repr__(self):
        return (
            f"PiSurrogate({self.estimator!r}, inputs={self.input_names!r}, "
            f"output={self.output_name!r})"
        )


# --- collapse quality ----------------------------------------------------------


@dataclass(frozen=True)
class CollapseQuality:
    """How well inputs explain an output, in log space.

    Attributes:
        r2_log: R² of ``ln y`` for the estimator fitted on all samples.
        rmse_log: RMSE of ``ln y`` on the training samples.
        cv_rmse_log: mean over the K folds of the held-out RMSE of ``ln y``.
        cv_rmse_log_std: std of that RMSE over the folds.
        n_samples, n_splits: data size and K.
    """

    r2_log: float
    rmse_log: float
    cv_rmse_log: float
    cv_rmse_log_std: float
    n_samples: int
    n_splits: int


def _rmse_log(y_true, y_pred) -> float:
    return float(np.sqrt(np.mean((np.log(y_true) - np.log(y_pred)) ** 2)))


def collapse_quality(estimator, X, y, n_splits: int = 5, random_state=0) -> CollapseQuality:
    """R² and K-fold cross-validated RMSE of ``ln y`` for a (cloned) estimator.

    Args:
        estimator: unfitted estimator predicting positive ``y``; clones are fitted.
        X: inputs (n, p); y: positive outputs (n,), linear space.
        n_splits: K of the shuffled K-fold split.
        random_state: seed of the shuffle.
    """
    y_arr = np.asarray(y, dtype=float)
    fitted = clone(estimator).fit(X, y)
    pred = fitted.predict(X)
    folds = KFold(n_splits=n_splits, shuffle=True, random_state=random_state)
    scores = -cross_val_score(
        clone(estimator), X, y, cv=folds, scoring=make_scorer(_rmse_log, greater_is_better=False)
    )
    return CollapseQuality(
        r2_log=float(r2_score(np.log(y_arr), np.log(pred))),
        rmse_log=_rmse_log(y_arr, pred),
        cv_rmse_log=float(scores.mean()),
        cv_rmse_log_std=float(scores.std()),
        n_samples=len(y_arr),
        n_splits=n_splits,
    )
