"""Inverse problems on fitted surrogates: closed forms, least squares, Monte Carlo,
coverage and identifiability."""

import itertools
import re
import warnings

import numpy as np
import pandas as pd
import pytest
from sklearn.exceptions import ConvergenceWarning

from pidim import (
    GPSurrogate,
    InverseProblem,
    Measurement,
    PidimError,
    PowerLaw,
    confidence_region,
    identifiability,
    invert_power_law,
    paper,
    plot_confidence_region,
    solve_inverse,
    solve_power_law,
)

# --- a synthetic, paper-like calibration: w sits inside both groups, raised to K ----------

C1, C2 = 5.0561, -1.291
FIXED = {"E": 5e6, "rho": 2650.0, "A": 3e-9}
FRICTION = {"c_res": 0.5, "mu_s": 0.4, "mu_r": 0.1}
K = float(paper.k_factor(**FRICTION))
PI_RHO_S, PI_ALPHA_S = paper.paper_groups()


def tan_alpha(w):
    """Any smooth angle of repose for the synthetic data."""
    return 0.6 + 0.15 * np.log(w / 1e-4)


def rho_s(w, c1=C1, c2=C2, tan=None):
    """Bulk density making (w, tan_alpha, rho_s) satisfy Pi_rho_sK = c1 Pi_alpha_sK^c2."""
    tan = tan_alpha(w) if tan is None else tan
    x = paper.pi_alpha_s_k(w=w, tan_alpha_s=tan, **FIXED, **FRICTION)
    pi_rho_s = (c1 * x**c2) ** (1 / K)
    return pi_rho_s / paper.pi_rho_s(w=w, rho_s=1.0, **FIXED)


def paper_frame(w):
    frame = pd.DataFrame({"w": w, "tan_alpha_s": tan_alpha(w), "rho_s": rho_s(w), **FIXED})
    frame["Pi_alpha_sK"] = PI_ALPHA_S.evaluate(frame) ** K
    frame["Pi_rho_sK"] = PI_RHO_S.evaluate(frame) ** K
    return frame


@pytest.fixture(scope="module")
def paper_law():
    frame = paper_frame(np.logspace(-4.5, -3, 12))
    return PowerLaw().fit(frame[["Pi_alpha_sK"]], frame["Pi_rho_sK"])


def test_invert_power_law_is_exact_and_refuses_extrapolation():
    x = np.logspace(0, 2, 9)
    model = PowerLaw().fit(x[:, None], 2.0 * x**-0.5)
    np.testing.assert_allclose(invert_power_law(model, 2.0 * x**-0.5), x, rtol=1e-12)
    with pytest.raises(PidimError, match=r"outside the training range \[1, 100\]"):
        invert_power_law(model, 2.0 * 1000.0**-0.5)
    assert invert_power_law(model, 2.0 * 1000.0**-0.5, check_coverage=False) == pytest.approx(
        1000.0, rel=1e-10
    )


def test_closed_form_recovers_w_inside_both_groups_raised_to_k(paper_law):
    assert paper_law.c1_ == pytest.approx(C1, rel=1e-10)
    for w_true in (5e-5, 3.3e-4, 8e-4):
        data = {**FIXED, "tan_alpha_s": tan_alpha(w_true), "rho_s": rho_s(w_true)}
        result = solve_power_law(paper_law, [(PI_ALPHA_S, K)], (PI_RHO_S, K), "w", data)
        assert result.ok, result.message
        assert result.estimate[0] == pytest.approx(w_true, rel=1e-10)
        assert result.target_names == ("Pi_rho_s^2",)


def test_closed_form_agrees_with_the_numerical_solver(paper_law):
    w_true = 3.3e-4
    measured = {"tan_alpha_s": tan_alpha(w_true), "rho_s": rho_s(w_true)}

    def groups_of(p, m):
        values = {**FIXED, "w": p[0], **m}
        return [PI_ALPHA_S.evaluate(values) ** K], [PI_RHO_S.evaluate(values) ** K]

    problem = InverseProblem([paper_law], groups_of, measured, bounds=[(1e-5, 1e-2)], names=["w"])
    result = solve_inverse(problem)
    assert result.ok and result.names == ("w",)
    assert result.estimate[0] == pytest.approx(w_true, rel=1e-6)


def test_closed_form_refuses_exponents_that_cancel():
    # p = -K/2 and q = K: with C2 = -2 every w gives the same misfit
    x = np.logspace(10, 20, 8)
    model = PowerLaw().fit(x[:, None], 1e-3 * x**-2.0)
    data = {**FIXED, "tan_alpha_s": 0.8, "rho_s": 1500.0}
    with pytest.raises(PidimError, match="'w' cannot be solved for: its exponents cancel"):
        solve_power_law(model, [(PI_ALPHA_S, K)], (PI_RHO_S, K), "w", data)


def test_closed_form_flags_a_target_outside_the_training_data(paper_law):
    w_far = 3e-2  # the training data stop at w = 1e-3
    data = {**FIXED, "tan_alpha_s": tan_alpha(w_far), "rho_s": rho_s(w_far)}
    result = solve_power_law(paper_law, [(PI_ALPHA_S, K)], (PI_RHO_S, K), "w", data)
    assert result.status == "unreachable"
    assert "target Pi_rho_s^2 needs w = 0.03" in result.message
    assert "nearest reachable: w =" in result.message
    # Pi_alpha_s falls with w (w^-1/2): the nearest reachable w puts it at the data's minimum
    x_low = paper_law.input_range_[0, 0]
    x_est = (PI_ALPHA_S.evaluate({**data, "w": result.estimate[0]})) ** K
    assert x_est == pytest.approx(x_low, rel=1e-6)  # at the edge of the data, not beyond


def test_monte_carlo_intervals_cover_the_truth(paper_law):
    """200 synthetic calibrations, each with a freshly fitted noisy law and noisy
    measurements: the 95 % Monte Carlo interval of w covers the true w in 90-99 %."""
    rng = np.random.default_rng(7)
    w_train = np.logspace(-4.5, -3, 15)
    train = paper_frame(w_train)
    w_true, sd_tan, sd_rho = 2.5e-4, 0.01, 10.0
    hits, trials = 0, 200
    for trial in range(trials):
        y = train["Pi_rho_sK"] * np.exp(rng.normal(0, 0.03, len(train)))
        law = PowerLaw().fit(train[["Pi_alpha_sK"]], y)
        data = {
            **FIXED,
            "tan_alpha_s": Measurement(
                tan_alpha(w_true) + rng.normal(0, sd_tan), 1.959964 * sd_tan
            ),
            "rho_s": Measurement(rho_s(w_true) + rng.normal(0, sd_rho), 1.959964 * sd_rho),
        }
        result = solve_power_law(
            law, [(PI_ALPHA_S, K)], (PI_RHO_S, K), "w", data, n_draws=400, random_state=trial
        )
        assert result.n_unreachable_draws < 20
        lo, hi = result.interval[0]
        hits += lo <= w_true <= hi
    assert 0.90 <= hits / trials <= 0.99


def test_measurement_sd_is_half_width_over_1_96():
    assert Measurement(10.0, 1.96).sd == pytest.approx(1.0, rel=1e-4)
    assert Measurement(10.0, 1.645, confidence=0.90).sd == pytest.approx(1.0, rel=1e-3)
    with pytest.raises(PidimError, match="pm"):
        Measurement(1.0, -0.1)


# --- two unknowns with Gaussian processes ---------------------------------------------------


def f_alpha(p1, p2):
    return 0.8 * p1**0.6 * p2**0.2 * (1 + 0.1 * np.log(p1))


def f_rho(p1, p2):
    return 1500.0 * p1**-0.3 * p2**0.9


@pytest.fixture(scope="module")
def gp_pair():
    axis = np.geomspace(0.5, 2.0, 7)
    P = np.array(list(itertools.product(axis, axis)))
    rng = np.random.default_rng(0)
    with warnings.catch_warnings():  # near-noiseless data: the noise level hits its bound
        warnings.simplefilter("ignore", ConvergenceWarning)
        return [
            GPSurrogate(n_restarts_optimizer=1, random_state=0).fit(
                P, f(*P.T) * np.exp(rng.normal(0, 0.003, len(P)))
            )
            for f in (f_alpha, f_rho)
        ]


def _two_parameter_problem(models, targets, pm=0.03, bounds=((0.5, 2.0), (0.5, 2.0))):
    measured = {name: Measurement(value, pm * value) for name, value in targets.items()}
    return InverseProblem(
        models,
        lambda p, m: ([p, p], [m["alpha"], m["rho"]]),
        measured,
        bounds=bounds,
        names=["p1", "p2"],
        target_names=["alpha", "rho"],
    )


def test_gp_inverse_recovers_two_parameters_within_its_interval(gp_pair):
    truth = np.array([1.3, 0.8])
    problem = _two_parameter_problem(gp_pair, {"alpha": f_alpha(*truth), "rho": f_rho(*truth)})
    result = solve_inverse(problem, n_draws=40, random_state=1)
    assert result.ok, result.message
    assert result.interval.shape == (2, 2)
    sd = np.log(result.interval[:, 1] / result.interval[:, 0]) / (2 * 1.959964)
    assert np.all(sd > 0.005)  # 3 % measurements give a real spread
    assert np.all(np.abs(np.log(result.estimate / truth)) < 3 * sd)
    assert np.all((result.interval[:, 0] < truth) & (truth < result.interval[:, 1]))
    np.testing.assert_allclose(result.predicted, result.targets, rtol=1e-5)
    assert np.all(result.predicted_std < 0.01)


def test_a_target_outside_the_training_data_is_unreachable(gp_pair):
    top = f_alpha(2.0, 2.0)  # the largest alpha the training data reach
    problem = _two_parameter_problem(gp_pair, {"alpha": 3 * top, "rho": f_rho(1.0, 1.0)})
    result = solve_inverse(problem)
    assert result.status == "unreachable"
    assert "target alpha =" in result.message and "not reachable" in result.message
    assert "the training outputs cover" in result.message
    assert "at p1 = " in result.message
    assert np.all((result.estimate >= 0.5 - 1e-9) & (result.estimate <= 2 + 1e-9))
    assert result.predicted[0] == pytest.approx(top, rel=0.05)  # nearest reachable alpha
    # wide bounds do not help: the models are never evaluated outside their data
    wide = _two_parameter_problem(
        gp_pair, {"alpha": 3 * top, "rho": f_rho(1.0, 1.0)}, bounds=((0.1, 50.0), (0.1, 50.0))
    )
    far = solve_inverse(wide)
    assert far.status == "unreachable"
    assert np.all(far.estimate <= 2.0 * (1 + 1e-5)) and np.all(far.estimate >= 0.5 * (1 - 1e-5))


def test_targets_each_covered_but_conflicting_are_said_to_conflict():
    # both outputs depend on p1 p2 alone: alpha asks for p1 p2 = 1, rho for p1 p2 = 1.5
    models = [_exact_law(1, 1, 0.8), _exact_law(1, 1, 1500.0)]
    problem = _two_parameter_problem(models, {"alpha": 0.8, "rho": 1500.0 * 1.5})
    result = solve_inverse(problem)
    assert result.status == "unreachable"
    assert "lies inside the training outputs" in result.message
    assert "is not met together with the other targets" in result.message
    assert "is not reachable" not in result.message


# --- identifiability ----------------------------------------------------------------------


def _exact_law(a, b, c=1.0):
    axis = np.geomspace(0.5, 2.0, 5)
    P = np.array(list(itertools.product(axis, axis)))
    return PowerLaw().fit(P, c * P[:, 0] ** a * P[:, 1] ** b)


def test_only_a_curve_is_identified_when_only_the_product_matters():
    models = [_exact_law(1, 1, 0.8), _exact_law(2, 2, 1500.0)]
    truth = (1.2, 0.9)
    targets = {"alpha": 0.8 * (truth[0] * truth[1]), "rho": 1500.0 * (truth[0] * truth[1]) ** 2}
    problem = _two_parameter_problem(models, targets)
    result = solve_inverse(problem)
    assert result.ok
    assert np.prod(result.estimate) == pytest.approx(np.prod(truth), rel=1e-6)
    ident = identifiability(problem, result, n_profile=11)
    assert ident.condition_number > 1e6
    assert ident.verdict.startswith(
        "only a curve of (p1, p2) pairs is identified: p1^1.00 * p2^1.00 = const"
    )
    grid, chi2 = ident.profiles["p1"]
    assert np.all(chi2[grid >= 0.6] < 1e-6)  # flat wherever some p2 in bounds compensates
    region = confidence_region(problem, result, n_grid=21)
    on_curve = np.isclose(region.x[None, :] * region.y[:, None], np.prod(truth), rtol=0.01)
    assert region.mask[on_curve].all()  # the whole valley is in the region
    assert not region.mask[0, 0] and not region.mask[-1, -1]


def _near_curve_problem(truth, pm, b=(1.1, 0.9)):
    """alpha ~ p1 p2 and rho ~ p1^b1 p2^b2: nearly the same combination when b ~ (1, 1)."""
    models = [_exact_law(1, 1, 0.8), _exact_law(*b, 1500.0)]
    targets = {
        "alpha": 0.8 * truth[0] * truth[1],
        "rho": 1500.0 * truth[0] ** b[0] * truth[1] ** b[1],
    }
    return _two_parameter_problem(models, targets, pm=pm)


def test_a_profile_that_reaches_a_bound_is_not_called_identified():
    truth = (1.8, 0.6)  # p1's upper bound is 2: within the measurement's reach
    problem = _near_curve_problem(truth, pm=0.02)
    result = solve_inverse(problem)
    ident = identifiability(problem, result, n_profile=21)
    assert ident.closed == ((True, False), (True, True))
    assert ident.identified == (False, True)
    assert ident.intervals[0][1] == pytest.approx(2.0)
    assert ident.verdict == (
        "not all parameters identified within the bounds: p1 has only a lower limit "
        "(its interval reaches the upper bound)"
    )
    for (lo, hi), t in zip(ident.intervals, truth):
        assert lo < t < hi
    # tighter measurements close it
    tight = _near_curve_problem(truth, pm=0.01)
    assert identifiability(tight, solve_inverse(tight)).verdict == "both parameters identified"


def test_an_ill_conditioned_pair_is_identified_but_said_to_be_unequal():
    truth = (1.2, 0.9)
    problem = _near_curve_problem(truth, pm=1e-4, b=(1.01, 0.99))
    result = solve_inverse(problem)
    ident = identifiability(problem, result, n_profile=21)
    # rows (1, 1) and (1.01, 0.99): s1 s2 = |det| = 0.02, s1^2 + s2^2 = 4.0002, so s1/s2 = 200
    assert ident.condition_number == pytest.approx(200.0, rel=1e-3)
    assert ident.identified == (True, True)
    assert re.fullmatch(
        r"both parameters identified, but unequally: p1\^-?0\.99 \* p2\^-?1\.00 is "
        r"determined 200 times less precisely than p1\^1\.00 \* p2\^0\.99",
        ident.verdict,
    )
    for (lo, hi), t in zip(ident.intervals, truth):
        assert lo < t < hi


def test_both_parameters_identified_when_both_matter():
    models = [_exact_law(1, 1, 0.8), _exact_law(1, -1, 1500.0)]
    truth = np.array([1.2, 0.9])
    targets = {"alpha": 0.8 * truth[0] * truth[1], "rho": 1500.0 * truth[0] / truth[1]}
    problem = _two_parameter_problem(models, targets, pm=0.02)
    result = solve_inverse(problem)
    np.testing.assert_allclose(result.estimate, truth, rtol=1e-6)
    ident = identifiability(problem, result, n_profile=11)
    assert ident.verdict == "both parameters identified"
    assert ident.condition_number == pytest.approx(1.0, rel=1e-3)  # orthogonal in log space
    region = confidence_region(problem, result, n_grid=31)
    i, j = np.argmin(abs(region.y - 0.9)), np.argmin(abs(region.x - 1.2))
    assert region.mask[i, j] and 0 < region.mask.mean() < 0.1

    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    assert plot_confidence_region(ax, region) is ax
    assert ax.get_xscale() == "log" and ax.get_xlabel() == "p1"


def test_confidence_region_needs_two_parameters():
    law = PowerLaw().fit([[1.0], [1.5], [2.0]], [1.0, 1.5, 2.0])
    problem = InverseProblem([law], lambda p, m: ([p], [1.5]), {}, bounds=[(1.0, 2.0)])
    with pytest.raises(PidimError, match="exactly 2 parameters"):
        confidence_region(problem, solve_inverse(problem))


@pytest.mark.slow
def test_numerical_monte_carlo_intervals_cover_the_truth():
    """The same coverage check through solve_inverse (least squares per draw)."""
    models = [_exact_law(1, 1, 0.8), _exact_law(1, -1, 1500.0)]
    truth = np.array([1.2, 0.9])
    rng = np.random.default_rng(3)
    hits, trials = np.zeros(2), 200
    for trial in range(trials):
        targets = {
            "alpha": 0.8 * truth[0] * truth[1] * (1 + rng.normal(0, 0.01)),
            "rho": 1500.0 * truth[0] / truth[1] * (1 + rng.normal(0, 0.01)),
        }
        problem = _two_parameter_problem(models, targets, pm=0.0196)
        result = solve_inverse(problem, n_draws=100, random_state=trial)
        hits += (result.interval[:, 0] <= truth) & (truth <= result.interval[:, 1])
    assert np.all((0.90 <= hits / trials) & (hits / trials <= 0.99))
