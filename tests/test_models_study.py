"""``dem study models``: one scene under each modelling difference and on LAMMPS."""

import math

import pandas as pd
import pytest

from dem.dataset import MODEL_DEFAULTS
from dem.studies import models


def test_the_plan_covers_every_point_variant_and_seed_once():
    """3 points x 10 variants x 3 seeds, less the break-point variant where w = 0; distinct
    keys; each run has its variant's models and the point's inputs, seed round by round."""
    runs = models.plan("AlSi10Mg", "bulk-density")
    assert len(runs) == 3 * (3 * len(models.VARIANTS) - 1) and len(models.VARIANTS) == 10
    assert len({spec.key for *_, spec in runs}) == len(runs)
    assert not [r for r in runs if r[1][1] == 0 and r[0] == "break-delta-c"]
    assert [r[2] for r in runs] == sorted(r[2] for r in runs)
    for name, (mu_r, w), seed, spec in runs:
        s = spec.settings
        assert (s["mu_r"], s["w_jkr"], s["seed"]) == (mu_r, w, seed)
        assert {k: s[k] for k in MODEL_DEFAULTS} == models.variant_settings(name)
    lammps = [spec for name, *_, spec in runs if name == "lammps"]
    assert {spec.settings["backend"] for spec in lammps} == {"lammps"}


def test_model_defaults_are_the_scene_defaults():
    """A row without a model column ran with the scene config's default."""
    from dem.scenes import BulkDensityConfig, ReposeConfig

    for cls in (BulkDensityConfig, ReposeConfig):
        fields = cls.__dataclass_fields__
        assert {k: fields[k].default for k in MODEL_DEFAULTS} == MODEL_DEFAULTS


def test_each_variant_is_read_back_from_its_row():
    """A row's model columns name its variant; an older row without them is our default."""
    for name in models.VARIANTS:
        assert models.variant_of(models.variant_settings(name)) == name
    assert models.variant_of({"cohesion": "jkr-thornton", "rolling": "cdt"}) == "ours-default"
    assert models.variant_of({**MODEL_DEFAULTS, "damping": "", "backend": ""}) == "ours-default"
    assert models.variant_of({**MODEL_DEFAULTS, "rolling": "relative"}) is None


def _row(variant, value, seed, status="ok", w=2.5e-4, reason=None, fidelity="quick"):
    return dict(
        models.variant_settings(variant), scene="bulk-density", mu_r=0.15, w_jkr=w, seed=seed,
        status=status, status_reason=reason, rho_s=value if status == "ok" else math.nan,
        wall_s=10.0, particle_steps=1e7, fidelity=fidelity,
    )  # fmt: skip


def test_the_table_gives_each_difference_from_the_reference_with_its_error():
    """Mean, sd and the difference from the reference in % with the standard error of a
    difference of two means; a failure is listed with the start of its reason; a variant
    with one valid run gets a difference without an error."""
    rows = [_row("reference", v, s) for s, v in enumerate((1000.0, 1010.0, 990.0))]
    rows += [_row("lammps", v, s) for s, v in enumerate((1050.0, 1040.0, 1060.0))]
    why = "DemInputError: bulk-density: phase 'settle' not finished; raise max_time"
    rows += [_row("rolling-cdt", 900.0, 0), _row("rolling-cdt", 0, 1, "failed", reason=why)]
    tab = models.table(pd.DataFrame(rows), "bulk-density").set_index("variant")
    assert tab.loc["reference", "mean"] == pytest.approx(1000.0)
    assert math.isnan(tab.loc["reference", "diff"])
    assert tab.loc["lammps", "diff"] == pytest.approx(5.0)
    assert tab.loc["lammps", "diff_se"] == pytest.approx(100 * math.sqrt(2 * 100 / 3) / 1000)
    cdt = tab.loc["rolling-cdt"]
    assert (cdt["ok"], cdt["runs"]) == (1, 2)
    assert cdt["failed"] == "failed (phase 'settle' not finished)"
    assert cdt["diff"] == pytest.approx(-10.0) and math.isnan(cdt["diff_se"])
    # paired by seed: differences 50, 30, 70 -> 5 % ± (20 / sqrt 3) / 1000
    assert tab.loc["lammps", "paired"] == pytest.approx(5.0)
    assert tab.loc["lammps", "paired_se"] == pytest.approx(100 * 20 / math.sqrt(3) / 1000)
    assert tab.loc["lammps", "pairs"] == 3 and tab.loc["reference", "pairs"] == 0
    assert cdt["pairs"] == 1 and cdt["paired"] == pytest.approx(-10.0)
    text = models.markdown(tab.reset_index(), "bulk-density")
    assert "| lammps | 3/3 | 1050 ± 10 | +5.00 ± 0.82 | +5.00 ± 1.2 (3) |" in text
    assert "| rolling-cdt | 1/2 | 900 | -10.00 | -10.00 (1) |" in text


def test_each_fidelity_level_is_its_own_comparison():
    """Rows of the same point at two sizes (``--base half`` writes to the same CSV) are
    compared within their level only."""
    rows = [_row("reference", 1000.0, 0), _row("lammps", 1010.0, 0)]
    rows += [
        _row("reference", 1400.0, 0, fidelity="half"),
        _row("lammps", 1386.0, 0, fidelity="half"),
    ]
    tab = models.table(pd.DataFrame(rows), "bulk-density").set_index(["fidelity", "variant"])
    assert tab.loc[("quick", "lammps"), "diff"] == pytest.approx(1.0)
    assert tab.loc[("half", "lammps"), "diff"] == pytest.approx(-1.0)
    assert tab.loc[("half", "reference"), "mean"] == pytest.approx(1400.0)
    assert "| half | 0.15 | 0.00025 | lammps | 1/1 | 1386 | -1.00 |" in models.markdown(
        tab.reset_index(), "bulk-density"
    )


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--point", "0.1"], "--point '0.1': expected MU_R,W_JKR"),
        (["--point=-0.1,0"], "must be finite and >= 0"),
        (["--variant", "lammpss"], "--variant 'lammpss' is unknown"),
        (["--seeds", "0"], "--seeds 0: give at least 1"),
        (["--seed", "-1"], "--seed -1: give a seed >= 0"),
    ],
)
def test_bad_study_arguments_are_one_line_errors(tmp_path, capsys, argv, message):
    from dem.cli import main

    out = str(tmp_path / "m.csv")
    rc = main(["study", "models", "--scene", "bulk-density", "--out", out, "--dry-run", *argv])
    assert rc != 0 and message in capsys.readouterr().err


def test_dry_run_lists_the_runs_and_report_only_reads_the_csv(tmp_path, capsys):
    from dem.cli import main

    out = tmp_path / "m.csv"
    argv = ["study", "models", "--scene", "bulk-density", "--out", str(out), "--seeds", "1"]
    argv += ["--point", "0.15,2.5e-4", "--variant", "reference", "--variant", "lammps"]
    assert main([*argv, "--dry-run"]) == 0
    text = capsys.readouterr().out
    assert "lammps" in text and "2 distinct runs, 2 pending" in text
    # --seed picks seeds, in place of 0..--seeds-1 (a seed another process is not running)
    assert main([*argv, "--seed", "4", "--seed", "2", "--seed", "4", "--dry-run"]) == 0
    listed = [ln for ln in capsys.readouterr().out.splitlines() if " seed " in ln]
    assert [ln.split()[-1] for ln in listed] == ["4", "4", "2", "2"]
    rows = [_row("reference", 1000.0, 0), _row("lammps", 1020.0, 0)]
    pd.DataFrame(rows).to_csv(out, index=False)
    assert main([*argv, "--report-only"]) == 0
    text = capsys.readouterr().out
    assert "| lammps | 1/1 | 1020 | +2.00 |" in text
    assert f"plot: {out.with_suffix('.png')}" in text and out.with_suffix(".png").stat().st_size


@pytest.mark.slow
def test_a_tiny_cup_runs_in_the_study_on_both_engines(tmp_path, capsys):
    """The like-for-like reference and its LAMMPS twin on a cup of scale 0.15 (about 60
    particles), then the resumed command runs nothing."""
    pytest.importorskip("lammps")
    from dem.cli import main

    out = tmp_path / "m.csv"
    argv = ["study", "models", "--scene", "bulk-density", "--out", str(out), "--seeds", "1"]
    argv += ["--point", "0.15,2.5e-4", "--variant", "reference", "--variant", "lammps"]
    argv += ["--set", "scale=0.15", "--no-progress"]
    assert main(argv) == 0
    tab = models.table(pd.read_csv(out), "bulk-density").set_index("variant")
    assert list(tab["ok"]) == [1, 1]
    assert abs(tab.loc["lammps", "diff"]) < 15  # a 60-particle cup: a loose check
    assert main(argv) == 0
    assert "'skipped': 2" in capsys.readouterr().out
