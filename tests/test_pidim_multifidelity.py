"""The two-level surrogate learns a cheap level's bias from a few expensive samples."""

import numpy as np
import pytest

from pidim import PidimError
from pidim.multifidelity import SizeTrend, TwoFidelity, holdout_error, size_holdout


def cheap(x):
    return 1.2 * x[:, 0] ** 0.3 * x[:, 1] ** -0.1


def expensive(x):
    """The cheap law with a bias that grows with x1: what a small scene gets wrong."""
    return 0.9 * cheap(x) * (1 + 0.3 * np.log(x[:, 1] / 1e-4))


def data(n_low=40, n_high=6, seed=0, noise=0.01):
    rng = np.random.default_rng(seed)
    X = np.column_stack(
        [
            rng.uniform(0.02, 0.3, n_low + n_high),
            np.exp(rng.uniform(np.log(1e-4), np.log(3e-3), n_low + n_high)),
        ]
    )
    level = np.r_[np.zeros(n_low), np.ones(n_high)]
    y = np.where(level == 0, cheap(X), expensive(X)) * np.exp(rng.normal(0, noise, len(level)))
    return np.column_stack([X, level]), y


def test_the_correction_beats_the_cheap_level_on_held_out_expensive_samples():
    X, y = data(n_high=8)
    two, cheap_only = holdout_error(TwoFidelity(random_state=0), X, y)
    rms = lambda e: float(np.sqrt(np.mean(e**2)))  # noqa: E731
    assert rms(cheap_only) > 0.3  # the cheap level alone is far off
    assert rms(two) < 0.35 * rms(cheap_only)


def test_prediction_std_covers_the_truth():
    X, y = data(n_high=8, seed=1)
    m = TwoFidelity(random_state=0).fit(X, y)
    Xt, _ = data(n_low=0, n_high=50, seed=2)
    pred, sd = m.predict(Xt[:, :-1], return_std=True)
    z = np.abs(np.log(pred) - np.log(expensive(Xt[:, :-1]))) / sd
    assert np.mean(z < 2.5) > 0.8
    assert m.input_range_.shape == (2, 2) and m.n_high_ == 8


@pytest.mark.parametrize(
    "bad, message",
    [
        ("level", "last column of X is the fidelity level"),
        ("few", "needs >= 3 cheap and >= 2 expensive"),
        ("negative", "every output must be > 0"),
    ],
)
def test_bad_inputs_are_named(bad, message):
    X, y = data()
    if bad == "level":
        X[0, -1] = 2
    elif bad == "few":
        X[:, -1] = 0
        X[0, -1] = 1
    else:
        y[0] = -1.0
    with pytest.raises(PidimError, match=message):
        TwoFidelity().fit(X, y)


def test_predict_takes_the_inputs_without_the_level():
    X, y = data()
    m = TwoFidelity(random_state=0).fit(X, y)
    with pytest.raises(PidimError, match="without the level column"):
        m.predict(X)


# --- the size of the experiment as one more Π group -------------------------------------


def sized(x, s, beta=-1.2):
    """A law whose log falls linearly in 1/s: the wall layer of a small scene."""
    return cheap(x) * np.exp(beta * (1.0 / s - 1.0 / 60.0))


def size_data(n=30, sizes=(9.0, 30.0), twins=5, repeats=3, seed=0, noise=0.01, tau=0.0):
    """``n`` points at the cheap size, ``twins`` of them also at the larger ones, the first
    point ``repeats`` times at each (seeds); the slope varies over the points by ``tau``."""
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(0.02, 0.3, n), np.exp(rng.uniform(-9.2, -5.8, n))])
    beta = -1.2 + tau * rng.normal(size=n)
    rows, y = [], []
    for i in range(n):
        for s in sizes if i < twins else sizes[:1]:
            for _ in range(repeats if i == 0 else 1):
                rows.append([*x[i], s])
                y.append(sized(x[i : i + 1], s, beta[i])[0] * np.exp(rng.normal(0, noise)))
    return np.array(rows), np.array(y)


def test_the_size_slope_is_recovered_and_the_prediction_moves_to_any_size():
    X, y = size_data()
    m = SizeTrend(random_state=0).fit(X, y)
    # five pairs, noise 0.01 over a step of 1/9 - 1/30 in 1/s: se ~ 0.01 sqrt(2) / 0.078 / sqrt(5)
    assert abs(m.slope_ - -1.2) < 3 * m.slope_se_ and 0.03 < m.slope_se_ < 0.1
    assert m.reference_ == 9.0 and len(m.group_slopes_) == 5
    assert abs(m.pure_error_ - 0.01) < 0.01
    x = np.array([[0.1, 5e-4, 60.0], [0.1, 5e-4, 9.0]])
    pred, sd = m.predict(x, return_std=True)
    truth = np.r_[sized(x[:1, :2], 60.0), sized(x[:1, :2], 9.0)]
    assert np.all(np.abs(np.log(pred / truth)) < 3 * sd + 0.02)
    assert sd[0] > sd[1]  # moving away from the reference size costs the slope's error


def test_a_slope_that_varies_over_the_points_widens_its_error():
    X, y = size_data(twins=8, seed=3)
    Xv, yv = size_data(twins=8, seed=3, tau=0.3)
    steady, varied = SizeTrend(random_state=0).fit(X, y), SizeTrend(random_state=0).fit(Xv, yv)
    assert varied.tau_ > 0.1 and varied.slope_se_ > 2 * steady.slope_se_


def test_one_point_at_two_sizes_gives_a_slope_but_no_spread_of_it():
    X, y = size_data(twins=1)
    m = SizeTrend(random_state=0).fit(X, y)
    assert np.isnan(m.tau_) and len(m.group_slopes_) == 1
    assert abs(m.slope_ - -1.2) < 0.1


def test_the_size_holdout_shows_what_the_trend_gains():
    X, y = size_data(twins=6)
    trend, unshifted, points = size_holdout(SizeTrend(random_state=0), X, y)
    rms = lambda e: float(np.sqrt(np.mean(e**2)))  # noqa: E731
    assert len(np.unique(points)) == 6 and len(trend) == len(unshifted) == 8  # 3 repeats at #0
    assert rms(unshifted) > 0.08  # -1.2 * (1/30 - 1/9) = +0.093 in ln y
    assert rms(trend) < 0.3 * rms(unshifted)


@pytest.mark.parametrize(
    "bad, message",
    [
        ("one size", "at least one input point run at two or more sizes"),
        ("size", "every output and s must be > 0"),
        ("transform", "transform 'cube' is unknown"),
    ],
)
def test_size_trend_bad_inputs_are_named(bad, message):
    X, y = size_data()
    kw = {}
    if bad == "one size":
        X[:, -1] = 9.0
    elif bad == "size":
        X[0, -1] = 0.0
    else:
        kw = dict(transform="cube")
    with pytest.raises(PidimError, match=message):
        SizeTrend(**kw).fit(X, y)


def test_the_covered_outputs_are_the_cheap_samples_corrected():
    """A few expensive samples span less than the corrected cheap level reaches: the model's
    output range (what the inverse calls covered) is the latter."""
    X, y = data(n_high=3)
    m = TwoFidelity(random_state=0).fit(X, y)
    high = y[X[:, -1] == 1]
    assert m.output_range_[0] < high.min() and m.output_range_[1] > high.max()
    at_low = m.predict(X[X[:, -1] == 0, :-1])
    assert np.isclose(m.output_range_[0], min(at_low.min(), high.min()))
