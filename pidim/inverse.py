"""Inverse problems on fitted surrogates: which parameters reproduce the measurements?

Every function here takes **fitted** estimators (anything with
``predict(X, return_std=True)`` returning a positive linear-space prediction
and the log-space std of the mean, such as :class:`~pidim.PowerLaw` and
:class:`~pidim.GPSurrogate`, or a fitted :class:`~pidim.PiSurrogate`, whose
``estimator_`` is used) and never refits them.

* :func:`invert_power_law` -- ``x = (y / C1) ** (1 / C2)``.
* :func:`solve_power_law` -- closed form for an unknown buried inside the
  power law's input and output Π groups (the groups are monomials in it).
* :class:`InverseProblem` + :func:`solve_inverse` -- any surrogates, any number
  of unknowns: weighted least squares inside bounds, multi-start from a grid.
* Monte Carlo intervals (``n_draws``) over the measurements and over the
  surrogate's own uncertainty.
* Coverage: a target the training data do not cover is reported as
  ``status == "unreachable"`` with the nearest reachable values; nothing is
  extrapolated silently.
* :func:`identifiability`, :func:`confidence_region`,
  :func:`plot_confidence_region`.

Measurements are given as :class:`Measurement` ``(value, pm)``: ``pm`` is the
half-width of a two-sided ``confidence`` interval (95 % by default, as in
Table 4 of Girnth et al. 2024) of a normal error, so ``sd = pm / 1.96``.

Residuals live in **log space**: for target ``j``,
``r_j = ln(prediction_j) - ln(target_j)``, scaled by ``s_j``, the log-space
std of the target propagated (to first order, by finite differences) from the
measurement sds; ``s_j`` is floored at ``rtol`` (default ``1e-6``) so that exact
targets (``pm = 0``) are matched to about one part in a million.  The misfit is
``chi2 = sum (r_j / s_j)^2``.
"""

from __future__ import annotations

import functools
import itertools
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize, stats
from sklearn.utils.validation import check_is_fitted

from .errors import PidimError
from .groups import PiGroup
from .surrogates import single_blas_thread

__all__ = [
    "Measurement",
    "InverseResult",
    "InverseProblem",
    "invert_power_law",
    "solve_power_law",
    "solve_inverse",
    "Identifiability",
    "identifiability",
    "ConfidenceRegion",
    "confidence_region",
    "plot_confidence_region",
]

#: Largest violation of the training box (log units) still counted as inside.
BOX_TOL = 1e-6


def _one_blas_thread(func):
    """Run ``func`` with BLAS on one thread: an inverse solve evaluates small matrices
    thousands of times (see :func:`pidim.surrogates.single_blas_thread`)."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with single_blas_thread():
            return func(*args, **kwargs)

    return wrapper


def _z(confidence: float) -> float:
    if not 0 < confidence < 1:
        raise PidimError(f"confidence must be between 0 and 1 (exclusive), got {confidence!r}")
    return float(stats.norm.ppf(0.5 + confidence / 2))


@dataclass(frozen=True)
class Measurement:
    """A measured value with the half-width ``pm`` of its ``confidence`` interval.

    The error is taken as normal: ``sd = pm / z`` with ``z = 1.96`` for the
    default 95 % (Table 4 of the paper gives 95 % intervals).  ``pm = 0`` is an
    exact value.  Units: whatever the surrogate's groups expect (SI for pidim's
    groups).
    """

    value: float
    pm: float = 0.0
    confidence: float = 0.95

    def __post_init__(self):
        if not np.isfinite(self.value):
            raise PidimError(f"a measurement value must be finite, got {self.value!r}")
        if not self.pm >= 0:
            raise PidimError(f"pm (half-width of the interval) must be >= 0, got {self.pm!r}")
        _z(self.confidence)

    @property
    def sd(self) -> float:
        """Standard deviation, ``pm / z(confidence)``."""
        return self.pm / _z(self.confidence)


def _measurements(measured: Mapping) -> dict[str, Measurement]:
    return {
        k: v if isinstance(v, Measurement) else Measurement(float(v)) for k, v in measured.items()
    }


def _estimator(model):
    est = getattr(model, "estimator_", model)  # a fitted PiSurrogate
    check_is_fitted(est)
    return est


def _log_predict(model, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(ln prediction, log-space std)`` of rows ``X`` (n, p), plain arrays in the
    model's column order.  pidim's estimators take a fast path without input
    validation; for others the scikit-learn warning about missing feature names
    (a model fitted on named groups) is silenced."""
    if hasattr(model, "_log_predict"):
        return model._log_predict(np.asarray(X, dtype=float))
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="X does not have valid feature names")
        pred, std = model.predict(X, return_std=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(pred), std


def _box(model):
    """``(lo, hi, log_mask)`` of the training inputs, or ``None`` if unknown."""
    rng = getattr(model, "input_range_", None)
    if rng is None:
        return None
    mask = getattr(model, "log_mask_", np.ones(rng.shape[1], bool))
    return rng[0], rng[1], np.asarray(mask, bool)


def _margins(model, X: np.ndarray) -> np.ndarray:
    """Signed distances inside the training box (log units for logged columns,
    fractions of the range otherwise); negative means outside.  Shape (n, 2p)."""
    box = _box(model)
    if box is None:
        return np.zeros((len(X), 0))
    lo, hi, logm = box
    width = np.where(hi > lo, hi - lo, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        low = np.where(logm, np.log(X) - np.log(lo), (X - lo) / width)
        high = np.where(logm, np.log(hi) - np.log(X), (hi - X) / width)
    return np.nan_to_num(np.hstack([low, high]), nan=-np.inf)


# --- results -------------------------------------------------------------------


@dataclass
class InverseResult:
    """Outcome of an inverse solve.

    Attributes:
        names: parameter names.
        estimate: parameter values (linear space); for ``"unreachable"``, the
            nearest reachable parameters.
        status: ``"ok"`` (every target matched within its ``confidence``
            interval, inputs inside the training data) or ``"unreachable"``.
        message: plain-text explanation (names the target and the range the
            data cover when unreachable).
        success: whether the optimiser converged.
        misfit: ``chi2 = sum((ln pred - ln target) / s)^2`` at the estimate.
        target_names, targets: the targets at the estimate (the surrogate
            outputs they must match, linear space).
        predicted, predicted_std: surrogate predictions at the estimate
            (linear) and their log-space std.
        interval: Monte Carlo percentile interval, shape ``(n_params, 2)``, or
            ``None`` without draws.
        samples: the kept Monte Carlo estimates, ``(n_kept, n_params)``.
        n_draws, n_unreachable_draws: draws made, draws left out because they
            could not be matched (or failed).
    """

    names: tuple[str, ...]
    estimate: np.ndarray
    status: str
    message: str
    success: bool
    misfit: float
    target_names: tuple[str, ...]
    targets: np.ndarray
    predicted: np.ndarray
    predicted_std: np.ndarray
    confidence: float = 0.95
    interval: np.ndarray | None = None
    samples: np.ndarray | None = field(default=None, repr=False)
    n_draws: int = 0
    n_unreachable_draws: int = 0

    @property
    def ok(self) -> bool:
        """``status == "ok"``."""
        return self.status == "ok"

    def as_dict(self) -> dict[str, float]:
        """Parameter name -> estimate."""
        return {n: float(v) for n, v in zip(self.names, self.estimate)}

    def summary(self, digits: int = 4) -> str:
        """Readable multi-line summary."""
        lines = [f"status: {self.status}" + (f" ({self.message})" if self.message else "")]
        for i, n in enumerate(self.names):
            text = f"  {n} = {self.estimate[i]:.{digits}g}"
            if self.interval is not None:
                lo, hi = self.interval[i]
                text += f"  [{lo:.{digits}g}, {hi:.{digits}g}] ({self.confidence:.0%}, MC)"
            lines.append(text)
        for n, t, p, s in zip(self.target_names, self.targets, self.predicted, self.predicted_std):
            lines.append(
                f"  {n}: target {t:.{digits}g}, predicted {p:.{digits}g} (log-space std {s:.2g})"
            )
        return "\n".join(lines)


def _percentiles(samples: np.ndarray, confidence: float) -> np.ndarray:
    tail = 50 * (1 - confidence)
    return np.percentile(samples, [tail, 100 - tail], axis=0).T


# --- closed forms ----------------------------------------------------------------


def invert_power_law(model, y, *, check_coverage: bool = True) -> np.ndarray:
    """``x = (y / C1) ** (1 / C2)`` for a fitted one-input :class:`~pidim.PowerLaw`.

    From ``y = C1 x^C2``: ``ln y = ln C1 + C2 ln x``, so
    ``ln x = (ln y - ln C1) / C2``.

    Args:
        model: fitted ``PowerLaw`` with one input (or a ``PiSurrogate`` of one).
        y: target output(s), linear space, positive.
        check_coverage: raise when an ``x`` falls outside the training inputs.

    Raises:
        PidimError: for a multi-input law, ``y <= 0``, ``C2 = 0``, or an ``x``
            outside the training range (pass ``check_coverage=False`` to
            extrapolate deliberately).
    """
    model = _estimator(model)
    if getattr(model, "coef_", np.zeros(2)).size != 1:
        raise PidimError(
            "invert_power_law needs a fitted PowerLaw with exactly one input; "
            "use solve_power_law or solve_inverse for several inputs"
        )
    y = np.asarray(y, dtype=float)
    if np.any(~(y > 0)):
        raise PidimError(f"y must be positive to invert a power law, got min {y.min():.6g}")
    if model.c2_ == 0:
        raise PidimError("C2 = 0: the power law is constant and cannot be inverted")
    x = np.exp((np.log(y) - model.intercept_) / model.c2_)
    lo, hi = model.input_range_[:, 0]
    if check_coverage and np.any((x < lo * (1 - BOX_TOL)) | (x > hi * (1 + BOX_TOL))):
        raise PidimError(
            f"y needs x in [{x.min():.6g}, {x.max():.6g}], outside the training range "
            f"[{lo:.6g}, {hi:.6g}]: outside what the data cover (pass check_coverage=False "
            "to extrapolate deliberately)"
        )
    return x


def _with_power(item) -> tuple[PiGroup, float]:
    group, power = item if isinstance(item, tuple) else (item, 1.0)
    if not isinstance(group, PiGroup):
        raise PidimError(f"expected a PiGroup or (PiGroup, power), got {item!r}")
    return group, float(power)


def _monomial(group: PiGroup, power: float, unknown: str, values: Mapping):
    """``(ln G0, e)`` with ``G(u)^power = G0 * u^e`` (vectorised over ``values``)."""
    e = float(group.exponents.get(unknown, 0)) * power
    base = np.asarray(group.evaluate({**values, unknown: 1.0}), dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return power * np.log(base), e


def _monomials(inputs, output, unknown, values):
    pairs = [_monomial(g, k, unknown, values) for g, k in inputs]
    ln_y0, q = _monomial(*output, unknown, values)
    return [a for a, _ in pairs], np.array([e for _, e in pairs]), ln_y0, q


def _ln_unknown(intercept, coef, ln_x0, p, ln_y0, q):
    """``ln u`` of the closed form (broadcasts over draws of the coefficients)."""
    cols = [np.asarray(coef)[..., i] for i in range(len(p))]
    num = intercept + sum(c * x for c, x in zip(cols, ln_x0)) - ln_y0
    den = q - sum(c * pi for c, pi in zip(cols, p))
    return num / den


def _check_solvable(coef, p, q, unknown):
    slope = q - float(np.dot(coef, p))
    scale = abs(q) + float(np.abs(coef * p).sum())
    if scale == 0 or abs(slope) <= 1e-12 * scale:
        raise PidimError(
            f"{unknown!r} cannot be solved for: its exponents cancel (output exponent {q:g} "
            f"equals sum(a_i * input exponent) = {q - slope:g}), so every value of {unknown} "
            "gives the same misfit"
        )


def _feasible_ln_u(model, ln_x0, p) -> tuple[float, float]:
    """Interval of ln u keeping every input inside the training range (nan if none)."""
    lo, hi = np.log(model.input_range_)
    low, high = -np.inf, np.inf
    for i, (x0, pi) in enumerate(zip(ln_x0, p)):
        if pi == 0:
            if not lo[i] - BOX_TOL <= x0 <= hi[i] + BOX_TOL:
                return np.nan, np.nan
            continue
        a, b = sorted([(lo[i] - x0) / pi, (hi[i] - x0) / pi])
        low, high = max(low, a), min(high, b)
    return (low, high) if low <= high + BOX_TOL else (np.nan, np.nan)


def _log_sd_power_law(coef, inputs, output, meas) -> float:
    """Log-space sd of the residual ``ln C1 + sum a_i ln X_i - ln Y`` from the measurements."""
    var = 0.0
    for name, m in meas.items():
        d = sum(a * k * float(g.exponents.get(name, 0)) for a, (g, k) in zip(coef, inputs))
        d -= output[1] * float(output[0].exponents.get(name, 0))
        var += (d * m.sd / m.value) ** 2
    return float(np.sqrt(var))


def _nominal(data: Mapping) -> tuple[dict, dict[str, Measurement]]:
    meas = {k: v for k, v in data.items() if isinstance(v, Measurement)}
    values = {k: (v.value if isinstance(v, Measurement) else v) for k, v in data.items()}
    return values, meas


def solve_power_law(
    model,
    inputs: Sequence,
    output,
    unknown: str,
    data: Mapping,
    *,
    n_draws: int = 0,
    confidence: float = 0.95,
    random_state=None,
    parameter_uncertainty: bool = True,
    rtol: float = 1e-6,
) -> InverseResult:
    """Closed-form inverse of a power law whose groups are monomials in the unknown.

    The fitted law is ``Y = C1 prod_i X_i^a_i`` (``ln C1 = intercept_``,
    ``a = coef_``).  Each input group and the output group, raised to its power
    ``k`` (``K`` of the paper, or 1), is a monomial in the unknown ``u``:
    ``X_i(u) = X_i0 u^p_i`` and ``Y(u) = Y0 u^q``, where ``p_i = k_i e_i`` and
    ``q = k_Y e_Y`` with ``e`` the exponent of ``u`` in the group
    (:attr:`PiGroup.exponents`), and ``X_i0``, ``Y0`` the groups evaluated with
    ``u = 1`` (SI).  Taking logs of ``Y(u) = C1 prod X_i(u)^a_i``::

        ln Y0 + q ln u = ln C1 + sum_i a_i (ln X_i0 + p_i ln u)
        ln u = (ln C1 + sum_i a_i ln X_i0 - ln Y0) / (q - sum_i a_i p_i)

    For the paper (``Pi_rho_sK = C1 Pi_alpha_sK^C2``, surface energy ``w`` in
    both groups): ``p = -K/2``, ``q = K``, so
    ``ln w = (ln C1 + C2 ln X0 - ln Y0) / (K (1 + C2/2))``.

    Args:
        model: fitted :class:`~pidim.PowerLaw` (or ``PiSurrogate`` of one).
        inputs: the input groups in the model's column order, each a
            ``PiGroup`` or ``(PiGroup, power)``.
        output: the output group, ``PiGroup`` or ``(PiGroup, power)``.
        unknown: name of the unknown variable (a variable of the groups).
        data: values of every other variable of the groups (SI floats or pint
            quantities, or :class:`Measurement` for measured ones, in SI).
        n_draws: Monte Carlo draws for the interval (0: none).  Each draw
            samples every ``Measurement`` (normal, ``sd = pm / 1.96``) and, when
            ``parameter_uncertainty``, the law's ``(ln C1, a)`` from a normal
            with covariance ``cov_``.
        confidence: level of the Monte Carlo interval.
        random_state: seed of the draws.
        rtol: floor of the log-space residual scale in ``misfit``.

    Returns:
        :class:`InverseResult`; ``"unreachable"`` when ``u`` would put an input
        group outside the training range, with the nearest reachable ``u`` (the
        end of the feasible range) and its predictions.

    Raises:
        PidimError: if the exponents of ``u`` cancel (not solvable), or no ``u``
            puts the inputs inside the training range.
    """
    model = _estimator(model)
    inputs = [_with_power(g) for g in inputs]
    output = _with_power(output)
    if len(inputs) != model.coef_.size:
        raise PidimError(
            f"the power law has {model.coef_.size} input(s) but {len(inputs)} "
            "input group(s) were given"
        )
    if not any(unknown in g.exponents for g, _ in [*inputs, output]):
        raise PidimError(f"the unknown {unknown!r} appears in none of the groups")
    values, meas = _nominal(data)
    ln_x0, p, ln_y0, q = _monomials(inputs, output, unknown, values)
    _check_solvable(model.coef_, p, q, unknown)
    ln_u = float(_ln_unknown(model.intercept_, model.coef_, ln_x0, p, ln_y0, q))
    low, high = _feasible_ln_u(model, ln_x0, p)
    if np.isnan(low):
        raise PidimError(
            f"no value of {unknown!r} puts the input groups inside the training "
            "range: the other data lie outside what the training data cover"
        )
    ln_est = float(np.clip(ln_u, low, high))
    ln_pred, std = _log_predict(model, np.exp(np.asarray(ln_x0) + p * ln_est)[None, :])
    pred = np.exp(ln_pred)
    target = float(np.exp(ln_y0 + q * ln_est))
    scale = max(_log_sd_power_law(model.coef_, inputs, output, meas), rtol)
    reachable = abs(ln_est - ln_u) <= BOX_TOL
    name = (output[0].name or str(output[0].expr)) + (f"^{output[1]:g}" if output[1] != 1 else "")
    message = (
        ""
        if reachable
        else (
            f"target {name} needs {unknown} = {np.exp(ln_u):.6g}, which puts the inputs outside "
            f"the training data (for these data they cover {unknown} in [{np.exp(low):.6g}, "
            f"{np.exp(high):.6g}]); nearest reachable: {unknown} = {np.exp(ln_est):.6g}, "
            f"predicted {name} = {pred[0]:.6g} against the target {target:.6g}"
        )
    )
    result = InverseResult(
        names=(unknown,),
        estimate=np.array([np.exp(ln_est)]),
        status="ok" if reachable else "unreachable",
        message=message,
        success=True,
        misfit=float(((np.log(pred[0]) - np.log(target)) / scale) ** 2),
        target_names=(name,),
        targets=np.array([target]),
        predicted=pred,
        predicted_std=std,
        confidence=confidence,
    )
    if n_draws:
        _power_law_draws(
            result,
            model,
            inputs,
            output,
            unknown,
            values,
            meas,
            n_draws,
            random_state,
            parameter_uncertainty,
        )
    return result


def _power_law_draws(
    result,
    model,
    inputs,
    output,
    unknown,
    values,
    meas,
    n_draws,
    random_state,
    parameter_uncertainty,
):
    rng = np.random.default_rng(random_state)
    drawn = dict(values)
    for k, m in meas.items():
        drawn[k] = rng.normal(m.value, m.sd, n_draws)
    beta = np.r_[model.intercept_, model.coef_]
    if parameter_uncertainty and np.all(np.isfinite(model.cov_)):
        beta = rng.multivariate_normal(beta, model.cov_, n_draws)
    else:
        beta = np.broadcast_to(beta, (n_draws, beta.size))
    with np.errstate(divide="ignore", invalid="ignore"):
        ln_x0, p, ln_y0, q = _monomials(inputs, output, unknown, drawn)
        ln_u = np.broadcast_to(_ln_unknown(beta[:, 0], beta[:, 1:], ln_x0, p, ln_y0, q), (n_draws,))
        ln_x = np.column_stack(
            [np.broadcast_to(x, (n_draws,)) + pi * ln_u for x, pi in zip(ln_x0, p)]
        )
    lo, hi = np.log(model.input_range_)
    keep = np.isfinite(ln_u) & np.all((ln_x >= lo - BOX_TOL) & (ln_x <= hi + BOX_TOL), axis=1)
    result.samples = np.exp(ln_u[keep])[:, None]
    result.n_draws = n_draws
    result.n_unreachable_draws = int(n_draws - keep.sum())
    if keep.any():
        result.interval = _percentiles(result.samples, result.confidence)


# --- the general problem ------------------------------------------------------------

GroupsOf = Callable[[np.ndarray, Mapping[str, float]], tuple[Sequence, Sequence]]


@dataclass
class InverseProblem:
    """Parameters to find, the fitted surrogates they feed, and the measurements.

    Args:
        models: fitted estimators, one per target (``PiSurrogate`` accepted).
        groups_of: ``groups_of(params, measured) -> (rows, targets)``: for the
            parameter vector ``params`` (linear, shape ``(n_params,)``) and the
            measured values (name -> float), the input row of each model (1-D,
            in the model's column order and linear space) and the value its
            output must reach (linear, positive).  The unknowns may sit in the
            inputs, in the targets, or both; so may measured values.
        measured: name -> :class:`Measurement` (or a float: exact).
        bounds: ``(low, high)`` per parameter (linear).  Keep them within the
            training data; independently, no model is trusted outside the box
            its training inputs cover (``input_range_``).
        names: parameter names (default ``p0, p1, ...``).
        target_names: target names (default: the models' output names when
            known, else ``y0, y1, ...``).
        log_params: search, grid and differentiate in ``ln p`` (needs
            positive bounds); else in ``p / (high - low)``.
        rtol: floor of each target's log-space scale ``s_j``.
        confidence: level of the "target reached" decision, of Monte Carlo
            intervals and of confidence regions.
    """

    models: Sequence
    groups_of: GroupsOf
    measured: Mapping
    bounds: Sequence
    names: Sequence[str] | None = None
    target_names: Sequence[str] | None = None
    log_params: bool = True
    rtol: float = 1e-6
    confidence: float = 0.95

    def __post_init__(self):
        default = [getattr(m, "output_name", None) or f"y{j}" for j, m in enumerate(self.models)]
        self.models = tuple(_estimator(m) for m in self.models)
        if not self.models:
            raise PidimError("an InverseProblem needs at least one fitted model")
        self.measured = _measurements(self.measured)
        b = np.asarray(self.bounds, dtype=float)
        if b.ndim != 2 or b.shape[1] != 2 or not np.all(b[:, 0] < b[:, 1]):
            raise PidimError(
                f"bounds must be a sequence of (low, high) with low < high, got {self.bounds!r}"
            )
        if self.log_params and np.any(b <= 0):
            raise PidimError(
                "log_params=True needs positive bounds; use log_params=False for "
                "parameters that can be zero or negative"
            )
        self.bounds = b
        d = len(b)
        self.names = (
            tuple(self.names) if self.names is not None else tuple(f"p{i}" for i in range(d))
        )
        if len(self.names) != d:
            raise PidimError(f"{len(self.names)} names for {d} parameters")
        self.target_names = tuple(self.target_names if self.target_names is not None else default)
        if len(self.target_names) != len(self.models):
            raise PidimError(f"{len(self.target_names)} target names for {len(self.models)} models")
        _z(self.confidence)

    @property
    def n_params(self) -> int:
        return len(self.bounds)

    def _theta(self, p):
        p = np.asarray(p, dtype=float)
        return np.log(p) if self.log_params else p / self._width

    def _params(self, theta):
        theta = np.asarray(theta, dtype=float)
        return np.exp(theta) if self.log_params else theta * self._width

    @property
    def _width(self):
        return self.bounds[:, 1] - self.bounds[:, 0]

    @property
    def _theta_bounds(self):
        return self._theta(self.bounds[:, 0]), self._theta(self.bounds[:, 1])

    def nominal(self) -> dict[str, float]:
        """Measured values (name -> value)."""
        return {k: m.value for k, m in self.measured.items()}

    def rows_targets(self, params, values=None) -> tuple[list[np.ndarray], np.ndarray]:
        """``groups_of`` checked: one 1-D row per model and one positive target per model."""
        rows, targets = self.groups_of(
            np.asarray(params, dtype=float), self.nominal() if values is None else values
        )
        rows = [np.atleast_1d(np.asarray(r, dtype=float)).ravel() for r in rows]
        targets = np.atleast_1d(np.asarray(targets, dtype=float)).ravel()
        if len(rows) != len(self.models) or len(targets) != len(self.models):
            raise PidimError(
                f"groups_of must return one input row and one target per model "
                f"({len(self.models)}), got {len(rows)} rows, {len(targets)} targets"
            )
        return rows, targets


@dataclass
class _Eval:
    ln_pred: np.ndarray  # (n, m)
    ln_target: np.ndarray  # (n, m)
    std: np.ndarray  # (n, m)
    margin: np.ndarray  # (n,): smallest signed distance inside the training boxes

    def residual(self, scales, xi=None):
        shift = 0.0 if xi is None else xi * self.std
        with np.errstate(invalid="ignore"):
            r = (self.ln_pred + shift - self.ln_target) / scales
        return np.where(np.isfinite(r), r, 1e8)


def _evaluate(problem: InverseProblem, P, values) -> _Eval:
    """Evaluate every model at the parameter rows ``P`` (n, d), batched per model."""
    P = np.atleast_2d(P)
    per_point = [problem.rows_targets(p, values) for p in P]
    ln_pred, std, margins = [], [], []
    for j, model in enumerate(problem.models):
        X = np.array([rows[j] for rows, _ in per_point])
        ok = np.all(np.isfinite(X), axis=1)
        lp, s = np.full(len(X), np.nan), np.full(len(X), np.nan)
        if ok.any():
            with np.errstate(divide="ignore", invalid="ignore"):
                lp[ok], s[ok] = _log_predict(model, X[ok])
        ln_pred.append(lp)
        std.append(s)
        m = _margins(model, X)
        margins.append(m.min(axis=1) if m.size else np.full(len(X), np.inf))
    with np.errstate(divide="ignore", invalid="ignore"):
        ln_t = np.log(np.array([t for _, t in per_point]))
    return _Eval(
        np.column_stack(ln_pred),
        ln_t,
        np.column_stack(std),
        np.min(np.column_stack(margins), axis=1),
    )


def _scales(problem: InverseProblem, params, values) -> np.ndarray:
    """Log-space sd of each residual from the measurement sds (central differences),
    floored at ``rtol``."""

    def raw(v):
        e = _evaluate(problem, params, v)
        return (e.ln_pred - e.ln_target)[0]

    var = np.zeros(len(problem.models))
    for k, m in problem.measured.items():
        if m.sd == 0:
            continue
        h = 1e-3 * m.sd
        up, down = dict(values), dict(values)
        up[k], down[k] = values[k] + h, values[k] - h
        var += ((raw(up) - raw(down)) / (2 * h) * m.sd) ** 2
    return np.maximum(np.nan_to_num(np.sqrt(var)), problem.rtol)


def _chi2(problem, theta, values, scales, xi=None) -> float:
    r = _evaluate(problem, problem._params(theta), values).residual(scales, xi)[0]
    return float(r @ r)


def _least_squares(problem, theta0, values, scales, xi=None, tol=1e-12):
    lo, hi = problem._theta_bounds

    def fun(theta):
        return _evaluate(problem, problem._params(theta), values).residual(scales, xi)[0]

    return optimize.least_squares(
        fun,
        np.clip(theta0, lo, hi),
        bounds=(lo, hi),
        xtol=tol,
        ftol=tol,
        gtol=tol,
        max_nfev=200 * len(lo),
    )


def _margin(problem, params, values) -> float:
    """Smallest signed distance of the model inputs inside their training boxes."""
    rows, _ = problem.rows_targets(params, values)
    m = [_margins(model, row[None, :])[0] for model, row in zip(problem.models, rows)]
    m = np.concatenate(m)
    return float(m.min()) if m.size else np.inf


def _constrained(problem, theta0, values, scales):
    """Least misfit with every model input inside its training box (SLSQP)."""
    lo, hi = problem._theta_bounds
    c0 = max(_chi2(problem, theta0, values, scales), 1.0)

    def inside(theta):
        return np.atleast_1d(_margin(problem, problem._params(theta), values))

    return optimize.minimize(
        lambda t: _chi2(problem, t, values, scales) / c0,
        theta0,
        method="SLSQP",
        bounds=list(zip(lo, hi)),
        constraints=[{"type": "ineq", "fun": inside}],
        options={"ftol": 1e-14, "maxiter": 500},
    )


def _grid(problem, n_grid: int) -> np.ndarray:
    lo, hi = problem._theta_bounds
    axes = [np.linspace(a, b, n_grid) for a, b in zip(lo, hi)]
    return np.array(list(itertools.product(*axes)))


def _reached(problem, e: _Eval, scales) -> np.ndarray:
    return np.abs(e.residual(scales)[0]) <= _z(problem.confidence)


def _message(problem, params, e: _Eval, scales) -> str:
    reached = _reached(problem, e, scales)
    at = ", ".join(f"{n} = {v:.6g}" for n, v in zip(problem.names, params))
    parts = []
    for j in np.flatnonzero(~reached):
        model, name = problem.models[j], problem.target_names[j]
        covered = getattr(model, "output_range_", None)
        target = np.exp(e.ln_target[0, j])
        nearest = f"nearest reachable prediction {np.exp(e.ln_pred[0, j]):.6g}"
        if covered is not None and covered[0] <= target <= covered[1] and len(reached) > 1:
            parts.append(
                f"target {name} = {target:.6g} lies inside the training outputs "
                f"[{covered[0]:.6g}, {covered[1]:.6g}] but is not met together with the "
                f"other targets within the bounds and the training data: {nearest} (the "
                f"targets conflict in these data, or the surrogate is too coarse there)"
            )
            continue
        cover = (
            f"; the training outputs cover [{covered[0]:.6g}, {covered[1]:.6g}]"
            if covered is not None
            else ""
        )
        parts.append(
            f"target {name} = {target:.6g} is not reachable within "
            f"the bounds and the training data: {nearest}{cover}"
        )
    if parts:
        edge = [
            n
            for n, v, (a, b) in zip(problem.names, params, problem.bounds)
            if np.isclose(v, a, rtol=1e-6) or np.isclose(v, b, rtol=1e-6)
        ]
        where = f" at {at}" + (f" ({', '.join(edge)} at its bound)" if edge else "")
        if e.margin[0] <= BOX_TOL:
            where += " (inputs at the edge of the training data)"
        return "; ".join(parts) + where
    if e.margin[0] < -BOX_TOL:
        return f"the solution {at} puts the model inputs outside the training data"
    return ""


def _build(problem, theta, values, scales, success) -> InverseResult:
    params = problem._params(theta)
    e = _evaluate(problem, params, values)
    ok = bool(np.all(_reached(problem, e, scales)) and e.margin[0] >= -BOX_TOL)
    r = e.residual(scales)[0]
    return InverseResult(
        names=tuple(problem.names),
        estimate=params,
        status="ok" if ok else "unreachable",
        message=_message(problem, params, e, scales),
        success=bool(success),
        misfit=float(r @ r),
        target_names=tuple(problem.target_names),
        targets=np.exp(e.ln_target[0]),
        predicted=np.exp(e.ln_pred[0]),
        predicted_std=e.std[0],
        confidence=problem.confidence,
    )


def _best_start_points(problem, values, scales, n_grid, n_starts):
    grid = _grid(problem, n_grid)
    e = _evaluate(problem, problem._params(grid), values)
    r = e.residual(scales)
    chi2 = np.einsum("ij,ij->i", r, r)
    feasible = e.margin >= -BOX_TOL
    order = (
        np.argsort(np.where(feasible, chi2, np.inf))[:n_starts]
        if feasible.any()
        else np.argsort(-e.margin)[:n_starts]
    )
    return grid[order]


def _search(problem, values, scales, starts):
    """Best feasible point: least squares from each start, then SLSQP on the training
    box when no unconstrained solution stays inside it or reaches the targets."""
    best, best_chi2, success = None, np.inf, False
    for t0 in starts:
        sol = _least_squares(problem, t0, values, scales)
        e = _evaluate(problem, problem._params(sol.x), values)
        chi2 = float(np.sum(e.residual(scales) ** 2))
        if e.margin[0] >= -BOX_TOL and chi2 < best_chi2:
            best, best_chi2, success = sol.x, chi2, sol.status > 0
    reached = best is not None and np.all(
        _reached(problem, _evaluate(problem, problem._params(best), values), scales)
    )
    if not reached:
        # from the best feasible least-squares point, else from the best feasible start
        for t0 in ([best] if best is not None else []) + [starts[0]]:
            sol = _constrained(problem, t0, values, scales)
            e = _evaluate(problem, problem._params(sol.x), values)
            chi2 = float(np.sum(e.residual(scales) ** 2))
            if e.margin[0] >= -BOX_TOL and chi2 < best_chi2:
                best, best_chi2, success = sol.x, chi2, bool(sol.success)
    if best is None:
        raise PidimError(
            "no parameters inside the bounds put the model inputs inside the "
            "training data: check the bounds and groups_of"
        )
    return best, success


@_one_blas_thread
def solve_inverse(
    problem: InverseProblem,
    *,
    n_grid: int = 7,
    n_starts: int = 3,
    n_draws: int = 0,
    random_state=None,
    surrogate_uncertainty: bool = True,
) -> InverseResult:
    """Parameters minimising the weighted log-space misfit, inside the bounds.

    The misfit ``chi2 = sum_j ((ln pred_j - ln target_j) / s_j)^2`` is first
    evaluated on a grid of ``n_grid`` points per parameter (log-spaced when
    ``log_params``); ``scipy.optimize.least_squares`` (with bounds) starts from
    the ``n_starts`` best grid points whose model inputs lie inside the training
    data.  If no such solution reaches the targets, SLSQP minimises the misfit
    with the inputs constrained to the training box: the result is then the
    nearest reachable point, with ``status == "unreachable"``.  The scales
    ``s_j`` are computed at the centre of the bounds, then again at the
    estimate, which is refined once.

    Monte Carlo (``n_draws > 0``): each draw samples every measurement
    (normal, ``sd = pm / 1.96``) and, with ``surrogate_uncertainty``, shifts
    each surrogate's ``ln`` prediction by ``xi_j * std_j(p)`` with one
    ``xi_j ~ N(0, 1)`` per model and draw (an error band fully correlated over
    the parameters), then re-solves from the estimate.  For as many targets as
    parameters, a draw whose targets cannot be matched within the training
    data is left out and counted in ``n_unreachable_draws``.  ``interval`` holds
    the percentile interval at ``problem.confidence``.
    """
    values = problem.nominal()
    lo, hi = problem._theta_bounds
    scales = _scales(problem, problem._params((lo + hi) / 2), values)
    starts = _best_start_points(problem, values, scales, n_grid, n_starts)
    theta, success = _search(problem, values, scales, starts)
    scales = _scales(problem, problem._params(theta), values)
    theta, success = _search(problem, values, scales, [theta])
    result = _build(problem, theta, values, scales, success)
    if n_draws:
        _draws(problem, result, scales, n_draws, random_state, surrogate_uncertainty)
    return result


def _draws(problem, result, scales, n_draws, random_state, surrogate_uncertainty):
    rng = np.random.default_rng(random_state)
    theta0 = problem._theta(result.estimate)
    square = len(problem.models) <= problem.n_params
    kept = []
    for _ in range(n_draws):
        values = {
            k: (rng.normal(m.value, m.sd) if m.sd > 0 else m.value)
            for k, m in problem.measured.items()
        }
        xi = rng.standard_normal(len(problem.models)) if surrogate_uncertainty else None
        sol = _least_squares(problem, theta0, values, scales, xi, tol=1e-8)
        e = _evaluate(problem, problem._params(sol.x), values)
        matched = np.all(np.abs(e.residual(scales, xi)[0]) <= _z(problem.confidence))
        if e.margin[0] >= -BOX_TOL and (matched or not square):
            kept.append(problem._params(sol.x))
    result.n_draws = n_draws
    result.n_unreachable_draws = n_draws - len(kept)
    if kept:
        result.samples = np.array(kept)
        result.interval = _percentiles(result.samples, problem.confidence)


# --- identifiability ----------------------------------------------------------------


@dataclass
class Identifiability:
    """What the targets determine about the parameters, at an estimate.

    Attributes:
        names: parameter names.
        jacobian: ``d (r_j / s_j) / d theta_k`` at the estimate, ``(m, d)``, with
            ``theta = ln p`` (or ``p / (high - low)`` without ``log_params``).
        singular_values: of the Jacobian, descending.
        condition_number: largest / smallest singular value (``inf`` when the
            smallest is 0, e.g. with fewer targets than parameters).
        directions: right singular vectors (rows), in the same order.
        profiles: name -> ``(values, chi2)``: for each grid value of that
            parameter, the least misfit over the others.
        threshold: ``chi2`` quantile (1 dof) at the problem's confidence.
        intervals: per parameter, the profile interval ``(low, high)`` around the estimate
            where the profile stays within ``threshold`` of the minimum (its ends
            interpolated between the ``n_profile`` grid points).
        closed: per parameter, ``(below, above)``: whether the profile rises above
            ``threshold`` before the lower and before the upper bound.
        identified: per parameter, whether its profile interval is closed on both sides
            within the bounds (an estimate on a bound counts as closed on that side).
        verdict: plain-language conclusion.
    """

    names: tuple[str, ...]
    jacobian: np.ndarray
    singular_values: np.ndarray
    condition_number: float
    directions: np.ndarray
    profiles: dict
    threshold: float
    intervals: tuple[tuple[float, float], ...]
    closed: tuple[tuple[bool, bool], ...]
    identified: tuple[bool, ...]
    verdict: str


def _jacobian(problem, theta, values, scales, h=1e-4):
    cols = []
    for k in range(len(theta)):
        step = np.zeros_like(theta)
        step[k] = h
        up = _evaluate(problem, problem._params(theta + step), values).residual(scales)[0]
        down = _evaluate(problem, problem._params(theta - step), values).residual(scales)[0]
        cols.append((up - down) / (2 * h))
    return np.column_stack(cols)


def _profile(problem, k, theta_est, values, scales, n_profile):
    lo, hi = problem._theta_bounds
    grid = np.linspace(lo[k], hi[k], n_profile)
    others = [i for i in range(len(theta_est)) if i != k]
    chi2 = np.empty(n_profile)
    start = theta_est[others]
    for i, t in enumerate(grid):

        def full(rest, t=t):
            theta = np.empty(len(theta_est))
            theta[k], theta[others] = t, rest
            return theta

        if others:
            sol = optimize.least_squares(
                lambda rest: _evaluate(problem, problem._params(full(rest)), values).residual(
                    scales
                )[0],
                np.clip(start, lo[others], hi[others]),
                bounds=(lo[others], hi[others]),
                xtol=1e-10,
                ftol=1e-10,
            )
            start = sol.x
            chi2[i] = _chi2(problem, full(sol.x), values, scales)
        else:
            chi2[i] = _chi2(problem, full(np.empty(0)), values, scales)
    return problem._params(np.outer(grid, np.ones(len(theta_est))))[:, k], chi2


def _combination(problem, direction) -> str:
    v = direction / direction[np.argmax(np.abs(direction))]
    if problem.log_params:
        return " * ".join(f"{n}^{c:.2f}" for n, c in zip(problem.names, v) if abs(c) > 1e-3)
    return " + ".join(f"{c:.2f}*{n}" for n, c in zip(problem.names, v) if abs(c) > 1e-3)


def _profile_interval(grid, chi2, estimate, misfit, threshold, log):
    """The interval around ``estimate`` where the profile stays within ``threshold`` of its
    minimum, its ends interpolated between grid points (in log space when ``log``); and
    whether it ends before each bound, ``(below, above)``. The estimate, with its misfit,
    is a point of the profile."""
    t = np.log(np.r_[grid, estimate]) if log else np.r_[grid, estimate]
    chi2 = np.r_[chi2, misfit]
    order = np.argsort(t, kind="stable")
    t, delta = t[order], chi2[order] - min(chi2.min(), misfit)
    at = int(np.flatnonzero(order == len(grid))[0])

    def end(step):
        i = at
        while 0 <= i + step < len(t) and delta[i + step] <= threshold:
            i += step
        if not 0 <= i + step < len(t):
            return t[i], i == at  # reached the bound (closed only if the estimate is on it)
        j = i + step
        frac = (threshold - delta[i]) / (delta[j] - delta[i])
        return t[i] + frac * (t[j] - t[i]), True

    (lo, below), (hi, above) = end(-1), end(+1)
    lo, hi = (np.exp(lo), np.exp(hi)) if log else (lo, hi)
    return (float(lo), float(hi)), (bool(below), bool(above))


def _open_sides(problem, closed) -> str:
    parts = []
    for n, (below, above) in zip(problem.names, closed):
        if not (below or above):
            parts.append(f"{n} is not bounded within its bounds")
        elif not below:
            parts.append(f"{n} has only an upper limit (its interval reaches the lower bound)")
        elif not above:
            parts.append(f"{n} has only a lower limit (its interval reaches the upper bound)")
    return "; ".join(parts)


#: condition numbers above this get a note on the weakest combination in the verdict
WEAK_CONDITION = 100.0


def _verdict(problem, closed, cond, sv, vt, max_condition, threshold) -> str:
    identified = [below and above for below, above in closed]
    rises = [below or above for below, above in closed]
    d = problem.n_params
    if d == 1:
        if identified[0]:
            return "the parameter is identified"
        if rises[0]:
            return f"not identified within the bounds: {_open_sides(problem, closed)}"
        return (
            f"{problem.names[0]} is not identified within its bounds: the misfit stays "
            f"within {threshold:.2f} of its minimum over the whole range"
        )
    deficient = cond > max_condition
    if not deficient and all(identified):
        verdict = "both parameters identified" if d == 2 else f"all {d} parameters identified"
        if cond > WEAK_CONDITION:
            verdict += (
                f", but unequally: {_combination(problem, vt[-1])} is determined "
                f"{cond:.0f} times less precisely than {_combination(problem, vt[0])}"
            )
        return verdict
    if deficient or not any(rises):
        combo = _combination(problem, vt[0])
        if d == 2:
            pair = ", ".join(problem.names)
            return (
                f"only a curve of ({pair}) pairs is identified: {combo} = const "
                f"(condition number {cond:.3g})"
            )
        rank = int(np.sum(sv > sv[0] / max_condition))
        return (
            f"only combinations of the parameters are identified (rank {rank} of {d}); "
            f"best determined: {combo} (condition number {cond:.3g})"
        )
    return f"not all parameters identified within the bounds: {_open_sides(problem, closed)}"


@_one_blas_thread
def identifiability(
    problem: InverseProblem,
    result: InverseResult,
    *,
    n_profile: int = 21,
    max_condition: float = 1e6,
) -> Identifiability:
    """Jacobian, singular values, misfit profiles and a verdict at ``result.estimate``.

    Args:
        problem: the problem that was solved.
        result: its :func:`solve_inverse` result (the estimate is used).
        n_profile: grid points per parameter for the profiles.
        max_condition: condition numbers above this count as rank deficient
            (only combinations of the parameters are determined).
    """
    values = problem.nominal()
    theta = problem._theta(result.estimate)
    scales = _scales(problem, result.estimate, values)
    jac = _jacobian(problem, theta, values, scales)
    _, sv, vt = np.linalg.svd(jac, full_matrices=True)
    sv = np.r_[sv, np.zeros(problem.n_params - len(sv))]
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    threshold = float(stats.chi2.ppf(problem.confidence, 1))
    profiles, intervals, closed = {}, [], []
    for k, n in enumerate(problem.names):
        grid, chi2 = _profile(problem, k, theta, values, scales, n_profile)
        profiles[n] = (grid, chi2)
        interval, sides = _profile_interval(
            grid, chi2, result.estimate[k], result.misfit, threshold, problem.log_params
        )
        intervals.append(interval)
        closed.append(sides)
    verdict = _verdict(problem, closed, cond, sv, vt, max_condition, threshold)
    identified = tuple(below and above for below, above in closed)
    return Identifiability(
        tuple(problem.names),
        jac,
        sv,
        cond,
        vt,
        profiles,
        threshold,
        tuple(intervals),
        tuple(closed),
        identified,
        verdict,
    )


@dataclass
class ConfidenceRegion:
    """Joint confidence region of two parameters on a grid.

    Attributes:
        names: the two parameter names (x, then y).
        x, y: grid values (linear), shapes ``(nx,)`` and ``(ny,)``.
        chi2: misfit at each grid point, ``(ny, nx)``.
        delta_chi2: ``chi2 - min``, ``(ny, nx)``.
        inside: grid points whose model inputs lie inside the training data.
        mask: ``inside & (delta_chi2 <= threshold)``: the region.
        threshold: chi-squared quantile for 2 dof at ``confidence``.
        estimate: the point estimate ``(x, y)``.
        log_params: whether the axes are logarithmic.
    """

    names: tuple[str, str]
    x: np.ndarray
    y: np.ndarray
    chi2: np.ndarray
    delta_chi2: np.ndarray
    inside: np.ndarray
    mask: np.ndarray
    threshold: float
    estimate: np.ndarray
    confidence: float
    log_params: bool


@_one_blas_thread
def confidence_region(
    problem: InverseProblem, result: InverseResult, *, n_grid: int = 41
) -> ConfidenceRegion:
    """Grid points of the 2-parameter plane with ``chi2 - chi2_min`` below the
    chi-squared quantile for 2 degrees of freedom (``problem.confidence``).

    The misfit uses the nominal measurements and the scales at the estimate;
    the grid spans the bounds (log-spaced with ``log_params``).
    """
    if problem.n_params != 2:
        raise PidimError(
            f"confidence_region needs exactly 2 parameters, the problem has "
            f"{problem.n_params}; fix the others in groups_of"
        )
    values = problem.nominal()
    scales = _scales(problem, result.estimate, values)
    lo, hi = problem._theta_bounds
    tx, ty = np.linspace(lo[0], hi[0], n_grid), np.linspace(lo[1], hi[1], n_grid)
    TX, TY = np.meshgrid(tx, ty)
    e = _evaluate(problem, problem._params(np.column_stack([TX.ravel(), TY.ravel()])), values)
    r = e.residual(scales)
    chi2 = np.einsum("ij,ij->i", r, r).reshape(TX.shape)
    delta = chi2 - min(chi2.min(), result.misfit)
    inside = (e.margin >= -BOX_TOL).reshape(TX.shape)
    threshold = float(stats.chi2.ppf(problem.confidence, 2))
    x = problem._params(np.column_stack([tx, tx]))[:, 0]
    y = problem._params(np.column_stack([ty, ty]))[:, 1]
    return ConfidenceRegion(
        tuple(problem.names),
        x,
        y,
        chi2,
        delta,
        inside,
        inside & (delta <= threshold),
        threshold,
        result.estimate.copy(),
        problem.confidence,
        problem.log_params,
    )


def plot_confidence_region(
    ax, region: ConfidenceRegion, *, color: str = "C0", label: str | None = None
):
    """Draw ``region`` on a matplotlib ``ax``: the filled region, its outline and the
    point estimate.  Needs no pyplot (works with the Agg backend).  Returns ``ax``."""
    ax.contourf(
        region.x, region.y, region.mask.astype(float), levels=[0.5, 1.5], colors=[color], alpha=0.3
    )
    if region.mask.any() and not region.mask.all():
        ax.contour(region.x, region.y, region.mask.astype(float), levels=[0.5], colors=[color])
    ax.plot(
        *region.estimate,
        marker="+",
        color=color,
        markersize=12,
        linestyle="none",
        label=label or f"estimate, {region.confidence:.0%} region",
    )
    if region.log_params:
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.set_xlabel(region.names[0])
    ax.set_ylabel(region.names[1])
    return ax
