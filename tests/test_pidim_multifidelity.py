"""The two-level surrogate learns a cheap level's bias from a few expensive samples."""

import numpy as np
import pytest

from pidim import PidimError
from pidim.multifidelity import TwoFidelity, holdout_error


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
