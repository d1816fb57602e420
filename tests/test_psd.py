"""The truncated log-normal PSD: closed-form moments against quadrature, and sampling."""

import numpy as np
import pytest
from scipy import integrate

from dem import LogNormalPSD


@pytest.mark.parametrize("k", [0, 1, 2, 3])
def test_moments_match_quadrature(k):
    psd = LogNormalPSD(33.95e-6, 1.23, 20e-6, 60e-6)
    quad, _ = integrate.quad(lambda d: d**k * psd.pdf(d), psd.d_min, psd.d_max, limit=200)
    assert psd.moment(k) == pytest.approx(quad, rel=1e-9)


def test_sample_mean_volume_matches_moment():
    psd = LogNormalPSD(42.75e-6, 1.24, 25e-6, 80e-6)
    d = psd.sample(200_000, np.random.default_rng(0))
    assert d.min() >= psd.d_min and d.max() <= psd.d_max
    assert np.mean(np.pi * d**3 / 6) == pytest.approx(psd.mean_volume(), rel=0.01)
