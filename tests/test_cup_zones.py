"""The split of a cup's solid by zone (wall, floor, top, bulk) and its command."""

import math

import numpy as np
import pytest

from dem.scenes import BulkDensity, BulkDensityConfig, Interrupted
from dem.scenes.measure import cup_density, cup_zones
from dem.studies import cup_zones as cz

R, H, BAND = 1e-3, 1e-3, 1e-4


def test_each_sphere_goes_to_the_zone_of_its_centre_and_the_zones_add_up():
    r = 2e-5
    x = np.array(
        [
            [R - 0.5 * BAND, 0, 0.5e-3],  # by the side wall
            [0, 0, 0.5 * BAND],  # on the floor
            [0, 0, H - 0.5 * BAND],  # below the rim
            [0, 0, 0.5e-3],  # in the bulk
            [R - 0.5 * BAND, 0, 0.5 * BAND],  # the corner: the wall's
            [2 * R, 0, 0.5e-3],  # outside: nobody's
        ]
    )
    rr = np.full(len(x), r)
    v = 4 / 3 * math.pi * r**3
    zones = cup_zones(x, rr, (0, 0, 0), R, 0.0, H, BAND)
    assert [zones[k][0] / v for k in ("wall", "floor", "top", "bulk")] == pytest.approx(
        [2, 1, 1, 1], rel=1e-12
    )
    assert sum(z[1] for z in zones.values()) == pytest.approx(math.pi * R**2 * H, rel=1e-12)
    assert zones["wall"][1] == pytest.approx(math.pi * (R**2 - (R - BAND) ** 2) * H, rel=1e-12)
    whole = cup_density(x, rr, 1.0, (0, 0), R, 0.0, H)["solid_mass"]
    assert sum(z[0] for z in zones.values()) == pytest.approx(whole, rel=1e-12)
    with pytest.raises(ValueError, match="band"):
        cup_zones(x, rr, (0, 0, 0), R, 0.0, H, 0.0)


def test_a_pair_difference_is_split_in_percent_of_the_second_cups_solid():
    b = dict(wall=(2.0, 9.0), floor=(1.0, 9.0), top=(1.0, 9.0), bulk=(6.0, 9.0))
    a = dict(wall=(2.1, 9.0), floor=(0.9, 9.0), top=(1.0, 9.0), bulk=(6.3, 9.0))
    assert cz.difference(a, b) == pytest.approx([1.0, -1.0, 0.0, 3.0], rel=1e-12)


def test_the_command_splits_a_finished_cup_and_refuses_an_unfinished_one(tmp_path, capsys):
    cfg = BulkDensityConfig(
        mu_r=0.05, w_jkr=5e-4, seed=3, scale=0.2, coarse_graining=2.0, feed_rate=2e-3,
        max_time=0.3, chunk=1000, settle_speed=0.05,
    )  # fmt: skip
    rec = BulkDensity(cfg).run(tmp_path / "cup", progress=False)
    zones = cz.run_zones(tmp_path / "cup")
    solid = sum(zones[k][0] for k in cz.ZONES)
    cup = sum(zones[k][1] for k in cz.ZONES)
    assert solid / cup == pytest.approx(rec["result"]["solid_fraction"], rel=1e-9)
    assert cz.main([str(tmp_path / "cup"), "--minus", str(tmp_path / "cup")]) == 0
    out = capsys.readouterr().out
    assert "| cup − cup | +0.000 | +0.000 | +0.000 | +0.000 | +0.000 |" in out
    with pytest.raises(Interrupted):
        BulkDensity(cfg).run(tmp_path / "killed", progress=False, stop_after_chunks=3)
    with pytest.raises(SystemExit, match="has not finished"):
        cz.main([str(tmp_path / "killed")])
    heap = tmp_path / "heap"
    heap.mkdir()
    (heap / "checkpoint.npz").write_bytes(b"")
    (heap / "inputs.json").write_text('{"inputs": {"scene": "repose"}}')
    with pytest.raises(SystemExit, match="a repose run, not a bulk-density one"):
        cz.main([str(heap)])
    with pytest.raises(SystemExit, match="no checkpoint.npz"):
        cz.main([str(tmp_path)])
    with pytest.raises(SystemExit, match="one per run"):
        cz.main([str(tmp_path / "cup"), "--minus", str(tmp_path), str(tmp_path)])
