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
