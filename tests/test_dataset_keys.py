"""The shipped datasets stay resumable: the sweep command that made each shipped dataset
recomputes, from today's code, the key of every row it holds.

A run's key hashes its full input record (``dem.scenes.inputs``). A refactor that changes the
record of unchanged inputs (a renamed field, a regrouped contact model, a powder read another
way) would silently orphan every shipped row: the next ``datasets/regenerate.py`` would run
them all again. This test fails first.
"""

import shlex
import sys
from pathlib import Path

import pytest

from dem.dataset import read_dataset

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "datasets"))
import regenerate  # noqa: E402

GENERATED = ROOT / "datasets" / "generated"
SHIPPED = [n for n in regenerate.DATASETS if (GENERATED / f"{n}.csv").exists()]


@pytest.mark.skipif(not SHIPPED, reason="no shipped dataset yet")
@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_row_is_a_run_of_its_command(name):
    from dem.cli import build_parser
    from dem.sweep_cli import build_sweep

    csv = ROOT / "datasets" / "generated" / f"{name}.csv"
    args = build_parser().parse_args(
        ["sweep", *shlex.split(regenerate.DATASETS[name]), "--out", str(csv)]
    )
    sweep = build_sweep(args)
    rows = read_dataset(csv)
    orphans = sorted(set(rows["key"]) - set(sweep.keys))
    assert not orphans, (
        f"{len(orphans)} of {len(rows)} rows of {csv.name} have keys the "
        f"command no longer computes (the input record changed): {orphans[:5]}"
    )
    assert len(sweep.pending()) == len(sweep.runs) - len(rows)
