"""Sweeps: designs, one row per run, resume that skips what is done, failed runs kept with
their reason, a killed dask worker that costs only its run, and the dataset loader."""

import math
import os
import threading
import time

import numpy as np
import pandas as pd
import pytest

import dem.sweep as sweep_mod
from dem.cli import main
from dem.dataset import COLUMNS, SCHEMA, DatasetError, read_dataset, write_dataset
from dem.errors import DemInputError
from dem.sweep import Axis, Sweep, design, sweep_runs

# the tiny cup of the resume tests: seconds per run
TINY = dict(
    scale=0.2, coarse_graining=2.0, feed_rate=2e-3, max_time=0.3, chunk=1000, settle_speed=0.05
)


def tiny_runs(n=2, **fixed):
    points = design([Axis("mu_r", 0.05, 0.2), Axis("w_jkr", 1e-4, 1e-3, log=True)], "lhs", n)
    return sweep_runs("AlSi10Mg", ["bulk-density"], points, "quick", {**TINY, **fixed})


# --------------------------------------------------------------------------- designs
def test_lhs_design_fills_each_stratum_once_and_log_axes_are_log_spaced():
    axes = [Axis("mu_r", 0.02, 0.3), Axis("w_jkr", 5e-5, 3e-3, log=True)]
    pts = design(axes, "lhs", 10, seed=3)
    mu = np.array([p["mu_r"] for p in pts])
    w = np.array([p["w_jkr"] for p in pts])
    # one point in each of the 10 strata of every axis (linear for mu_r, log for w)
    assert sorted(((mu - 0.02) / 0.28 * 10).astype(int)) == list(range(10))
    assert sorted((np.log(w / 5e-5) / np.log(3e-3 / 5e-5) * 10).astype(int)) == list(range(10))
    assert design(axes, "lhs", 10, seed=3) == pts  # the same command gives the same keys


def test_grid_design_and_fixed_axes():
    pts = design(
        [Axis("mu_r", 0.1, 0.3), Axis.parse("w_jkr", "1e-4:1e-2:log"), Axis.parse("c_res", "0.5")],
        "grid",
        3,
    )
    assert len(pts) == 9
    assert sorted({p["w_jkr"] for p in pts}) == [1e-4, 1e-3, 1e-2]
    assert {p["c_res"] for p in pts} == {0.5}


@pytest.mark.parametrize(
    "name, text, message",
    [
        ("w_jkr", "0:1e-3:log", "log axis needs low > 0"),
        ("mu_r", "0.3:0.1", "low must not exceed high"),
        ("mu_r", "a:b", "not numbers"),
        ("mu_r", "0.1:inf", "must be finite"),
        ("mu_r", "1:2:3", "expected LOW:HIGH"),
        ("e_scale", "1e-3:1e-2", "cannot sweep 'e_scale'"),
    ],
)
def test_bad_axes_are_refused(name, text, message):
    with pytest.raises(DemInputError, match=message):
        Axis.parse(name, text)


def test_replicated_points_and_keys_are_unique():
    runs = sweep_runs(
        "AlSi10Mg",
        ["repose", "bulk-density"],
        [{"mu_r": 0.1}, {"mu_r": 0.2}],
        "quick",
        seeds=(0,),
        replicate=1,
        replicate_seeds=(1, 2),
    )
    assert len(runs) == 2 * 3 + 2
    keys = [r.key for r in runs]
    assert len(set(keys)) == len(keys)


# --------------------------------------------------------------------------- running
@pytest.mark.parametrize("level", ["half", "full"])
@pytest.mark.parametrize("scene", ["repose", "bulk-density"])
def test_the_finer_levels_differ_from_quick_in_size_alone(level, scene):
    """Every setting of quick that is neither a size (scale, coarse graining, the quick
    table's geometry) nor a run control (time cap, chunk) is the finer level's too."""
    size_or_control = {"scale", "coarse_graining", "max_time", "chunk"}
    size_or_control |= {"table_diameter", "orifice_diameter", "orifice_height"}
    quick = sweep_mod.fidelity_settings("quick", scene)
    fine = sweep_mod.fidelity_settings(level, scene)
    same = {k: v for k, v in quick.items() if k not in size_or_control}
    if scene == "repose":  # the quick table's feed rate, carried at its Froude number
        same["feed_rate"] *= (2e-3 / quick["table_diameter"]) ** 2.5
    assert same and {k: fine.get(k) for k in same} == pytest.approx(same)
    assert set(fine) - set(same) == {"scale"}


def test_tiny_sweep_end_to_end_then_resume_skips_the_done_rows(tmp_path, monkeypatch):
    out = tmp_path / "ds.csv"
    s = Sweep(tiny_runs(2), out)
    summary = s.run(serial=True, progress=False)
    assert summary == dict(total=2, skipped=0, done=2, failed=0, lost=0)
    t = read_dataset(out)
    assert len(t) == 2 and set(t["key"]) == set(s.keys)
    assert t["rho_s"].between(500, 2670).all() and t["alpha_s_deg"].isna().all()
    assert (t["scene"] == "bulk-density").all() and (t["fidelity"] == "quick").all()
    assert (t["particles"] > 0).all() and (t["particle_steps"] > 0).all()
    assert t["size_ratio"].iloc[0] == pytest.approx(1.95e-3 * 0.2 / (2 * t["d_ref"].iloc[0]))
    assert pd.read_csv(out).shape == t[list(pd.read_csv(out).columns)].shape  # plain pandas

    calls = []
    monkeypatch.setattr(sweep_mod, "run_one", lambda *a: calls.append(a))
    again = Sweep(tiny_runs(2), out).run(serial=True, progress=False)
    assert again["skipped"] == 2 and again["done"] == 0 and not calls


def test_a_failed_run_is_recorded_with_its_reason_and_not_retried(tmp_path, monkeypatch):
    out = tmp_path / "ds.csv"
    runs = tiny_runs(1, max_time=2e-3)  # cannot finish in 2 ms of simulated time
    summary = Sweep(runs, out).run(serial=True, progress=False)
    assert summary["failed"] == 1
    row = read_dataset(out).iloc[0]
    assert row["status"] == "failed" and "max_time" in row["status_reason"]
    assert math.isnan(row["rho_s"])
    calls = []
    real = sweep_mod.run_one
    monkeypatch.setattr(sweep_mod, "run_one", lambda *a: calls.append(a) or real(*a))
    assert Sweep(runs, out).run(serial=True, progress=False)["skipped"] == 1 and not calls
    assert Sweep(runs, out).run(serial=True, progress=False, retry_failed=True)["failed"] == 1
    assert len(calls) == 1 and len(read_dataset(out)) == 1  # replaced, not duplicated


def _wait_for(predicate, timeout):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if predicate():
            return True
        time.sleep(0.2)
    return False


#: a sweep's parent as the ``dem`` command is one: its main module imports dem (and so numba)
#: at the top, which a spawned worker imports again before dask applies the worker's env
WORKER_SCRIPT = """
import dem.sweep
import numba


def compile_in_worker():
    numba.set_num_threads(1)

    @numba.njit
    def plus_one(x):
        return x + 1

    return plus_one(1), numba.get_num_threads()


if __name__ == "__main__":
    from distributed import Client, LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
        env=dem.sweep.WORKER_ENV,
    ) as cluster, Client(cluster) as client:
        print("result", client.submit(compile_in_worker, pure=False).result())
"""


def test_a_sweep_worker_can_compile(tmp_path):
    """A LocalCluster worker with the sweep's environment, started from a main module that
    imports dem, compiles numba code (a run on a cold cache compiles its kernels there) and
    runs it on one thread. With NUMBA_NUM_THREADS in that environment it failed."""
    import subprocess
    import sys

    script = tmp_path / "worker_compiles.py"
    script.write_text(WORKER_SCRIPT)
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=240
    )
    assert "result (2, 1)" in done.stdout, done.stdout + done.stderr[-2000:]


@pytest.mark.slow
def test_a_killed_worker_costs_only_its_run_and_the_rerun_completes(tmp_path):
    """Two LocalCluster workers; one is killed with SIGKILL mid-run. Only that run is lost
    (dask may not retry it here: allowed-failures = 0), and rerunning the sweep finishes it
    with no duplicate keys."""
    import dask
    from distributed import Client, LocalCluster

    out = tmp_path / "ds.csv"
    runs = tiny_runs(4, max_time=1.0, settle_speed=0.02)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        cluster = LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            env={"NUMBA_NUM_THREADS": "1"},
        )
        client = Client(cluster)
        try:
            # the workers run the generic step, whose compiled code the suite has cached
            client.run(
                lambda: setattr(__import__("dem.simulation").simulation, "SPECIALISE", False)
            )
            pids = client.run(os.getpid)
            s = Sweep(runs, out)
            result = {}
            th = threading.Thread(
                target=lambda: result.update(
                    s.run(scheduler=cluster.scheduler_address, progress=False)
                )
            )
            th.start()
            started = _wait_for(lambda: len(list(s.runs_dir.glob("*/inputs.json"))) >= 2, 300)
            assert started
            time.sleep(2.0)
            os.kill(next(iter(pids.values())), 9)
            th.join(timeout=900)
        finally:
            client.close()
            cluster.close()
    assert result["lost"] >= 1 and result["done"] + result["lost"] == 4
    t = read_dataset(out)
    assert len(t) == result["done"] and t["key"].is_unique
    again = Sweep(runs, out).run(serial=True, progress=False)
    assert again["done"] == result["lost"]
    t = read_dataset(out)
    assert len(t) == 4 and t["key"].is_unique and set(t["key"]) == set(Sweep(runs, out).keys)


def test_cli_dry_run_lists_the_runs(tmp_path, capsys):
    argv = [
        "sweep",
        "--material",
        "AlSi10Mg",
        "--scene",
        "both",
        "--n",
        "3",
        "--mu-r",
        "0.02:0.3",
        "--w-jkr",
        "5e-5:3e-3:log",
        "--out",
        str(tmp_path / "a.csv"),
        "--replicate",
        "1",
        "--dry-run",
    ]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "10 runs (0 already in" in out and out.count("repose") == 5  # (3 + 2 seeds) x 1


def test_a_set_goes_to_the_scenes_that_have_it():
    """``--set rim_height=2`` with both scenes: the heaps get the lip, the cups (which have no
    such setting) are the runs they would be without it, keys included."""
    from dem.cli import build_parser
    from dem.sweep_cli import build_sweep

    base = "sweep --material Al2O3 --n 2 --mu-r 0.1 --w-jkr 1e-3 --out x.csv".split()
    plain = build_sweep(build_parser().parse_args(base)).runs
    lipped = build_sweep(build_parser().parse_args([*base, "--set", "rim_height=2"])).runs
    for a, b in zip(plain, lipped):
        if a.scene == "repose":
            assert b.settings["rim_height"] == 2.0 and a.key != b.key
        else:
            assert "rim_height" not in b.settings and a.key == b.key
    with pytest.raises(DemInputError, match="settings of none of the scenes"):
        sweep_runs("Al2O3", ["bulk-density"], [{"mu_r": 0.1}], "quick", {"rim_height": 2.0})
    # SCENE.NAME reaches that scene only, and wins over the plain name there
    args = [*base, "--set", "feed_rate=1e-4", "--set", "repose.feed_rate=2e-6"]
    rates = {
        r.scene: r.settings["feed_rate"] for r in build_sweep(build_parser().parse_args(args)).runs
    }
    assert rates == {"repose": 2e-6, "bulk-density": 1e-4}
    for bad in ("cup.feed_rate=1", "bulk-density.rim_height=2"):
        with pytest.raises(DemInputError, match="SCENE.NAME=VALUE"):
            build_sweep(build_parser().parse_args([*base, "--set", bad]))


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--w-jkr", "0:1:log"], "log axis needs low > 0"),
        (["--n", "0"], "--n 0 must be an integer >= 1"),
        (["--seeds", "a"], "comma-separated integers"),
        (["--workers", "0"], "--workers 0: must be >= 1"),
        (["--set", "nonsense=1"], "--set 'nonsense=1'"),
        (["--fidelity", "best"], "invalid choice"),
    ],
)
def test_cli_bad_sweeps_are_one_line_errors(tmp_path, capsys, extra, message):
    argv = [
        "sweep",
        "--material",
        "AlSi10Mg",
        "--mu-r",
        "0.1:0.2",
        "--out",
        str(tmp_path / "a.csv"),
        "--dry-run",
    ] + extra
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and err.count("\n") == 0


# --------------------------------------------------------------------------- the dataset
def _table(n=3):
    rows = []
    for i in range(n):
        row = {c: 1.0 for c in SCHEMA}
        row.update(
            material="AlSi10Mg",
            scene="bulk-density",
            c_res=0.54,
            nu=0.33,
            coarse_graining=1.0,
            seed=i,
            fidelity="quick",
            alpha_s_deg=np.nan,
            alpha_s_sd_deg=np.nan,
            rho_s=1300.0 + i,
            status="ok",
            particles=10,
            particle_steps=1000,
            engine_version="dem 0.1.0",
            key=f"k{i}",
        )
        rows.append(row)
    return pd.DataFrame(rows)


def test_dataset_round_trip_is_atomic_and_checked(tmp_path):
    path = tmp_path / "d.csv"
    write_dataset(_table(), path)
    t = read_dataset(path)
    assert list(t.columns[: len(SCHEMA)]) == list(SCHEMA) and len(t) == 3
    assert not list(tmp_path.glob("*.tmp"))


def test_dataset_missing_column_is_named(tmp_path):
    path = tmp_path / "d.csv"
    _table().drop(columns=["w_jkr"]).to_csv(path, index=False)
    with pytest.raises(DatasetError, match="missing column w_jkr"):
        read_dataset(path)


@pytest.mark.parametrize(
    "col, value, message",
    [
        ("rho_s", np.inf, "row 3, column rho_s"),
        ("mu_r", np.nan, "row 3, column mu_r"),
        ("c_res", 1.5, "column c_res: 1.5"),
        ("seed", 1.5, "column seed: 1.5 is not an integer"),
        ("scene", "heap", "scene 'heap' is not one of"),
    ],
)
def test_dataset_bad_values_are_named(tmp_path, col, value, message):
    t = _table()
    t[col] = t[col].astype(object)
    t.loc[1, col] = value
    path = tmp_path / "d.csv"
    t.to_csv(path, index=False)
    with pytest.raises(DatasetError, match=message):
        read_dataset(path)


def test_a_users_table_with_units_in_its_headers_is_converted(tmp_path):
    t = _table().rename(columns={"w_jkr": "w_jkr [mJ/m^2]", "rho_s": "rho_s [g/cm^3]"})
    t["rho_s [g/cm^3]"] = 1.33
    path = tmp_path / "d.csv"
    t.to_csv(path, index=False)
    got = read_dataset(path)
    assert got["w_jkr"].iloc[0] == pytest.approx(1e-3) and got["rho_s"].iloc[0] == 1330.0
    t = t.rename(columns={"w_jkr [mJ/m^2]": "w_jkr [m]"})
    t.to_csv(path, index=False)
    with pytest.raises(DatasetError, match=r"column 'w_jkr \[m\]'"):
        read_dataset(path)


def test_failed_rows_need_no_outputs(tmp_path):
    t = _table()
    t.loc[0, ["status", "rho_s"]] = ["failed", np.nan]
    path = tmp_path / "d.csv"
    t.to_csv(path, index=False)
    assert read_dataset(path)["status"].iloc[0] == "failed"
    assert set(COLUMNS) <= set(read_dataset(path).columns)


def test_dataset_summary_and_cli(tmp_path, capsys):
    from dem.dataset import summary
    from dem.powders import powder

    t = _table(4)
    t["mu_r"] = [0.1, 0.2, 0.3, 0.3]  # rows 2 and 3: one point, two seeds
    t.loc[0, "status"] = "not_full"
    text = summary(t, powder("AlSi10Mg"))
    assert "4 rows" in text and "bulk-density not_full: 1" in text
    assert "rho_s 1301 to 1303 kg/m^3" in text and "target 1330 +- 12 OUTSIDE" in text
    assert "seed sd 0.707 kg/m^3 (mean over 1 points with 2 valid seeds)" in text
    path = tmp_path / "d.csv"
    write_dataset(t, path)
    assert main(["dataset", str(path)]) == 0
    assert "fidelity quick" in capsys.readouterr().out


def test_dataset_plot_draws_the_shipped_levels_and_refuses_two_materials(tmp_path, capsys):
    """``dem dataset ... --plot``: the shipped AlSi10Mg levels in one picture (both scenes
    and the bias panel); files of two materials are refused by name."""
    import matplotlib.image as mpimg

    gen = "datasets/generated/"
    files = [gen + f for f in ("alsi10mg-quick-overlap.csv", "alsi10mg-half.csv")]
    out = tmp_path / "coverage.png"
    assert main(["dataset", *files, "--plot", str(out)]) == 0
    assert f"plot: {out}" in capsys.readouterr().out
    height, width = mpimg.imread(out).shape[:2]
    assert width > 2.5 * height  # three panels side by side
    assert main(["dataset", files[0], gen + "al2o3-quick.csv", "--plot", str(out)]) == 2
    assert "--plot draws one material" in capsys.readouterr().err
