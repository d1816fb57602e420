"""Number-based log-normal size distributions with caps (docs/physics.md, "Powders and their data").

Sizes are *diameters* in metres, as the paper tabulates them; the engine works with radii.
``median`` is the number-based mu_N (taken as the median, exp of the mean of ln d) and
``gsd`` the geometric standard deviation sigma_N (dimensionless; the paper prints it with a um
unit). The distribution is truncated to ``[d_min, d_max]`` (the caps c_low, c_high).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats
from scipy.special import ndtr, ndtri

from .errors import DemInputError


@dataclass(frozen=True)
class LogNormalPSD:
    """Truncated number-based log-normal distribution of diameters [m]."""

    median: float
    gsd: float
    d_min: float
    d_max: float

    def __post_init__(self):
        if not self.median > 0:
            raise DemInputError(f"median diameter = {self.median!r} must be > 0 [m]")
        if not self.gsd > 1.0:
            raise DemInputError(f"gsd (geometric standard deviation) = {self.gsd!r} must be > 1")
        if not 0 < self.d_min < self.d_max:
            raise DemInputError(
                f"caps must satisfy 0 < d_min < d_max, got d_min={self.d_min!r}, "
                f"d_max={self.d_max!r} [m]"
            )

    @property
    def _dist(self):
        return stats.lognorm(s=math.log(self.gsd), scale=self.median)

    def _cdf(self, d):
        """CDF of the untruncated log-normal at ``d`` [m]: the expression of
        ``scipy.stats.lognorm.cdf``, without building a distribution object per call (that
        cost 6 ms a feed, a tenth of a quick heap's wall time)."""
        return ndtr(np.log(np.asarray(d, float) / self.median) / math.log(self.gsd))

    def _bounds(self):
        return self._cdf(self.d_min), self._cdf(self.d_max)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` diameters [m] drawn by inverse transform of the truncated CDF (the
        expression of ``scipy.stats.lognorm.ppf``, bitwise)."""
        lo, hi = self._bounds()
        u = rng.uniform(lo, hi, size=n)
        d = np.exp(math.log(self.gsd) * ndtri(u)) * self.median
        return np.clip(d, self.d_min, self.d_max)

    def pdf(self, d: float | np.ndarray) -> np.ndarray:
        """Number density [1/m] of the truncated distribution at diameters ``d`` [m]."""
        lo, hi = self._bounds()
        d = np.asarray(d, dtype=float)
        inside = (d >= self.d_min) & (d <= self.d_max)
        return np.where(inside, self._dist.pdf(d) / (hi - lo), 0.0)

    def moment(self, k: float) -> float:
        """E[d^k] over the truncated distribution [m^k], in closed form: with
        ln d ~ N(mu, s^2) cut to [a, b], E[d^k] = exp(k mu + k^2 s^2 / 2)
        (Phi(b' - k s) - Phi(a' - k s)) / (Phi(b') - Phi(a')), a' = (ln d_min - mu) / s and
        b' likewise (a test checks it against quadrature)."""
        s = math.log(self.gsd)
        mu = math.log(self.median)
        a = (math.log(self.d_min) - mu) / s
        b = (math.log(self.d_max) - mu) / s

        def phi(z):
            return 0.5 * math.erfc(-z / math.sqrt(2.0))

        return (
            math.exp(k * mu + 0.5 * (k * s) ** 2)
            * (phi(b - k * s) - phi(a - k * s))
            / (phi(b) - phi(a))
        )

    def reference_radius(self) -> float:
        """Number-weighted mean radius r_ref [m] (eq. 28)."""
        return 0.5 * self.moment(1)

    def reference_surface(self) -> float:
        """Number-weighted mean particle surface A_ref = E[pi d^2] [m^2] (eq. 31)."""
        return math.pi * self.moment(2)

    def mean_volume(self) -> float:
        """E[pi d^3 / 6] [m^3], for converting a solid volume to a particle count."""
        return math.pi / 6.0 * self.moment(3)

    @classmethod
    def from_mass_based(cls, median_mass, gsd, d_min, d_max):
        """Number-based PSD from a mass-based log-normal (eq. 25, phi_N ~ phi_m / d^3):
        a log-normal keeps its gsd and its median shifts by exp(-3 ln^2 gsd)."""
        s = math.log(gsd)
        return cls(median_mass * math.exp(-3.0 * s * s), gsd, d_min, d_max)
