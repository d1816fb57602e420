"""The size ratio as one more Π group: rows at the quick size, a few points also run larger,
and targets met at the paper's size. The calibration learns the size slope from the twins,
moves both surrogates to the paper's scenes and finds the parameters the paper-size data
were made with; calibrating at the rows' own size finds other ones."""

import math

import numpy as np
import pandas as pd
import pytest

from calibration import Target, calibrate
from calibration.size import paper_size_ratio
from dem.dataset import write_dataset
from pidim.cli import main as pidim_main

from .test_calibration import TRUE, alpha_of, rho_of, synthetic

#: the size slopes of ln rho_s and ln tan alpha_s in 1/size_ratio (the cup's is the
#: engine's measured -1.33)
SLOPE = {"bulk-density": -1.3, "repose": -6.0}


def moved(scene, value, size, ref):
    """A quick-size output moved to ``size`` by the slope (alpha_s through its tangent)."""
    f = math.exp(SLOPE[scene] * (1.0 / size - 1.0 / ref))
    if scene == "repose":
        return math.degrees(math.atan(math.tan(math.radians(value)) * f))
    return value * f


@pytest.fixture(scope="module")
def sized(tmp_path_factory):
    """40 quick points of both scenes, and 5 of them also at about three times the size."""
    folder = tmp_path_factory.mktemp("sized")
    quick = synthetic(folder / "powderium-quick.csv", noise=(0.2, 0.002))
    rng = np.random.default_rng(5)
    twins = quick.groupby("scene").head(5).copy()  # < MIN_ROWS: a two-level scene
    for i, r in twins.iterrows():
        size = 3.2 * r["size_ratio"]
        col = "alpha_s_deg" if r["scene"] == "repose" else "rho_s"
        exact = (
            alpha_of(r["mu_r"], r["w_jkr"])
            if col == "alpha_s_deg"
            else rho_of(r["mu_r"], r["w_jkr"])
        )
        noise = rng.normal(0, 0.2) if col == "alpha_s_deg" else exact * rng.normal(0, 0.002)
        twins.loc[i, col] = moved(r["scene"], exact, size, r["size_ratio"]) + noise
        twins.loc[i, ["size_ratio", "scale", "coarse_graining"]] = size, 1.6, 1.0
        twins.loc[i, "fidelity"] = "half"
        twins.loc[i, "key"] = "h" + r["key"]
    write_dataset(twins, folder / "powderium-half.csv")
    return folder, quick


def paper_target(quick, pm=(1.0, 5.0)):
    """The outputs at TRUE at the paper's size of each scene."""
    a, r = alpha_of(*TRUE), rho_of(*TRUE)
    rep, cup = (quick[quick["scene"] == s] for s in ("repose", "bulk-density"))
    a = moved("repose", a, paper_size_ratio("repose", rep), 19.0)
    r = moved("bulk-density", r, paper_size_ratio("bulk-density", cup), 8.0)
    return Target(float(a), pm[0], float(r), pm[1])


def miss(cal):
    return abs(math.log(cal.w_jkr / TRUE[1])) + abs(math.log(cal.mu_r / TRUE[0]))


def test_the_paper_size_calibration_finds_the_paper_size_parameters(sized):
    folder, quick = sized
    files = sorted(folder.glob("*.csv"))
    target = paper_target(quick)
    cal = calibrate(data=files, target=target, n_draws=40, plots=False)
    own = calibrate(data=files, target=target, n_draws=0, plots=False, size_ratio="level")
    for scene in ("repose", "bulk-density"):
        i = cal.size[scene]
        assert i["moved"] and i["points"] == 5 and i["holdout_points"] == 5
        assert abs(i["slope"] - SLOPE[scene]) < 3 * i["slope_se"] + 0.05 * abs(SLOPE[scene])
        assert i["holdout_rmse_log"] < 0.5 * i["holdout_unshifted_rmse_log"]
    assert abs(cal.rho_s_pred - target.rho_s) < 2 * target.rho_s_pm
    assert miss(cal) < 0.25 and miss(own) > 2 * miss(cal)
    assert "predicted at size ratio" in cal.table() and "size: bulk-density" in cal.table()
    assert not own.size


def test_a_scene_without_points_at_two_sizes_stays_at_its_rows_size(sized):
    folder, quick = sized
    cal = calibrate(
        data=folder / "powderium-quick.csv", target=paper_target(quick), plots=False, n_draws=0
    )
    assert not cal.size["bulk-density"]["moved"]
    assert "stays at its level's size ratio 8" in cal.table()


def test_verify_checks_against_the_targets_moved_to_the_runs_size(sized):
    folder, quick = sized
    cal = calibrate(
        data=sorted(folder.glob("*.csv")), target=paper_target(quick), n_draws=0, plots=False
    )
    cal.verify = dict(size_ratio={"repose": 19.0, "bulk-density": 8.0})
    (a, apm), (r, rpm) = cal.verify_targets()
    assert r == pytest.approx(
        moved("bulk-density", cal.target.rho_s, 8.0, cal.size["bulk-density"]["size_ratio"]),
        rel=0.02,
    )
    assert r < cal.target.rho_s and a < cal.target.alpha_s_deg and rpm < cal.target.rho_s_pm


@pytest.mark.parametrize("bad", ["big", "0", "-3"])
def test_a_bad_size_ratio_is_named(bad, capsys):
    assert pidim_main(["calibrate", "AlSi10Mg", "--size-ratio", bad]) != 0
    err = capsys.readouterr().err
    assert "--size-ratio" in err and "allowed 'paper', 'level' or a number > 0" in err


def test_the_rows_are_those_of_another_size_alone(sized):
    """A row at another size that also differs in E scale does not join the trend."""
    from calibration.data import load
    from calibration.size import size_rows

    folder, _ = sized
    half = pd.read_csv(folder / "powderium-half.csv")
    cd = load(data=sorted(folder.glob("*.csv")))
    rows = size_rows(cd, "bulk-density")
    assert (rows["fidelity"] == "half").sum() == 5
    cd.rows.loc[
        cd.rows["key"] == half.loc[half["scene"] == "bulk-density", "key"].iloc[0], "e_scale"
    ] = 1e-2
    assert (size_rows(cd, "bulk-density")["fidelity"] == "half").sum() == 4


def test_the_dem_runs_of_a_moved_scene_are_at_its_cheapest_level(sized):
    """--verify and --adaptive run a scene the size trend moved at its base level (the trend
    carries that size to the one asked), and a scene left at its rows' size at its
    calibrated level (the finer of two)."""
    from calibration.runs import run_level

    folder, quick = sized
    files = sorted(folder.glob("*.csv"))
    moved = calibrate(data=files, target=paper_target(quick), n_draws=0, plots=False)
    own = calibrate(
        data=files, target=paper_target(quick), n_draws=0, plots=False, size_ratio="level"
    )
    assert moved.levels["bulk-density"] == ("half", "quick")
    assert run_level(moved, "bulk-density") == "quick" and run_level(own, "bulk-density") == "half"


def test_the_shipped_cups_size_trend_carries_over_between_points():
    """On the shipped AlSi10Mg rows (the fidelity study's size rungs and the half cups
    beside their quick twins) the cup's slope is a wall layer's (ln rho_s falls in
    1/size_ratio), and each point's larger sizes are predicted from the other points'
    slope far better than by ignoring the size."""
    cal = calibrate("AlSi10Mg", n_draws=0, plots=False)
    i = cal.size["bulk-density"]
    assert i["moved"] and i["points"] >= 2 and i["holdout_points"] >= 2
    assert -2.0 < i["slope"] < -0.8
    assert i["holdout_rmse_log"] < 0.5 * i["holdout_unshifted_rmse_log"]
    assert cal.size["bulk-density"]["size_ratio"] == pytest.approx(60.4, abs=0.5)
