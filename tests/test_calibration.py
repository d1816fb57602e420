"""The powder calibration end to end on a dataset in the sweep schema whose outputs come from
a known smooth model (so the right answer is known): the estimate and its interval find the
true (mu_r, w_jkr), an unreachable target is reported as such, a bad --data file is one
line, and the record, plots and CLI work."""

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.stats import qmc

from calibration import Target, calibrate
from calibration.data import CalibrationError, load
from dem.dataset import write_dataset
from pidim.cli import main as pidim_main

TRUE = (0.15, 2.5e-4)


def alpha_of(mu_r, w):
    """A made-up but DEM-like angle [deg]: steeper with rolling friction and cohesion."""
    return 25 + 30 * mu_r / (mu_r + 0.05) + 8 * np.log10(w / 5e-5)


def rho_of(mu_r, w):
    """A made-up bulk density [kg/m^3]: looser with cohesion and rolling friction."""
    return 2670 * (0.62 - 0.06 * np.log10(w / 5e-5) - 0.15 * mu_r)


def synthetic(path, n=40, seed=0, noise=(0.4, 0.003), material="Powderium"):
    """Rows of both scenes at an LHS of (mu_r, w_jkr), with seed-like scatter."""
    rng = np.random.default_rng(seed)
    u = qmc.LatinHypercube(d=2, seed=seed).random(n)
    mu = 0.02 + 0.28 * u[:, 0]
    w = np.exp(np.log(5e-5) + u[:, 1] * np.log(3e-3 / 5e-5))
    rows = []
    for i, (m, ww) in enumerate(zip(mu, w)):
        base = dict(
            material=material,
            mu_s=0.2,
            mu_r=m,
            c_res=0.54,
            w_jkr=ww,
            e_sim=7.5e7,
            nu=0.33,
            rho=2670.0,
            a_ref=3.27e-9,
            d_ref=math.sqrt(3.27e-9 / math.pi),
            scale=1.0,
            coarse_graining=2.0,
            dt_fraction=0.4,
            feed_rate=5e-6,
            seed=0,
            fidelity="quick",
            particles=1000,
            particle_steps=10**8,
            wall_s=60.0,
            engine_version="synthetic",
            status="ok",
            point=f"p{i}",
            rolling="cdt",
            cohesion="jkr-thornton",
            e_scale=1e-3,
        )
        a = alpha_of(m, ww) + rng.normal(0, noise[0])
        r = rho_of(m, ww) * (1 + rng.normal(0, noise[1]))
        rows.append(
            {
                **base,
                "scene": "repose",
                "size_ratio": 19.0,
                "alpha_s_deg": a,
                "alpha_s_sd_deg": 3.0,
                "rho_s": np.nan,
                "rho_s_sd": np.nan,
                "key": f"r{i}",
            }
        )
        rows.append(
            {
                **base,
                "scene": "bulk-density",
                "size_ratio": 8.0,
                "alpha_s_deg": np.nan,
                "alpha_s_sd_deg": np.nan,
                "rho_s": r,
                "rho_s_sd": 10.0,
                "key": f"c{i}",
            }
        )
    frame = pd.DataFrame(rows)
    write_dataset(frame, path)
    return frame


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "powderium-quick.csv"
    synthetic(path)
    return path


def target_at(mu_r, w, pm=(1.0, 5.0)):
    return Target(float(alpha_of(mu_r, w)), pm[0], float(rho_of(mu_r, w)), pm[1])


@pytest.fixture(scope="module")
def calibrated(dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("plots")
    return calibrate(data=dataset, target=target_at(*TRUE), mu_r=TRUE[0], n_draws=60, out_dir=out)


def test_the_joint_inverse_finds_the_true_parameters(calibrated):
    cal = calibrated
    assert cal.status == "ok", cal.message
    assert cal.mu_r == pytest.approx(TRUE[0], rel=0.15)
    assert cal.w_jkr == pytest.approx(TRUE[1], rel=0.15)
    assert cal.mu_r_interval[0] <= TRUE[0] <= cal.mu_r_interval[1]
    assert cal.w_jkr_interval[0] <= TRUE[1] <= cal.w_jkr_interval[1]
    t = cal.target
    assert abs(cal.alpha_s_pred - t.alpha_s_deg) < t.alpha_s_pm
    assert abs(cal.rho_s_pred - t.rho_s) < t.rho_s_pm


def test_identifiability_says_where_mu_r_is_not_bounded(calibrated):
    # Along the rho_s target (d rho = 0: d log10 w = -2.5 d mu_r) alpha_s changes by
    # 30 * 0.05 / (mu_r + 0.05)^2 - 20 per unit mu_r: about +47 at mu_r = 0.1, but 0 at
    # mu_r = 0.224 and below 0 above it. With alpha_s +- 1 deg, mu_r has a lower limit
    # and no upper one inside the data, and w_jkr is pinned by rho_s.
    assert calibrated.identifiability == (
        "not all parameters identified within the bounds: mu_r has only a lower limit "
        "(its interval reaches the upper bound)"
    )
    assert 1.0 <= calibrated.condition_number < 1e3


def test_fixed_mu_r_routes_find_w(calibrated):
    f = calibrated.fixed_mu_r
    assert f["mu_r"] == TRUE[0]
    assert f["w_gp"] == pytest.approx(TRUE[1], rel=0.15)
    assert f["w_gp_interval"][0] <= TRUE[1] <= f["w_gp_interval"][1]
    assert np.isfinite(f["w_power_law"]) and f["w_power_law"] > 0
    for alone in ("rho_s", "alpha_s"):  # each target alone also gives the true w
        assert f[f"{alone}_status"] == "ok", f[f"{alone}_message"]
        assert f[f"w_{alone}"] == pytest.approx(TRUE[1], rel=0.15)
        lo, hi = f[f"w_{alone}_interval"]
        assert lo <= TRUE[1] <= hi
    table = calibrated.table()
    assert "from rho_s alone (GP)" in table and "from alpha_s alone (GP)" in table


def test_collapses_of_both_conventions_are_reported(calibrated):
    names = [c["name"] for c in calibrated.collapses]
    assert names == ["paper groups, fitted", "paper groups, published C1 C2", "dimensionless set"]
    for c in calibrated.collapses:
        assert c["n"] == 40 and np.isfinite(c["cv_rmse_ln_rho_s"])


def test_plots_are_pictures(calibrated):
    import matplotlib.image as mpimg

    assert len(calibrated.plots) == 3
    for p in calibrated.plots:
        img = mpimg.imread(p)
        assert img.shape[0] > 300 and img.shape[1] > 400
        assert img[..., :3].std() > 0.05  # not a blank canvas


def test_a_target_outside_the_data_is_unreachable(dataset, tmp_path):
    cal = calibrate(data=dataset, target=Target(40.0, 2.0, 290.0, 3.5), n_draws=0, plots=False)
    assert cal.status == "unreachable"
    assert "rho_s" in cal.message or "tan_alpha_s" in cal.message
    (m0, m1), (w0, w1) = cal.box
    tol = 1 + 1e-9  # nearest reachable: inside the data's box (to rounding)
    assert m0 / tol <= cal.mu_r <= m1 * tol and w0 / tol <= cal.w_jkr <= w1 * tol


@pytest.fixture(scope="module")
def heapless(tmp_path_factory):
    """The synthetic rows with every heap failed (as Al2O3's quick heaps: no heap forms)."""
    frame = synthetic(tmp_path_factory.mktemp("heapless") / "tmp.csv")
    rep = frame["scene"] == "repose"
    frame.loc[rep, "status"] = "no_heap"
    frame.loc[rep, "alpha_s_deg"] = np.nan
    path = tmp_path_factory.mktemp("heapless") / "powderium-quick.csv"
    write_dataset(frame, path)
    return path


def test_without_valid_heaps_w_comes_from_rho_s_at_a_chosen_mu_r(heapless, tmp_path):
    """The paper's route when the heaps all failed: w_jkr from rho_s alone at the chosen
    mu_r; alpha_s is not predicted, and the report says why."""
    cal = calibrate(
        data=heapless, target=target_at(*TRUE), mu_r=TRUE[0], n_draws=60, out_dir=tmp_path
    )
    assert cal.rows["repose"] == 0 and cal.rows["bulk-density"] == 40
    assert cal.mu_r == TRUE[0] and cal.mu_r_interval == (TRUE[0], TRUE[0])
    lo, hi = cal.w_jkr_interval
    assert lo < TRUE[1] < hi and abs(math.log(cal.w_jkr / TRUE[1])) < 0.15
    assert math.isnan(cal.alpha_s_pred)
    assert "mu_r is not identified" in cal.identifiability
    table = cal.table()
    assert "40 no_heap" in table and "(chosen)" in table
    assert [Path(p).name for p in cal.plots] == ["rho_s_vs_w.png"]


def test_without_valid_heaps_and_no_mu_r_the_error_says_give_mu_r(heapless):
    with pytest.raises(CalibrationError, match=r"give --mu-r VALUE.*rho_s alone"):
        calibrate(data=heapless, target=target_at(*TRUE), n_draws=0, plots=False)
    assert (
        pidim_main(["calibrate", "--data", str(heapless), "--alpha-s", "40", "--rho-s", "1300"])
        == 2
    )


def test_the_record_is_json(calibrated):
    from calibration.solve import to_json

    d = json.loads(to_json(calibrated))
    assert d["material"] == "Powderium" and d["status"] == "ok"
    assert set(d["target"]) >= {"alpha_s_deg", "rho_s"}


def test_cli_on_a_users_file(dataset, tmp_path, capsys):
    t = target_at(*TRUE)
    code = pidim_main(
        [
            "calibrate",
            "--data",
            str(dataset),
            "--alpha-s",
            f"{t.alpha_s_deg}",
            "--rho-s",
            f"{t.rho_s}",
            "--alpha-s-pm",
            "1",
            "--rho-s-pm",
            "5",
            "--draws",
            "10",
            "--out",
            str(tmp_path),
            "--json",
        ]
    )
    assert code == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["mu_r"] == pytest.approx(TRUE[0], rel=0.2)


@pytest.mark.parametrize(
    "content, message",
    [
        ("a,b\n1,2\n", "missing columns"),
        ("", "not a readable CSV"),
        (None, "no such dataset file"),
    ],
)
def test_cli_bad_data_file_is_one_line(tmp_path, capsys, content, message):
    path = tmp_path / "bad.csv"
    if content is not None:
        path.write_text(content)
    code = pidim_main(["calibrate", "--data", str(path), "--alpha-s", "40", "--rho-s", "1300"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and message in err and err.count("\n") == 0


def test_too_few_valid_rows_say_so(tmp_path):
    path = tmp_path / "few.csv"
    frame = synthetic(path, n=10)
    frame.loc[frame["scene"] == "repose", "status"] = "column"
    write_dataset(frame, path)
    cd = load(data=path)  # ten valid cups: the cup alone is used
    assert cd.scenes == ("bulk-density",)
    assert cd.missing() == {"repose": "0 valid of 10 repose rows at fidelity 'quick' (10 column)"}
    cups = frame.index[frame["scene"] == "bulk-density"]
    frame.loc[cups[:5], "status"] = "feeder_blocked"  # five valid cups: too few as well
    write_dataset(frame, path)
    with pytest.raises(CalibrationError, match="no fidelity level has 6 valid rows"):
        load(data=path)
    with pytest.raises(CalibrationError, match="'quick' has fewer than 6 valid rows"):
        load(data=path, fidelity="quick")


def test_cli_target_errors(dataset, capsys):
    assert pidim_main(["calibrate", "--data", str(dataset), "--alpha-s", "40"]) == 2
    assert "give both --alpha-s and --rho-s" in capsys.readouterr().err
    assert (
        pidim_main(["calibrate", "--data", str(dataset), "--alpha-s", "95", "--rho-s", "1300"]) == 2
    )
    assert "alpha-s" in capsys.readouterr().err


def half_level(
    tmp_path, n, scenes=("repose", "bulk-density"), rho_bias=1.03, seed=3, noise=(0.2, 0.002),
    material="Powderium",
):  # fmt: skip
    """``n`` half-fidelity rows of ``scenes`` at new points: heaps 4 deg steeper than the
    quick ones, cups denser by the factor ``rho_bias``."""
    half = synthetic(tmp_path / "h.csv", n=n, seed=seed, noise=noise, material=material)
    half = half[half["scene"].isin(scenes)].copy()
    half["fidelity"] = "half"
    half["size_ratio"] = np.where(half["scene"] == "repose", 28.0, 27.0)
    half["key"] = "h" + half["key"]
    half["point"] = "h" + half["point"]
    rep = half["scene"] == "repose"
    half.loc[rep, "alpha_s_deg"] += 4.0
    half.loc[~rep, "rho_s"] *= rho_bias
    return half


def test_two_levels_calibrate_at_the_finer_one(tmp_path):
    """Many quick rows and five half-size rows whose angle is 4 deg higher and density 3 %
    higher: the calibration predicts at the half level and finds its true parameters."""
    path = tmp_path / "two.csv"
    quick = synthetic(path, n=30)
    half = half_level(tmp_path, 5, rho_bias=1.03, noise=(0.2, 0.002))
    write_dataset(pd.concat([quick, half]), path)
    t = Target(float(alpha_of(*TRUE)) + 4.0, 1.0, float(rho_of(*TRUE)) * 1.03, 5.0)
    cal = calibrate(data=path, target=t, n_draws=0, plots=False)
    assert cal.levels == {"repose": ("half", "quick"), "bulk-density": ("half", "quick")}
    assert cal.w_jkr == pytest.approx(TRUE[1], rel=0.25)
    assert cal.mu_r == pytest.approx(TRUE[0], rel=0.25)
    q = cal.surrogate_quality
    assert q["rho_cv_rmse_log"] < q["rho_cheap_only"]  # the correction earns its keep
    assert "two levels" in cal.table()


# ------------------------------------------------------------------ verify and adaptive
def fake_run_one(spec, runs_dir):
    """Stands in for a DEM run: the row a run would give, outputs from the known model."""
    from dem.sweep import _material_columns, point_key

    scene = spec.build()
    row = _material_columns(spec, scene)
    m, w = spec.settings["mu_r"], spec.settings["w_jkr"]
    rep = spec.scene == "repose"
    row.update(
        alpha_s_deg=float(alpha_of(m, w)) if rep else np.nan,
        alpha_s_sd_deg=1.0,
        rho_s=np.nan if rep else float(rho_of(m, w)),
        rho_s_sd=5.0,
        status="ok",
        status_reason="",
        particles=1,
        particle_steps=1,
        wall_s=0.01,
        engine_version="fake",
        key=scene.key(),
    )
    row["point"] = point_key(row)
    return row


@pytest.fixture
def alsi_like(tmp_path):
    """The synthetic rows under a shipped powder's name, so that its scenes can be built."""
    path = tmp_path / "alsi10mg-quick.csv"
    synthetic(path, n=12, material="AlSi10Mg")
    return path


def test_verify_runs_both_scenes_at_the_estimate(alsi_like, tmp_path, monkeypatch):
    import dem.sweep
    from calibration.runs import verify

    monkeypatch.setattr(dem.sweep, "run_one", fake_run_one)
    cal = calibrate(data=alsi_like, target=target_at(*TRUE, pm=(2.0, 15.0)), n_draws=0, plots=False)
    v = verify(cal, tmp_path / "v", serial=True, progress=False)
    assert v["repose_status"] == v["cup_status"] == "ok"
    assert v["alpha_s_deg"] == pytest.approx(float(alpha_of(cal.mu_r, cal.w_jkr)), rel=1e-5)
    assert v["rho_s"] == pytest.approx(float(rho_of(cal.mu_r, cal.w_jkr)), rel=1e-5)
    assert abs(v["rho_s"] - cal.target.rho_s) < cal.target.rho_s_pm


def test_verify_with_seeds_repeats_the_scenes_that_had_valid_rows(tmp_path, monkeypatch):
    """Heaps that all failed: --verify-seeds 3 runs three cups and one heap (to show whether
    it still fails), and reports the cups' mean and sd."""
    import dem.sweep
    from calibration.runs import verify

    monkeypatch.setattr(dem.sweep, "run_one", fake_run_one)
    start = tmp_path / "alsi10mg-quick.csv"
    frame = synthetic(start, n=8, material="AlSi10Mg")
    frame.loc[frame["scene"] == "repose", "status"] = "no_heap"
    write_dataset(frame, start)
    cal = calibrate(data=start, target=target_at(*TRUE), mu_r=TRUE[0], n_draws=0, plots=False)
    v = verify(cal, tmp_path / "v", serial=True, progress=False, seeds=3)
    assert (v["repose_runs"], v["cup_runs"]) == (1, 3)
    assert v["rho_s"] == pytest.approx(float(rho_of(TRUE[0], cal.w_jkr)), rel=1e-5)
    assert v["rho_s_sd"] == pytest.approx(0.0, abs=1e-9)  # the stand-in has no seed noise
    cal.verify = v
    assert "3 seeds" in cal.table()


def test_adaptive_adds_runs_until_it_converges_or_the_budget_ends(tmp_path, monkeypatch):
    """Seven initial points and tight targets: the loop spends its budget, each run where
    the surrogates are least sure, and the estimate moves towards the truth."""
    import dem.sweep
    from calibration.runs import adaptive

    monkeypatch.setattr(dem.sweep, "run_one", fake_run_one)
    start = tmp_path / "alsi10mg-quick.csv"
    synthetic(start, n=7, material="AlSi10Mg")
    target = target_at(*TRUE, pm=(0.6, 5.0))
    out = tmp_path / "adaptive.csv"

    def fn(extra):
        return calibrate(data=[start, *extra], target=target, n_draws=15, plots=False)

    first = fn([])
    cal, log = adaptive(fn, first.internals["data"], budget=6, serial=True, progress=False, out=out)
    a = cal.adaptive
    assert a["runs"] == 2 * len(log) == 6 and not a["converged"]
    assert len(pd.read_csv(out)) == 6 and pd.read_csv(out)["key"].is_unique

    def miss(c):
        return abs(math.log(c.w_jkr / TRUE[1])) + abs(math.log(c.mu_r / TRUE[0]))

    assert miss(cal) < miss(first)


def test_adaptive_with_one_valid_scene_runs_only_that_scene(tmp_path, monkeypatch):
    """Heaps that all failed and a chosen mu_r: the loop runs cups only, one per step, at
    the chosen mu_r, and the w_jkr it finds meets rho_s."""
    import dem.sweep
    from calibration.runs import adaptive

    monkeypatch.setattr(dem.sweep, "run_one", fake_run_one)
    start = tmp_path / "alsi10mg-quick.csv"
    frame = synthetic(start, n=7, material="AlSi10Mg", noise=(0.4, 0.01))
    frame.loc[frame["scene"] == "repose", "status"] = "no_heap"
    write_dataset(frame, start)
    target = target_at(*TRUE, pm=(2.0, 8.0))
    out = tmp_path / "adaptive.csv"

    def fn(extra):
        return calibrate(data=[start, *extra], target=target, mu_r=TRUE[0], n_draws=30, plots=False)

    first = fn([])
    cal, log = adaptive(fn, first.internals["data"], budget=4, serial=True, progress=False, out=out)
    rows = pd.read_csv(out)
    assert set(rows["scene"]) == {"bulk-density"} and len(rows) == cal.adaptive["runs"] == len(log)
    assert np.allclose(rows["mu_r"], TRUE[0])
    assert abs(cal.rho_s_pred - target.rho_s) <= target.rho_s_pm
    assert abs(math.log(cal.w_jkr / TRUE[1])) < abs(math.log(first.w_jkr / TRUE[1])) + 0.05


def _size_study(path, law, mu_r=0.15, w=2.5e-4):
    """A fidelity study's size rungs (scale at k = 2, k at scale 0.3) obeying ``law(size
    ratio)`` exactly, two seeds each, the other knobs at the quick reference."""
    from dem.studies.fidelity import reference_settings
    from dem.sweep import full_size_diameter

    ref = reference_settings("bulk-density", "quick", dict(mu_r=mu_r, w_jkr=w))
    rows = []
    for scale, k in [(0.2, 2), (0.3, 2), (0.4, 2), (0.5, 2), (0.3, 1.5), (0.3, 3)]:
        ratio = 60.0 * scale / k
        for seed, dy in ((0, -3.0), (1, 3.0)):
            rows.append(
                {
                    **{n: ref[n] for n in ("e_scale", "dt_fraction", "feed_rate")},
                    **dict(mu_r=mu_r, w_jkr=w, scale=scale, coarse_graining=k, seed=seed),
                    **dict(settle_speed=ref["settle_speed"], size_ratio=ratio),
                    **dict(rho_s=law(ratio) + dy, status="ok", status_reason="", wall_s=1.0),
                    "particle_steps": 1e6,
                    "scene": "bulk-density",
                    "d_ref": full_size_diameter("bulk-density") / 60.0,
                }
            )
    pd.DataFrame(rows).to_csv(path, index=False)


def test_fidelity_bias_is_read_from_the_fidelity_study(tmp_path):
    """rho_s = 1500 - 300 / size_ratio: a level at size ratio 9 lies (1466.7 - 1495) / 1495
    = -1.90 % from the full-size, k = 1 value (ratio 60), and the note says so; a level
    off the study's reference knobs gets the size bias alone."""
    from calibration.fidelity_bias import fidelity_biases, note
    from dem.studies.fidelity import reference_settings

    _size_study(tmp_path / "fidelity-AlSi10Mg-bulk-density.csv", lambda r: 1500 - 300 / r)
    ref = reference_settings("bulk-density")
    level = pd.DataFrame([{**{k: ref[k] for k in ("scale", "coarse_graining", "e_scale",
                                                  "dt_fraction")}, "size_ratio": 9.0}])  # fmt: skip
    (b,) = fidelity_biases("AlSi10Mg", "bulk-density", level, folder=tmp_path)
    (item,) = b["items"]
    assert item["bias"] == pytest.approx(100 * (1500 - 300 / 9 - 1495) / 1495, rel=1e-6)
    assert item["se"] > 0 and "1495 ± " in item["against"] and "6 sizes" in item["against"]
    text = note(b, "bulk-density")
    assert "-1.9 ± " in text and "belong to this level's scenes" in text
    assert fidelity_biases("PEEK", "bulk-density", level, folder=tmp_path) == []


def test_an_unreachable_estimate_with_draws_met_points_to_verify():
    """Targets missed at their centres but met by some Monte Carlo draws (within their +-
    and the surrogates' std): the report says the DEM may still meet them and names
    --verify; with no draw met, or with the status ok, it does not."""
    from calibration.solve import _draws_line

    def line(lost, status):
        return _draws_line({"n": 300, "unreachable": lost}, status)[0]

    assert "--verify checks it" in line(236, "unreachable")
    assert "nearest reachable" in line(300, "unreachable")
    assert "--verify" not in line(300, "unreachable") + line(3, "ok")
