"""The virtual experiments on small scenes: a heap forms and responds to cohesion and rolling
friction; the cup's density of cohesionless spheres lies in the packing band; the strike-off
accounting is exact; a killed run resumes to the same result."""

import math

import numpy as np
import pytest

from dem.scenes import (QUICK, BulkDensity, BulkDensityConfig, Interrupted, Repose, ReposeConfig,
                        cup_density, heap_profile, volume_below)
from dem.cli import main

SMALL_REPOSE = QUICK["repose"]
SMALL_CUP = QUICK["bulk-density"]
# a tiny cup (~6 particles wide), for resuming
TINY_CUP = dict(scale=0.2, coarse_graining=2.0, feed_rate=2e-3, max_time=0.3, chunk=1000,
                settle_speed=0.05)


def test_strike_off_accounting_is_exact():
    r = 1e-4
    x = np.array([[0, 0, 0.5e-3],          # fully inside
                  [2e-4, 0, 1e-3],          # centre on the rim plane: half counted
                  [-2e-4, 0, 1e-3 - 0.5 * r],  # cap of height 1.5 r below the rim
                  [0, 2e-4, 1e-3 + 2 * r],  # above the rim: not counted
                  [2e-3, 0, 0.5e-3]])      # outside the cup radially: not counted
    rr = np.full(5, r)
    v = 4 / 3 * math.pi * r ** 3
    h = 1.5 * r
    cap = math.pi * h * h * (3 * r - h) / 3
    res = cup_density(x, rr, 2000.0, (0, 0), 1e-3, 0.0, 1e-3)
    cup = math.pi * 1e-6 * 1e-3
    assert res["solid_mass"] == pytest.approx(2000.0 * (v + v / 2 + cap), rel=1e-12)
    assert res["bulk_density"] == pytest.approx(res["solid_mass"] / cup, rel=1e-12)
    assert volume_below(0.0, r, 10.0) == pytest.approx(v, rel=1e-12)
    assert volume_below(0.0, r, -r) == 0.0


def test_heap_profile_recovers_a_built_cone():
    """Spheres laid on an ideal 35-degree cone: the automatic fit finds 35 degrees."""
    rng = np.random.default_rng(0)
    R, r, alpha = 1e-3, 10e-6, math.radians(35)
    rho = np.sqrt(rng.uniform(0, 1, 20000)) * R
    phi = rng.uniform(0, 2 * np.pi, 20000)
    z = (R - rho) * math.tan(alpha) * rng.uniform(0, 1, 20000) ** 0.05
    x = np.c_[rho * np.cos(phi), rho * np.sin(phi), z + r]
    prof = heap_profile(x, np.full(len(x), r), (0, 0), R, 0.0)
    assert prof["sectors_used"] == 8
    assert prof["mean_deg"] == pytest.approx(35.0, abs=1.0)


@pytest.fixture(scope="module")
def heaps(tmp_path_factory):
    out = {}
    # the rolling effect is compared at the cohesive w: at w = 1e-4 the angle has already
    # saturated in mu_r between 0.15 and 0.25 (31-39 degrees, within the sector spread)
    for key, (mu_r, w) in {"base": (0.15, 1e-4), "cohesive": (0.15, 2.5e-4),
                           "less_rolling": (0.05, 2.5e-4)}.items():
        cfg = ReposeConfig(mu_r=mu_r, w_jkr=w, seed=1, **SMALL_REPOSE)
        out[key] = Repose(cfg).run(tmp_path_factory.mktemp(key), progress=False)
    return out


@pytest.mark.slow
def test_heap_forms_with_plausible_angle(heaps):
    base = heaps["base"]["result"]
    assert base["heap_particles"] > 100
    assert 15.0 < base["angle_of_repose_deg"] < 75.0
    assert base["sectors_used"] >= 6


@pytest.mark.slow
def test_heap_is_steeper_with_more_cohesion_and_rolling_friction(heaps):
    a = {k: v["result"]["angle_of_repose_deg"] for k, v in heaps.items()}
    assert a["cohesive"] > a["base"]
    assert a["cohesive"] > a["less_rolling"]


@pytest.mark.slow
def test_result_record_and_profile_png(heaps, tmp_path):
    rec = heaps["base"]
    for key in ("inputs", "result", "particles_inserted", "particles_left", "steps",
                "simulated_time_s", "wall_time_s", "engine", "seed"):
        assert key in rec
    assert rec["particles_inserted"] >= rec["particles_left"] > 0
    assert rec["inputs"]["mu_r"] == 0.15 and rec["inputs"]["coarse_graining"] == 2.0


def test_cup_density_of_cohesionless_spheres_in_packing_band(tmp_path):
    cfg = BulkDensityConfig(mu_r=0.0, w_jkr=0.0, seed=2, **SMALL_CUP)
    rec = BulkDensity(cfg).run(tmp_path, progress=False)
    res = rec["result"]
    d_mean = cfg.psd.moment(1)
    ratio = 2 * 0.975e-3 * cfg.scale / d_mean
    # random loose (0.55) to close (0.64) packing of unbounded monodisperse spheres; a cup only
    # ~10 diameters wide loses ~ 0.1 d/D... of its packing at the wall (lower bound 0.45)
    assert ratio < 15
    assert 0.45 < res["solid_fraction"] < 0.64
    assert res["struck_off"] > 0
    assert res["bulk_density_kg_m3"] == pytest.approx(res["solid_fraction"] * 2670.0, rel=1e-9)


def test_cup_density_falls_with_cohesion(tmp_path):
    """More surface energy, looser powder (the trend of the paper's Fig. 8)."""
    frac = {}
    for w in (1e-4, 1e-3):
        cfg = BulkDensityConfig(mu_r=0.15, w_jkr=w, seed=2, **SMALL_CUP)
        frac[w] = BulkDensity(cfg).run(tmp_path / f"w{w:g}", progress=False)["result"][
            "solid_fraction"]
    assert frac[1e-3] < frac[1e-4] - 0.05


def test_killed_run_resumes_to_the_same_result(tmp_path):
    cfg = BulkDensityConfig(mu_r=0.05, w_jkr=5e-4, seed=3, **TINY_CUP)
    full = BulkDensity(cfg).run(tmp_path / "full", progress=False)
    with pytest.raises(Interrupted):
        BulkDensity(cfg).run(tmp_path / "killed", progress=False, stop_after_chunks=7)
    resumed = BulkDensity(cfg).run(tmp_path / "killed", progress=False)
    assert resumed["steps"] == full["steps"]
    assert resumed["result"]["bulk_density_kg_m3"] == full["result"]["bulk_density_kg_m3"]
    assert resumed["particles_inserted"] == full["particles_inserted"]


@pytest.mark.parametrize("argv, message", [
    (["run", "repose", "--mu-r", "-0.1"], "mu_r = -0.1 is out of range"),
    (["run", "repose", "--dt-fraction", "1.5"], "dt_fraction = 1.5 is out of range"),
    (["run", "bulk-density", "--e-scale", "0"], "e_scale = 0.0 is out of range"),
    (["run", "repose", "--material", "Unobtainium"], "Unobtainium"),
    (["run", "repose", "--set", "table_radius=1e-3"], "--set 'table_radius=1e-3'"),
    (["run", "repose", "--set", "table_diameter=wide"], "'wide' is not a float"),
    (["run", "bulk-density", "--set", "cup_diameter=-1"], "cup_diameter = -1.0 is out of range"),
])
def test_cli_bad_parameters_are_one_line_errors(argv, message, capsys, tmp_path):
    assert main(argv + ["--out", str(tmp_path), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_feeder_speed_passes_its_rate_and_a_blocked_feeder_stops_the_pour():
    """The feeder starts its particles fast enough for the rate to pass its cross-section at
    its fill fraction; once the pile fills the feeder region the pour ends, saying why."""
    from dem import Particles, insert_random

    scene = BulkDensity(BulkDensityConfig(mu_r=0.0, w_jkr=0.0, **TINY_CUP))
    f = scene.feeder
    rho = 2670.0
    speed = f.exit_speed(rho)
    assert speed * f.fill * rho * math.pi * f.radius ** 2 == pytest.approx(f.rate, rel=1e-12)
    sim = scene.build()
    psd = scene.config.psd
    # jam the feeder region full of resting powder, as a pile grown into it would
    lo = (-f.radius, -f.radius, f.z0 - psd.d_max)
    hi = (f.radius, f.radius, f.z1 + psd.d_max)
    x, r = insert_random(lo, hi, np.full(4000, psd.d_min), np.random.default_rng(0),
                         cylinder=True, max_tries=20000, require_all=False)
    sim.add(Particles.spheres(x, r, 0, sim.materials))
    state = dict(phase="pour", inserted=0)
    rng = np.random.default_rng(1)
    phases = [scene.phase_pour(sim, state, rng) for _ in range(40)]
    assert phases[-1] == "settle"
    assert state["feed_stop_reason"] == "pile reached the feeder"
    assert state["fed_mass"] < 0.1 * scene.feed_mass


def test_feeder_keeps_the_psd_when_its_region_is_crowded():
    """A region with room for only a few particles per call: the sizes inserted still follow
    the PSD (what finds no room waits, instead of the large ones being favoured)."""
    from dataclasses import replace

    scene = BulkDensity(BulkDensityConfig(mu_r=0.0, w_jkr=0.0, **TINY_CUP))
    psd = scene.config.psd
    feeder = replace(scene.feeder, radius=1.6 * psd.d_max, z1=scene.feeder.z0 + 3.2 * psd.d_max,
                     rate=1e3)
    sim = scene.build()
    state, rng, d = {}, np.random.default_rng(4), []
    for _ in range(300):
        feeder.feed(sim, state, rng, psd, 1e-9)
        d += list(2 * sim.p.r)
        sim.remove(np.ones(sim.p.n, dtype=bool))  # they fall away
    assert len(state["feed_pending"]) > 0  # the region was crowded
    assert np.mean(np.array(d) ** 3) * np.pi / 6 == pytest.approx(psd.mean_volume(), rel=0.04)
