"""Writing a dataset: appends from several processes at once lose nothing."""

import pandas as pd


def _append_many(path, first, n):
    from dem.dataset import append_row

    for i in range(first, first + n):
        append_row(path, dict(material="M", scene="s", fidelity="q", mu_r=0.1, w_jkr=i, seed=0,
                              key=f"k{i}", status="ok"))  # fmt: skip


def test_two_processes_appending_to_one_dataset_lose_no_row(tmp_path):
    """Two sweeps writing one CSV at once: every row of both is there (the lock), and a
    row of a key already there replaces it."""
    import multiprocessing as mp

    out = tmp_path / "two.csv"
    ctx = mp.get_context("spawn")
    procs = [ctx.Process(target=_append_many, args=(out, k * 100, 25)) for k in (0, 1)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    t = pd.read_csv(out)
    assert len(t) == 50 and t["key"].is_unique
    _append_many(out, 0, 1)
    assert len(pd.read_csv(out)) == 50


def _run(scene, fidelity, ratio, mu_r, value, seed=0, dt=0.4):
    """A row; the heap's quick table (1.4 mm at scale 1, k 2) is fed 5 mg/s and the half one
    (the paper's 2 mm table at scale 0.5, k 1) at the same Froude number."""
    d_ref, half = 3.2e-5, fidelity == "half"
    scale, k = (0.5, 1.0) if half else (0.3 if scene == "bulk-density" else 1.0, 2.0)
    feed = 5e-4 if scene == "bulk-density" else 5e-6 * ((2 / 1.4) ** 2.5 if half else 1)
    ratio = ratio if scene == "bulk-density" else (2e-3 if half else 1.4e-3) * scale / d_ref / k
    return dict(material="M", scene=scene, mu_s=0.2, mu_r=mu_r, c_res=0.5, w_jkr=1e-4,
                e_sim=7.5e7, dt_fraction=dt, feed_rate=feed, seed=seed, fidelity=fidelity,
                size_ratio=ratio, status="ok", d_ref=d_ref, scale=scale, coarse_graining=k,
                alpha_s_deg=value if scene == "repose" else float("nan"),
                rho_s=value if scene == "bulk-density" else float("nan"))  # fmt: skip


def test_level_bias_pairs_the_same_point_at_two_sizes():
    """Runs of one design point and seed at quick and half pair up (cheap minus fine, in
    degrees and in % of the fine density); a run at another time step, another seed, or
    a failed one pairs with nothing; a level's runs do not pair among themselves."""
    from dem.dataset import bias_table, level_bias

    rows = [
        _run("bulk-density", "quick", 9.06, 0.1, 1300.0),
        _run("bulk-density", "half", 30.2, 0.1, 1500.0),
        _run("repose", "quick", 21.7, 0.1, 66.0),
        _run("repose", "half", 31.0, 0.1, 62.5),
        _run("bulk-density", "quick", 9.06, 0.2, 1200.0),
        _run("bulk-density", "half", 30.2, 0.2, 1000.0, dt=0.2),  # another time step
        _run("bulk-density", "half", 30.2, 0.2, 1100.0, seed=1),  # another seed
        _run("bulk-density", "quick", 9.06, 0.3, 1250.0),
        {**_run("bulk-density", "half", 30.2, 0.3, 1350.0), "status": "failed"},
        _run("bulk-density", "quick", 12.0, 0.1, 1320.0, seed=5),  # same level, no partner
        _run("bulk-density", "quick", 9.06, 0.1, 1310.0, seed=5),
    ]
    rows[1].update(damping="tsuji", backend="dem")  # a newer row beside older ones: the
    rows[0].update(damping="", backend="")  # older's empty model columns are the defaults
    b = level_bias(pd.DataFrame(rows))
    assert len(b) == 2
    cup = b[b["scene"] == "bulk-density"].iloc[0]
    assert (cup["cheap"], cup["fine"]) == ("quick", "half")
    assert abs(cup["error"] - 100 * (1300 - 1500) / 1500) < 1e-9
    heap = b[b["scene"] == "repose"].iloc[0]
    assert abs(heap["error"] - (66.0 - 62.5)) < 1e-9
    text = bias_table(pd.DataFrame(rows))
    assert "error -13.33 %" in text and "error +3.50 deg" in text
    assert "repose: quick against half, 1 pair: mean error +3.50 deg" in text
    assert bias_table(pd.DataFrame(rows[4:8])) == ""
