"""The surrogates of a calibration and the Π collapses of both conventions.

Surrogates (used by the inverse): two Gaussian processes in log space over the two
unknowns, ``tan(alpha_s) = GP_a(ln mu_r, ln w_jkr)`` from the repose rows and
``rho_s = GP_r(ln mu_r, ln w_jkr)`` from the cup rows (:class:`pidim.GPSurrogate`). They
need no pairing of the scenes' rows, and their white-noise term carries the seed scatter.

Each scene's surrogate predicts at that scene's own level
(:meth:`~calibration.data.CalibrationData.fidelity_of`); a scene with a cheap level gets a
:class:`pidim.TwoFidelity` (the cheap rows corrected by the finer ones) instead of a GP.

Collapses (what the paper reports, on rows where both scenes ran at one point and level,
:meth:`~calibration.data.CalibrationData.pairs`):

* **paper**: ``Pi_rho_sK = C1 Pi_alpha_sK^C2`` (eq. 33-39) as printed, in SI; its groups are
  dimensional, so C1 holds only for SI values;
* **paper, published**: the same law with the paper's C1 = 5.0561, C2 = -1.291;
* **dimensionless**: ``rho_s/rho = C Pi_alpha^a Pi_E^b K^c`` with ``Pi_alpha = tan alpha_s``
  and ``Pi_E = E A^(1/2)/w`` (:func:`pidim.consistent_groups`), a multi-input power law.

Each collapse is judged by how well it predicts what was measured: the cross-validated RMSE
of ``ln rho_s`` given alpha_s and the inputs (K-fold), which is comparable across the
conventions (the R^2 of each law in its own log space is reported too, but the paper's
groups spread over tens of decades, which inflates it).
"""

from dataclasses import dataclass

import numpy as np
from sklearn.model_selection import KFold

from pidim import GPSurrogate, PowerLaw, TwoFidelity, consistent_groups, holdout_error, paper_groups
from pidim.paper import C1, C2


@dataclass
class Surrogates:
    """The fitted surrogates and their quality, each scene at its own level (log-space
    RMSE: 5-fold cross-validated for a single-level scene; leave-one-out over the finer
    level's rows for a two-level one, where ``*_cheap_only`` is the same error of the cheap
    level alone, NaN for a single-level scene). A scene the calibration could not use has
    None, NaN errors and no rows."""

    alpha: object
    rho: object
    alpha_cv_rmse_log: float
    rho_cv_rmse_log: float
    n_alpha: int
    n_rho: int
    alpha_cheap_only: float = float("nan")
    rho_cheap_only: float = float("nan")


def _xy(frame, output):
    return frame[["mu_r", "w_jkr"]].to_numpy(float), frame[output].to_numpy(float)


def fit_gp(frame, output, random_state=0):
    """A :class:`pidim.GPSurrogate` of ``output`` over (mu_r, w_jkr), both logged."""
    X, y = _xy(frame, output)
    return GPSurrogate(log_inputs=True, n_restarts_optimizer=4, random_state=random_state).fit(X, y)


def _cv_rmse_log(frame, output, folds=5, random_state=0):
    X, y = _xy(frame, output)
    k = min(folds, len(y))
    errs = []
    for train, test in KFold(k, shuffle=True, random_state=random_state).split(X):
        gp = GPSurrogate(n_restarts_optimizer=1, random_state=random_state).fit(X[train], y[train])
        errs.append(np.log(gp.predict(X[test])) - np.log(y[test]))
    return float(np.sqrt(np.mean(np.concatenate(errs) ** 2)))


def fit_surrogates(cd, random_state=0):
    """Fit the surrogates of the scenes ``cd`` uses (:class:`calibration.data.CalibrationData`;
    a scene left out gets None and NaN errors), each at its own level: a GP for a
    single-level scene, a :class:`pidim.TwoFidelity` for a scene with a cheap level
    (``cd.cheap_of(scene)``)."""
    nan = float("nan")
    out = []
    for scene, frame, col in (
        ("repose", cd.repose, "tan_alpha_s"),
        ("bulk-density", cd.cup, "rho_s"),
    ):
        if scene not in cd.scenes:
            out.append((None, nan, nan, 0))
        elif cd.cheap_of(scene) is None:
            out.append(
                (fit_gp(frame, col, random_state), _cv_rmse_log(frame, col), nan, len(frame))
            )
        else:
            X = np.column_stack([frame[["mu_r", "w_jkr"]].to_numpy(float), cd.level_of(frame)])
            y = frame[col].to_numpy(float)
            model = TwoFidelity(
                GPSurrogate(n_restarts_optimizer=2, random_state=random_state),
                random_state=random_state,
            )
            two, cheap_only = holdout_error(model, X, y)
            out.append((model.fit(X, y), _rms([two]), _rms([cheap_only]), len(frame)))
    (a, ae, ac, na), (r, re, rc, nr) = out
    return Surrogates(a, r, ae, re, na, nr, ac, rc)


# ----------------------------------------------------------------------------- collapses
def _variables(pairs):
    """The paper's variables of each paired row, in SI."""
    return {
        "E": pairs["e_sim"].to_numpy(float),
        "w": pairs["w_jkr"].to_numpy(float),
        "rho": pairs["rho"].to_numpy(float),
        "A": pairs["a_ref"].to_numpy(float),
        "rho_s": pairs["rho_s"].to_numpy(float),
        "tan_alpha_s": pairs["tan_alpha_s"].to_numpy(float),
        "K": (pairs["c_res"] * pairs["mu_s"] / pairs["mu_r"]).to_numpy(float),
    }


def paper_columns(pairs):
    """``(Pi_alpha_sK, Pi_rho_sK, K, rho_s per unit Pi_rho_s)`` of the paired rows."""
    v = _variables(pairs)
    g_rho, g_alpha = paper_groups()
    pr = g_rho.evaluate(v)
    pa = g_alpha.evaluate(v)
    return pa ** v["K"], pr ** v["K"], v["K"], v["rho_s"] / pr


def dimensionless_columns(pairs):
    """``(X, rho_s/rho)``: X = (Pi_alpha, Pi_E, K) of the paired rows."""
    v = _variables(pairs)
    groups = {g.name: g for g in consistent_groups(include_g=False)}
    X = np.column_stack([groups["Pi_alpha"].evaluate(v), groups["Pi_E"].evaluate(v), v["K"]])
    return X, groups["Pi_rho"].evaluate(v)


@dataclass
class Collapse:
    """One convention's law on the paired rows."""

    name: str
    law: str
    r2_log: float
    cv_rmse_ln_rho_s: float
    n: int
    model: object = None


def _rho_s_paper(model, X_alpha, K, per_unit, c1=None, c2=None):
    """rho_s predicted from Pi_alpha_sK through the paper's law (fitted or published)."""
    if model is not None:
        c1, c2 = model.c1_, model.c2_
    ln_pi_rho_k = np.log(c1) + c2 * np.log(X_alpha)
    return np.exp(ln_pi_rho_k / K) * per_unit


def collapses(cd, folds=5, random_state=0):
    """The three collapses of :mod:`calibration.fit` on the paired rows of ``cd``; an empty
    list when fewer than 4 points have both scenes."""
    pairs = cd.pairs()
    n = len(pairs)
    if n < 4:
        return []
    out = []
    xa, yr, K, per = paper_columns(pairs)
    rho_s = pairs["rho_s"].to_numpy(float)
    law = PowerLaw().fit(xa[:, None], yr)
    kf = KFold(min(folds, n), shuffle=True, random_state=random_state)
    errs = []
    for tr, te in kf.split(xa):
        m = PowerLaw().fit(xa[tr, None], yr[tr])
        errs.append(np.log(_rho_s_paper(m, xa[te], K[te], per[te])) - np.log(rho_s[te]))
    out.append(
        Collapse(
            "paper groups, fitted",
            f"Pi_rho_sK = {law.c1_:.4g} Pi_alpha_sK^{law.c2_:.4g}",
            law.r2_,
            _rms(errs),
            n,
            law,
        )
    )
    pub = np.log(_rho_s_paper(None, xa, K, per, C1, C2)) - np.log(rho_s)
    out.append(
        Collapse(
            "paper groups, published C1 C2",
            f"Pi_rho_sK = {C1} Pi_alpha_sK^{C2}",
            float("nan"),
            _rms([pub]),
            n,
            None,
        )
    )
    X, y = dimensionless_columns(pairs)
    dl = PowerLaw().fit(X, y)
    errs = []
    for tr, te in kf.split(X):
        m = PowerLaw().fit(X[tr], y[tr])
        errs.append(np.log(m.predict(X[te])) - np.log(y[te]))
    a, b, c = dl.coef_
    out.append(
        Collapse(
            "dimensionless set",
            f"rho_s/rho = {dl.c1_:.4g} Pi_alpha^{a:.3g} Pi_E^{b:.3g} K^{c:.3g}",
            dl.r2_,
            _rms(errs),
            n,
            dl,
        )
    )
    return out


def _rms(errs):
    e = np.concatenate([np.atleast_1d(x) for x in errs])
    e = e[np.isfinite(e)]
    return float(np.sqrt(np.mean(e**2))) if e.size else float("nan")
