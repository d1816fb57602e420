"""The engine studies of issue 10: the stability matrix's fast cases, its sanity checks, the
fidelity ladders (plan, resumable run) and the report (errors, Pareto front, recommendation).
The full matrix is slow-marked."""

import math

import pandas as pd
import pytest

from dem.cli import main
from dem.studies import fidelity, report
from dem.studies.stability import CASES, _judge, case, run_case
from dem.sweep import full_size_diameter


@pytest.fixture(scope="module")
def rows():
    """The fast cases, run once for the module."""
    return {c.name: run_case(c) for c in CASES if c.fast}


def test_reference_bed_settles_with_a_sensible_energy_account(rows):
    r = rows["reference"]
    assert r["outcome"] == "ok", r["message"]
    assert r["removed"] == 0 and 0.0 < r["max_overlap_ratio"] < 0.05
    assert r["work_in_J"] > 0 and 0.95 * r["work_in_J"] < r["dissipated_J"] <= r["work_in_J"]
    assert r["kinetic_end_J"] < 0.05 * r["work_in_J"]
    assert 0.2 < r["solid_fraction"] < 0.74


def test_conservative_bed_keeps_its_energy(rows):
    """c_res = 1, no friction, no cohesion: the total energy drifts by < 1 % of the work in."""
    r = rows["conservative"]
    assert r["outcome"] == "ok", r["message"]
    assert abs(r["dissipated_J"]) < 0.01 * r["work_in_J"]
    assert r["energy_residual"] < 0.01


def test_rayleigh_fraction_above_one_is_refused_naming_the_knob(rows):
    r = rows["f=1.5"]
    assert r["outcome"] == "refused" and "force_dt" in r["message"] and "dt" in r["message"]


@pytest.mark.parametrize("name", ["f=1", "c_res=0.01", "w_jkr=0.1"])
def test_extreme_but_valid_cases_complete(rows, name):
    r = rows[name]
    assert r["outcome"] == "ok", r["message"]
    assert r["max_overlap_ratio"] < 0.05 and r["removed"] == 0


def test_fast_impact_stops_on_the_overlap_guard_naming_the_stiffness(rows):
    """A 20 m/s particle into the bed would overlap ~0.35 r at E_sim = 1e-3 E_real whatever
    dt: the guard must blame E, not dt."""
    r = rows["drop 20 m/s"]
    assert r["outcome"] == "stopped" and r["guard"] == "overlap"
    assert r["knob"] == "youngs_modulus" and "raise E" in r["message"]
    assert r["max_overlap_ratio"] > 0.05


def test_unstable_step_stops_naming_the_time_step(rows):
    """f = 3 (forced) is unstable: a guard must stop it and name dt, not E."""
    r = rows["f=3 forced, w=0"]
    assert r["outcome"] == "stopped" and r["knob"] == "dt", r["message"]


def test_judge_flags_a_lost_particle_and_energy_growth():
    c = case("w_jkr=0")
    row = dict(
        removed=2,
        energy_residual=0.2,
        work_in_J=1.0,
        kinetic_end_J=0.0,
        speed95_end_m_s=0.0,
        solid_fraction=0.5,
        outcome="ok",
        message="",
    )
    _judge(row, c)
    assert row["outcome"] == "suspect"
    assert "left the box" in row["message"] and "energy grew" in row["message"]
    row.update(removed=0, energy_residual=0.0, solid_fraction=0.6, outcome="ok", message="")
    _judge(row, c)
    assert row["outcome"] == "ok"


def test_unknown_case_is_refused():
    with pytest.raises(ValueError, match="stability case 'nope' is unknown"):
        case("nope")


@pytest.mark.slow
def test_full_matrix_has_no_silent_wrong_number():
    bad = [(c.name, r["message"]) for c in CASES if (r := run_case(c))["outcome"] == "suspect"]
    assert not bad


# --------------------------------------------------------------------------- fidelity
def test_plan_shares_the_reference_and_runs_seed_rounds():
    rungs = fidelity.plan("AlSi10Mg", "bulk-density", ("dt_fraction", "e_scale"), (0, 1))
    assert len(rungs) == 2 * (5 + 5)
    sweep = fidelity.make_sweep(rungs, "unused.csv")
    assert len(sweep.runs) == 2 * (5 + 5 - 1)  # the reference (f 0.4, s 1e-3) once a seed
    assert [r.seed for r in rungs] == sorted(r.seed for r in rungs)
    ref = fidelity.reference_settings("bulk-density")
    costs = [fidelity.cost(r.spec.settings, ref) for r in rungs if r.seed == 0]
    assert costs == sorted(costs)


def test_plan_refuses_unknown_knobs_and_bad_ladders():
    with pytest.raises(ValueError, match="--knob 'nope' is unknown"):
        fidelity.plan("AlSi10Mg", "repose", ("nope",))
    with pytest.raises(ValueError, match="every rung > 0"):
        fidelity.parse_ladder("dt_fraction=0,0.2")
    assert fidelity.parse_ladder("e-scale=1e-3,3e-3") == ("e_scale", (1e-3, 3e-3))


def test_tiny_study_runs_resumes_and_reports(tmp_path, capsys):
    out = tmp_path / "fid.csv"
    argv = [
        "study",
        "fidelity",
        "--scene",
        "bulk-density",
        "--set",
        "scale=0.12",
        "--set",
        "max_time=0.02",
        "--ladder",
        "dt_fraction=0.4,0.7",
        "--seeds",
        "1",
        "--out",
        str(out),
        "--no-progress",
    ]
    assert main(argv) == 0
    first = pd.read_csv(out)
    assert len(first) == 2 and set(first["dt_fraction"]) == {0.4, 0.7}
    assert "settle_speed" in first.columns and set(first["freeze_speed"]) == {0.0}
    assert main(argv) == 0  # resumes: nothing to run, same rows
    assert "'skipped': 2" in capsys.readouterr().out
    assert pd.read_csv(out)["key"].tolist() == first["key"].tolist()
    assert list(tmp_path.glob("fid-mu_r*.png"))


def _synthetic(values, means, sds, walls, mu_r=0.05):
    rows = []
    for v, m, s, w in zip(values, means, sds, walls):
        for k in (-1, 1):
            rows.append(
                dict(
                    mu_r=mu_r,
                    w_jkr=1e-3,
                    dt_fraction=v,
                    e_scale=1e-3,
                    scale=0.3,
                    coarse_graining=2.0,
                    feed_rate=5e-4,
                    settle_speed=0.01,
                    rho_s=m + k * s / math.sqrt(2),
                    status="ok",
                    status_reason="",
                    wall_s=w,
                    particle_steps=1e6 / v,
                )
            )
    return pd.DataFrame(rows)


def test_report_errors_pareto_and_recommendation():
    ref = fidelity.reference_settings("bulk-density")
    frame = _synthetic([0.1, 0.4, 1.0], [1000.0, 1015.0, 1050.0], [4.0, 4.0, 4.0], [400, 100, 40])
    other = _synthetic([0.1, 0.4], [500.0, 600.0], [1.0, 1.0], [1, 1], mu_r=0.3)  # not counted
    frame = pd.concat([frame, other], ignore_index=True)
    t = report.add_errors(
        report.rung_table(frame, "bulk-density", ref, ["dt_fraction"]), "bulk-density"
    )
    t = t.set_index("value")
    assert t.loc[0.1, "error"] == 0.0 and t.loc[0.4, "error"] == pytest.approx(1.5)
    assert t.loc[1.0, "error"] == pytest.approx(5.0) and t.loc[0.4, "n"] == 2
    assert t.loc[0.4, "error_se"] == pytest.approx(math.sqrt(2 * 16 / 2) * 0.1)
    assert t.loc[0.1, "error_se"] == pytest.approx(4 / math.sqrt(2) * 0.1)  # best: its own se
    assert report.pareto(t.reset_index()).tolist() == [True, True, True]
    rec = report.recommend(t.reset_index())
    assert rec[0]["value"] == 0.1 and rec[1]["value"] == 0.4  # 1 %: only the best; 2 %: 0.4
    dominated = _synthetic([0.1, 0.4, 1.0], [1000.0, 1050.0, 1015.0], [1, 1, 1], [400, 100, 40])
    t2 = report.add_errors(
        report.rung_table(dominated, "bulk-density", ref, ["dt_fraction"]), "bulk-density"
    )
    assert report.pareto(t2).tolist() == [True, False, True]


def test_resting_threshold_ladder_freezes_and_keeps_the_reference_off():
    """The resting-particle threshold (issue 10's name for freeze_speed): its rungs turn
    freezing on; the reference, shared with every other ladder, keeps it off and its key."""
    rungs = fidelity.plan("AlSi10Mg", "bulk-density", ("resting_threshold",), (0,))
    assert [r.knob for r in rungs] == ["freeze_speed"] * 4
    assert sorted(r.spec.settings["freeze_speed"] for r in rungs) == [1e-4, 3e-4, 1e-3, 3e-3]
    assert all(r.spec.build().config.freezing() is not None for r in rungs)
    ref_rung = fidelity.plan("AlSi10Mg", "bulk-density", ("dt_fraction",), (0,), ladders={})
    ref_spec = next(r.spec for r in ref_rung if r.value == 0.4)
    assert ref_spec.build().config.freezing() is None
    keys = {fidelity.make_sweep(rungs, "u.csv").keys[i] for i in range(4)}
    assert fidelity.make_sweep([*ref_rung], "u.csv").keys[0] not in keys


def test_report_reads_rows_without_a_freeze_column_as_off():
    """Rows written before the freeze_speed column existed ran without freezing: they are
    the off rung (0) of the freeze ladder and stay at the reference of every other one."""
    ref = fidelity.reference_settings("bulk-density")
    old = _synthetic([0.4], [1000.0], [4.0], [100])  # no freeze_speed column: off
    frozen = _synthetic([0.4, 0.4], [990.0, 960.0], [4.0, 4.0], [80, 60])
    frozen["freeze_speed"] = [1e-3] * 2 + [3e-3] * 2
    frame = pd.concat([old, frozen], ignore_index=True)
    t = report.add_errors(report.rung_table(frame, "bulk-density", ref), "bulk-density")
    fz = t[t["knob"] == "freeze_speed"].set_index("value")
    assert fz.index.tolist() == [0.0, 1e-3, 3e-3] and bool(fz.loc[0.0, "reference"])
    assert fz.loc[0.0, "error"] == 0.0 and fz.loc[3e-3, "error"] == pytest.approx(-4.0)
    dt = t[t["knob"] == "dt_fraction"]
    assert dt["n"].tolist() == [2]  # the frozen rows are not at the reference of dt


@pytest.mark.parametrize("study", ["stability", "fidelity"])
def test_study_help(study, capsys):
    with pytest.raises(SystemExit) as e:
        main(["study", study, "--help"])
    assert e.value.code == 0 and "usage: dem study " + study in capsys.readouterr().out


def test_size_trend_extrapolates_every_size_to_the_reference():
    """rho = 1500 - 300 / size_ratio, exactly, over scale rungs (k = 2), coarse-graining
    rungs (scale 0.3) and a half-size k = 1 pair, two seeds each, other knobs at the
    reference: the fit reads 1495 at the full-size, k = 1 ratio (60), and each pair's error
    is against it; a row with another knob off the reference is left out."""
    ref = fidelity.reference_settings("bulk-density")
    pairs = [(s, 2.0) for s in (0.3, 0.4, 0.5, 0.7)] + [(0.3, 1.5), (0.3, 3.0), (0.5, 1.0)]
    rows = []
    for scale, k in pairs:
        r = 60 * scale / k
        for dy in (-2.0, 2.0):
            rows.append(
                {**{n: ref[n] for n in fidelity.LADDERS if ref[n] is not None}, "mu_r": ref["mu_r"],
                 "w_jkr": ref["w_jkr"], "scale": scale, "coarse_graining": k, "size_ratio": r,
                 "rho_s": 1500 - 300 / r + dy, "status": "ok", "status_reason": "",
                 "wall_s": 1.0, "particle_steps": 1e6 * r**3, "scene": "bulk-density",
                 "d_ref": full_size_diameter("bulk-density") / 60}
            )  # fmt: skip
    frame = pd.DataFrame(rows)
    off = frame.iloc[[0]].assign(dt_fraction=0.1, rho_s=0.0)  # not at the reference
    sizes = report.size_table(pd.concat([frame, off], ignore_index=True), "bulk-density", ref)
    assert len(sizes) == 7 and sizes["n"].tolist() == [2] * 7
    assert sizes["reference"].sum() == 1
    trend = report.size_trend(sizes, frame)
    assert trend["estimate"] == pytest.approx(1495.0) and trend["target"] == pytest.approx(60)
    assert trend["rungs"] == 7 and trend["se"] > 0 and trend["chi2"] == pytest.approx(0, abs=1e-9)
    rel = report.against_reference(sizes, "bulk-density", trend).set_index("size_ratio")
    assert rel.loc[9.0, "error"] == pytest.approx((1500 - 300 / 9 - 1495) / 14.95)
    assert report.size_trend(sizes.iloc[:2], frame) is None


def test_heap_size_trend_reads_the_papers_table_not_the_quick_one():
    """The quick heap's table (1.4 mm at scale 1) is not the paper's (2 mm) at any scale:
    the target ratio is the paper's table over d_ref (62 for AlSi10Mg), not the quick
    table's size_ratio * k / scale (43)."""
    from dem.sweep import full_size_diameter

    d_ref = 3.226e-5
    ref = fidelity.reference_settings("repose")
    rows = []
    for scale, k in ((0.7, 2.0), (1.0, 2.0), (1.43, 2.0), (1.0, 1.5)):
        r = 1.4e-3 * scale / (k * d_ref)
        rows.append(
            {**{n: ref[n] for n in fidelity.LADDERS if ref[n] is not None}, "mu_r": ref["mu_r"],
             "w_jkr": ref["w_jkr"], "scale": scale, "coarse_graining": k, "size_ratio": r,
             "alpha_s_deg": 50 + 300 / r, "status": "ok", "status_reason": "", "wall_s": 1.0,
             "particle_steps": 1e6, "scene": "repose", "d_ref": d_ref}
        )  # fmt: skip
    frame = pd.DataFrame(rows)
    trend = report.size_trend(report.size_table(frame, "repose", ref), frame)
    assert trend["target"] == pytest.approx(full_size_diameter("repose") / d_ref)
    assert trend["estimate"] == pytest.approx(50 + 300 / trend["target"])
