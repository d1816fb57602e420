"""Fidelity levels per scene: each scene is calibrated at its own level, chosen by the same
rule as before but from that scene's rows alone. The shipped data will hold half-size cups
(minutes each) but no half heaps (hours each): the cup is then a two-level surrogate (quick
rows corrected by half ones) beside a quick-only heap GP. Synthetic rows, no DEM."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from calibration import calibrate
from calibration.data import CalibrationError, load
from calibration.fit import fit_gp, fit_surrogates
from calibration.runs import adaptive_path, specs_at
from calibration.solve import to_json
from dem.dataset import write_dataset
from pidim import GPSurrogate, TwoFidelity

from .test_calibration import TRUE, half_level, rho_of, synthetic, target_at

#: the synthetic half cups' known bias against the quick ones
BIAS = 1.10


def half_rows(tmp_path, n, scenes=("bulk-density",), seed=3, material="Powderium"):
    """``n`` half-fidelity rows of ``scenes`` at new points: cups 10 % denser than quick
    (:data:`BIAS`), heaps 4 deg steeper, little seed scatter."""
    return half_level(tmp_path, n, scenes, BIAS, seed, (0.2, 0.001), material)


@pytest.fixture
def half_cups(tmp_path):
    """20 quick rows of both scenes and 4 half cups (no half heaps)."""
    path = tmp_path / "powderium.csv"
    quick = synthetic(path, n=20)
    write_dataset(pd.concat([quick, half_rows(tmp_path, 4)]), path)
    return path


def test_half_cups_alone_make_the_cup_two_level_and_leave_the_heap_at_quick(half_cups, tmp_path):
    cd = load(data=half_cups)
    assert cd.levels == {"repose": ("quick", None), "bulk-density": ("half", "quick")}
    assert cd.scenes == ("repose", "bulk-density")
    assert (cd.fidelity_of("repose"), cd.fidelity_of("bulk-density")) == ("quick", "half")
    assert (cd.base_of("repose"), cd.base_of("bulk-density")) == ("quick", "quick")
    assert len(cd.repose) == 20 and set(cd.repose["fidelity"]) == {"quick"}
    assert len(cd.cup) == 24 and cd.level_of(cd.cup).sum() == 4
    assert cd.pair_level() == "quick" and len(cd.pairs()) == 20
    sur = fit_surrogates(cd)
    assert isinstance(sur.alpha, GPSurrogate) and isinstance(sur.rho, TwoFidelity)
    assert math.isnan(sur.alpha_cheap_only) and np.isfinite(sur.rho_cheap_only)
    assert (sur.n_alpha, sur.n_rho) == (20, 24)

    cal = calibrate(data=half_cups, target=target_at(*TRUE), n_draws=0, out_dir=tmp_path / "p")
    assert cal.levels == cd.levels
    assert len(cal.plots) == 3  # the pi diagram of the quick pairs, the lines, the region
    table = cal.table()
    assert "repose: fidelity 'quick'; bulk-density: fidelity 'half' (two levels" in table
    assert "tan alpha_s" in table and "(GP at 'quick', 5-fold CV)" in table
    assert "leave-one-out over the 'half' rows; the 'quick' level alone" in table
    assert "both scenes at fidelity 'quick'" in table  # the collapses' pairs
    rec = json.loads(to_json(cal))
    assert rec["levels"] == {"repose": ["quick", None], "bulk-density": ["half", "quick"]}


def test_half_rows_of_both_scenes_make_both_two_level(tmp_path):
    path = tmp_path / "powderium.csv"
    quick = synthetic(path, n=12)
    write_dataset(pd.concat([quick, half_rows(tmp_path, 3, ("repose", "bulk-density"))]), path)
    cd = load(data=path)
    assert cd.levels == {"repose": ("half", "quick"), "bulk-density": ("half", "quick")}
    assert cd.describe_levels() == (
        "fidelity 'half' (two levels: the 'quick' rows corrected by the 'half' ones)"
    )
    sur = fit_surrogates(cd)
    assert isinstance(sur.alpha, TwoFidelity) and isinstance(sur.rho, TwoFidelity)


def test_six_half_cups_still_correct_the_quick_ones(tmp_path):
    """Six half cups beside twelve quick ones: the quick rows, more of them, stay the base
    (and the box), the half ones correct them; the collapses pair heaps and cups at quick."""
    path = tmp_path / "powderium.csv"
    quick = synthetic(path, n=12)
    write_dataset(pd.concat([quick, half_rows(tmp_path, 6)]), path)
    cd = load(data=path)
    assert cd.levels == {"repose": ("quick", None), "bulk-density": ("half", "quick")}
    assert set(cd.cup["fidelity"]) == {"half", "quick"}
    assert cd.box() == load(data=path, fidelity="quick").box()
    assert cd.pair_level() == "quick" and len(cd.pairs()) == 12


def test_a_level_with_more_rows_than_the_cheap_one_is_the_base(tmp_path):
    """When the half cups outnumber the quick ones, half is the base, single-level: a
    cheaper level with fewer rows corrects nothing."""
    path = tmp_path / "powderium.csv"
    quick = synthetic(path, n=12)
    cups = quick[quick["scene"] == "bulk-density"]
    few = pd.concat([quick[quick["scene"] == "repose"], cups.iloc[:7]])
    write_dataset(pd.concat([few, half_rows(tmp_path, 8)]), path)
    cd = load(data=path)
    assert cd.levels["bulk-density"] == ("half", None)
    assert set(cd.cup["fidelity"]) == {"half"}


def test_an_explicit_fidelity_is_one_level_for_every_scene(half_cups):
    cd = load(data=half_cups, fidelity="quick")
    assert cd.levels == {"repose": ("quick", None), "bulk-density": ("quick", None)}
    assert set(cd.used["fidelity"]) == {"quick"} and len(cd.cup) == 20
    sur = fit_surrogates(cd)
    assert isinstance(sur.alpha, GPSurrogate) and isinstance(sur.rho, GPSurrogate)
    cal = calibrate(
        data=half_cups, target=target_at(*TRUE), fidelity="quick", n_draws=0, plots=False
    )
    assert "fidelity 'quick', rolling" in cal.table() and "two levels" not in cal.table()
    with pytest.raises(CalibrationError, match="'half' has fewer than 6 valid rows"):
        load(data=half_cups, fidelity="half")


def test_the_two_level_cup_carries_the_half_levels_bias(half_cups):
    """The half cups lie 10 % above the quick ones: at points none of them ran, the
    two-level cup predicts the half truth far better than the quick GP alone, and its
    leave-one-out error says so."""
    cd = load(data=half_cups)
    sur = fit_surrogates(cd)
    quick_only = fit_gp(cd.scene("bulk-density", "quick"), "rho_s")
    (m0, m1), (w0, w1) = cd.box()
    rng = np.random.default_rng(7)
    x = np.column_stack([rng.uniform(m0, m1, 20), np.exp(rng.uniform(np.log(w0), np.log(w1), 20))])
    truth = BIAS * rho_of(x[:, 0], x[:, 1])
    two = np.abs(np.log(sur.rho.predict(x) / truth))
    one = np.abs(np.log(quick_only.predict(x) / truth))
    assert one.mean() == pytest.approx(math.log(BIAS), abs=0.02)  # the quick GP misses by 10 %
    assert two.mean() < 0.3 * one.mean()
    assert sur.rho_cv_rmse_log < 0.5 * sur.rho_cheap_only


def test_runs_take_each_scenes_level(tmp_path, monkeypatch):
    """verify and adaptive run the heap at quick and the cup at half; the adaptive rows'
    file names both levels."""
    import dem.sweep
    from calibration.runs import verify

    from .test_calibration import fake_run_one

    monkeypatch.setattr(dem.sweep, "run_one", fake_run_one)
    path = tmp_path / "alsi10mg.csv"
    quick = synthetic(path, n=8, material="AlSi10Mg")
    half = half_rows(tmp_path, 3, material="AlSi10Mg")
    write_dataset(pd.concat([quick, half]), path)
    cd = load(data=path)
    assert cd.levels == {"repose": ("quick", None), "bulk-density": ("half", "quick")}
    specs = {s.scene: s for s in specs_at(cd, *TRUE)}
    assert (specs["repose"].fidelity, specs["bulk-density"].fidelity) == ("quick", "half")
    assert adaptive_path(cd).name == "alsi10mg-quick-half-adaptive.csv"
    cal = calibrate(data=path, target=target_at(*TRUE, pm=(2.0, 15.0)), n_draws=0, plots=False)
    cal.verify = verify(cal, tmp_path / "v", serial=True, progress=False)
    ran = pd.read_csv(cal.verify["dataset"])
    assert dict(zip(ran["scene"], ran["fidelity"])) == {"repose": "quick", "bulk-density": "half"}
    assert "each scene at its level: repose 'quick', bulk-density 'half'" in cal.table()
    assert adaptive_path(load(data=path, fidelity="quick")).name == "alsi10mg-quick-adaptive.csv"
    quick_runs = {"repose": "quick", "bulk-density": "quick"}  # a scene the size trend moved
    assert adaptive_path(cd, quick_runs).name == "alsi10mg-quick-adaptive.csv"
