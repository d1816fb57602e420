"""Surrogates in log space: the scikit-learn contract, PowerLaw, GPSurrogate, Π groups."""

import numpy as np
import pandas as pd
import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

import pidim
from pidim import GPSurrogate, PidimError, PiSurrogate, PowerLaw, collapse_quality, paper
from pidim.surrogates import predict_interval

Q = pidim.ureg.Quantity

# --- the scikit-learn contract -------------------------------------------------------

_ZERO = (
    "scikit-learn's positive-only test data are X - X.min(), which holds an exact 0; "
    "ln 0 is undefined, so a model fitted on ln X must reject it"
)
_ZERO_CHECKS = [
    "check_dict_unchanged",
    "check_dont_overwrite_parameters",
    "check_dtype_object",
    "check_estimators_dtypes",
    "check_estimators_fit_returns_self",
    "check_estimators_nan_inf",
    "check_estimators_overwrite_params",
    "check_estimators_pickle",
    "check_f_contiguous_array_estimator",
    "check_fit2d_1feature",
    "check_fit2d_predict1d",
    "check_fit_check_is_fitted",
    "check_fit_idempotent",
    "check_fit_score_takes_y",
    "check_methods_sample_order_invariance",
    "check_methods_subset_invariance",
    "check_n_features_in",
    "check_n_features_in_after_fitting",
    "check_pipeline_consistency",
    "check_readonly_memmap_input",
    "check_regressor_data_not_an_array",
    "check_regressors_int",
    "check_regressors_train",
    "check_supervised_y_2d",
]


def _expected_failures(estimator):
    """Every failure comes from the exact zero in the checks' 'positive' X; a GP with
    unlogged inputs (the same code otherwise) passes every check."""
    if isinstance(estimator, PowerLaw):
        return dict.fromkeys(_ZERO_CHECKS, _ZERO)
    if estimator.log_inputs is True:
        # PowerLaw refuses one sample before looking at the values; the GP can fit one
        return dict.fromkeys(_ZERO_CHECKS + ["check_fit2d_1sample"], _ZERO)
    return {}


# optimizer=None keeps the GP's kernel fixed: the checks fit 200 x 10 data many times,
# about a minute with the hyperparameter search on a busy 2-core machine.
@parametrize_with_checks(
    [PowerLaw(), GPSurrogate(optimizer=None), GPSurrogate(log_inputs=False, optimizer=None)],
    expected_failed_checks=_expected_failures,
    xfail_strict=True,
)
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)


# --- PowerLaw ---------------------------------------------------------------------


def test_power_law_recovers_noiseless_constants():
    x = np.logspace(-2, 3, 15)
    model = PowerLaw().fit(x[:, None], paper.C1 * x**paper.C2)
    assert model.c1_ == pytest.approx(paper.C1, rel=1e-10)
    assert model.c2_ == pytest.approx(paper.C2, rel=1e-10)
    assert model.r2_ == pytest.approx(1.0, abs=1e-12)
    assert model.sigma_log_ < 1e-10
    assert model.c1_interval_[0] == pytest.approx(paper.C1, rel=1e-9)


def test_power_law_several_inputs():
    rng = np.random.default_rng(1)
    X = rng.uniform(0.1, 10, (30, 2))
    y = 2.5 * X[:, 0] ** 0.5 * X[:, 1] ** -1.5
    model = PowerLaw().fit(X, y)
    np.testing.assert_allclose(model.coef_, [0.5, -1.5], atol=1e-10)
    assert model.c1_ == pytest.approx(2.5, rel=1e-10)
    assert model.coef_interval_.shape == (2, 2)
    np.testing.assert_allclose(model.predict(X), y, rtol=1e-10)


def test_power_law_intervals_cover_the_truth_95_percent():
    rng = np.random.default_rng(2)
    x = np.logspace(0, 2, 20)[:, None]
    c1_hits = c2_hits = 0
    trials = 200
    for _ in range(trials):
        y = 3.0 * x[:, 0] ** -0.7 * np.exp(rng.normal(0, 0.1, len(x)))
        m = PowerLaw().fit(x, y)
        c1_hits += m.c1_interval_[0] <= 3.0 <= m.c1_interval_[1]
        c2_hits += m.c2_interval_[0] <= -0.7 <= m.c2_interval_[1]
    assert 0.90 <= c1_hits / trials <= 0.99
    assert 0.90 <= c2_hits / trials <= 0.99


def test_power_law_predict_std_matches_refits():
    """return_std (log space, coefficient uncertainty) equals the spread of refits.

    return_std scales with the fit's own sigma_log_; rescaled to the true scatter
    (0.2) it must match the spread of ln predictions over 200 refits."""
    rng = np.random.default_rng(3)
    x = np.logspace(0, 1, 12)[:, None]
    x_new = np.array([[0.5], [3.0], [30.0]])
    preds = []
    for _ in range(200):
        y = 2.0 * x[:, 0] ** 1.3 * np.exp(rng.normal(0, 0.2, len(x)))
        preds.append(np.log(PowerLaw().fit(x, y).predict(x_new)))
    model = PowerLaw().fit(x, y)
    _, std = model.predict(x_new, return_std=True)
    np.testing.assert_allclose(std / model.sigma_log_ * 0.2, np.std(preds, axis=0), rtol=0.12)
    assert std[2] > std[1]  # extrapolation is less certain than the middle


def test_power_law_rejects_non_positive_values_naming_the_group():
    X = pd.DataFrame({"Pi_alpha": [1.0, -2.0, 3.0]})
    with pytest.raises(PidimError, match=r"Negative values .*'Pi_alpha'.* must be\s+positive"):
        PowerLaw().fit(X, [1.0, 2.0, 3.0])
    with pytest.raises(PidimError, match=r"Zero values .*output 'Pi_rho'"):
        PowerLaw().fit(X.abs(), pd.Series([1.0, 0.0, 3.0], name="Pi_rho"))


# --- GPSurrogate ---------------------------------------------------------------------


def _gp_data(noise, n=40, seed=0):
    rng = np.random.default_rng(seed)
    X = np.exp(rng.uniform(np.log(0.5), np.log(20), (n, 2)))
    ln_y = 0.8 * np.log(X[:, 0]) - 0.3 * np.log(X[:, 1]) + 0.2 * np.sin(np.log(X[:, 1]))
    return X, np.exp(ln_y + rng.normal(0, noise, n)), ln_y


def test_gp_fits_in_log_space_and_separates_scatter():
    X, y, _ = _gp_data(noise=0.05, n=60)
    gp = GPSurrogate(random_state=0).fit(X, y)
    X_new, _, ln_true = _gp_data(noise=0.0, n=20, seed=5)
    pred, std = gp.predict(X_new, return_std=True)
    err = np.log(pred) - ln_true
    assert np.sqrt(np.mean(err**2)) < 0.05
    assert 0.03 < gp.sigma_log_ < 0.08  # the seed scatter, not in return_std
    assert np.all(std < gp.sigma_log_)  # the mean is better known than one sample
    far = gp.predict(np.array([[1e4, 1e4]]), return_std=True)[1]
    assert far[0] > 5 * std.max()  # extrapolation is flagged by a large std
    # the same posterior as scikit-learn's, less the white noise
    Z = (np.log(X_new) - gp.x_mean_) / gp.x_scale_
    mean_sk, std_sk = gp.gp_.predict(Z, return_std=True)
    np.testing.assert_allclose(np.log(pred), mean_sk * gp.y_scale_ + gp.y_mean_, rtol=1e-10)
    latent = (std_sk**2 - gp.kernel_.k2.noise_level) * gp.y_scale_**2
    np.testing.assert_allclose(std**2, latent, rtol=1e-6, atol=1e-12)


def test_predict_interval_is_multiplicative():
    X, y, _ = _gp_data(noise=0.05)
    gp = GPSurrogate(n_restarts_optimizer=0, random_state=0).fit(X, y)
    median, lower, upper, factor = predict_interval(gp, X[:3], confidence=0.95)
    _, std = gp.predict(X[:3], return_std=True)
    np.testing.assert_allclose(factor, np.exp(1.959964 * std), rtol=1e-5)
    np.testing.assert_allclose(lower * upper, median**2, rtol=1e-12)
    wide = predict_interval(gp, X[:3], scatter=True)[3]
    assert np.all(wide > factor)


def test_gp_unlogged_column_accepts_negative_values():
    rng = np.random.default_rng(4)
    X = np.column_stack([np.exp(rng.uniform(0, 2, 30)), rng.uniform(-1, 1, 30)])
    y = X[:, 0] ** 0.5 * np.exp(np.sin(2 * X[:, 1]) + rng.normal(0, 0.01, 30))
    gp = GPSurrogate(log_inputs=(True, False), n_restarts_optimizer=0, random_state=0).fit(X, y)
    assert np.allclose(gp.predict(X), y, rtol=0.03)
    with pytest.raises(PidimError, match="Negative values.*'x0'"):
        GPSurrogate(log_inputs=(True, False)).fit(-X, y)
    with pytest.raises(PidimError, match="one boolean per input column"):
        GPSurrogate(log_inputs=(True,)).fit(X, y)


# --- Π groups on data frames ------------------------------------------------------------


def _paper_frame(n=10):
    w = np.logspace(-4.5, -3, n)
    tan = 0.6 + 0.1 * np.log(w / 1e-4)
    frame = pd.DataFrame({"E": 5e6, "w": w, "rho": 2650.0, "A": 3e-9, "tan_alpha_s": tan})
    x = paper.pi_alpha_s(5e6, w, 2650.0, 3e-9, tan)
    frame["rho_s"] = 2.0 * x**-1.2 / paper.pi_rho_s(5e6, w, 2650.0, 3e-9, 1.0)
    return frame


def test_pi_surrogate_fits_groups_with_units():
    pr, pa = paper.paper_groups()
    frame = _paper_frame()
    frame_units = frame.assign(rho=[Q(2.65, "g/cm^3")] * len(frame))
    model = PiSurrogate(PowerLaw(), inputs=[pa], output=pr).fit(frame_units)
    assert model.estimator_.c1_ == pytest.approx(2.0, rel=1e-9)
    assert model.estimator_.c2_ == pytest.approx(-1.2, rel=1e-9)
    assert list(model.estimator_.feature_names_in_) == ["Pi_alpha_s"]
    np.testing.assert_allclose(model.predict(frame), pr.evaluate(frame), rtol=1e-9)
    assert repr(model) == "PiSurrogate(PowerLaw(), inputs=['Pi_alpha_s'], output='Pi_rho_s')"
    assert model.estimator.__dict__ == PowerLaw().__dict__  # the template stays unfitted


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")  # noiseless data
def test_pi_surrogate_column_inputs_and_errors():
    frame = _paper_frame().assign(x=lambda f: f.w * 1e4, y=lambda f: f.rho_s)
    gp = GPSurrogate(n_restarts_optimizer=0, random_state=0)
    model = PiSurrogate(gp, inputs=["x"], output="y").fit(frame)
    assert model.input_names == ["x"] and model.output_name == "y"
    with pytest.raises(PidimError, match="no column 'nope'"):
        PiSurrogate(PowerLaw(), inputs=["nope"], output="y").fit(frame)
    with pytest.raises(PidimError, match="not fitted"):
        PiSurrogate(PowerLaw(), inputs=["x"], output="y").predict(frame)


def test_collapse_quality_ranks_a_good_collapse_above_a_bad_one():
    rng = np.random.default_rng(6)
    x = np.exp(rng.uniform(0, 3, 40))
    y = 2.0 * x**-0.5 * np.exp(rng.normal(0, 0.02, 40))
    noise = np.exp(rng.uniform(0, 3, 40))
    good = collapse_quality(PowerLaw(), x[:, None], y, n_splits=5)
    bad = collapse_quality(PowerLaw(), noise[:, None], y, n_splits=5)
    assert good.r2_log > 0.99 > bad.r2_log
    assert good.cv_rmse_log == pytest.approx(0.02, rel=0.35)
    assert bad.cv_rmse_log > 10 * good.cv_rmse_log
    assert good.n_samples == 40 and good.n_splits == 5


def test_gp_records_hyperparameters_at_bounds_instead_of_warning():
    """An input the output does not depend on drives its length scale to the upper bound:
    the surrogate says so in ``at_bounds_`` and lets no ConvergenceWarning through."""
    import warnings

    from sklearn.exceptions import ConvergenceWarning

    rng = np.random.default_rng(0)
    X = rng.uniform(1.0, 2.0, (12, 2))
    y = np.exp(X[:, 0])
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        gp = GPSurrogate(random_state=0).fit(X, y)
    assert "length_scale[1] at upper bound" in gp.at_bounds_
    assert not any("length_scale[0]" in b for b in gp.at_bounds_)
