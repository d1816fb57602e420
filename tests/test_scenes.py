"""The virtual experiments on small scenes: a heap forms and responds to cohesion and rolling
friction; the cup's density of cohesionless spheres lies in the packing band; the strike-off
accounting is exact; a killed run resumes to the same result; the phase lists and their stop
conditions, checked on small hand-made states."""

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from scipy import integrate

from dem.cli import main
from dem.powders import powder
from dem.scenes import (
    DONE,
    QUICK,
    BulkDensity,
    BulkDensityConfig,
    Interrupted,
    Phase,
    Phases,
    Repose,
    ReposeConfig,
    Stop,
    conditions,
    cup_density,
    heap_profile,
    volume_below,
)
from dem.scenes.inputs import input_record
from dem.scenes.measure import plot_heap_profile

SMALL_REPOSE = QUICK["repose"]
SMALL_CUP = QUICK["bulk-density"]
# a tiny cup (~6 particles wide), for resuming
TINY_CUP = dict(
    scale=0.2, coarse_graining=2.0, feed_rate=2e-3, max_time=0.3, chunk=1000, settle_speed=0.05
)
#: the solid density of the paper's AlSi10Mg, from the shipped tables (Table 5: 2670 kg/m^3)
RHO = powder("AlSi10Mg").material.density


def psd_moment_by_quadrature(psd, k):
    """E[d^k] of a truncated log-normal by numerical quadrature of its density (an
    independent check of the closed forms of :class:`dem.LogNormalPSD`)."""
    s, mu = math.log(psd.gsd), math.log(psd.median)

    def f(d):
        return math.exp(-((math.log(d) - mu) ** 2) / (2 * s * s)) / (d * s * math.sqrt(2 * math.pi))

    kw = dict(points=[psd.median], epsabs=0, epsrel=1e-12, limit=200)
    norm = integrate.quad(f, psd.d_min, psd.d_max, **kw)[0]
    return integrate.quad(lambda d: d**k * f(d), psd.d_min, psd.d_max, **kw)[0] / norm


def test_strike_off_accounting_is_exact():
    r = 1e-4
    x = np.array(
        [
            [0, 0, 0.5e-3],  # fully inside
            [2e-4, 0, 1e-3],  # centre on the rim plane: half counted
            [-2e-4, 0, 1e-3 - 0.5 * r],  # cap of height 1.5 r below the rim
            [0, 2e-4, 1e-3 + 2 * r],  # above the rim: not counted
            [2e-3, 0, 0.5e-3],
        ]
    )  # outside the cup radially: not counted
    rr = np.full(5, r)
    v = 4 / 3 * math.pi * r**3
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


class Heaps(dict):
    """The records by name, and ``folders``: where each ran."""


@pytest.fixture(scope="module")
def heaps(tmp_path_factory):
    out = Heaps()
    out.folders = {}
    # the rolling effect is compared at the cohesive w: at w = 1e-4 the angle has already
    # saturated in mu_r between 0.15 and 0.25 (31-39 degrees, within the sector spread)
    for key, (mu_r, w) in {
        "base": (0.15, 1e-4),
        "cohesive": (0.15, 2.5e-4),
        "less_rolling": (0.05, 2.5e-4),
    }.items():
        cfg = ReposeConfig(mu_r=mu_r, w_jkr=w, seed=1, **SMALL_REPOSE)
        out.folders[key] = tmp_path_factory.mktemp(key)
        out[key] = Repose(cfg).run(out.folders[key], progress=False)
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


def assert_profile_png(path):
    """The PNG is the figure of :func:`plot_heap_profile` (7 x 4.2 in at 120 dpi) and shows
    something: grey particle tops and coloured sector fits on a white background."""
    from matplotlib import image

    img = image.imread(path)
    assert img.shape[:2] == (round(4.2 * 120), 7 * 120) and img.shape[2] in (3, 4)
    rgb = img[..., :3]
    assert (rgb < 0.9).any(axis=2).mean() > 0.02  # not blank
    colour = rgb.max(axis=2) - rgb.min(axis=2) > 0.3
    assert colour.sum() > 100  # the per-sector envelopes and lines are drawn in colour


def test_profile_png_of_a_built_cone(tmp_path):
    rng = np.random.default_rng(0)
    R, r = 1e-3, 10e-6
    rho = np.sqrt(rng.uniform(0, 1, 5000)) * R
    phi = rng.uniform(0, 2 * np.pi, 5000)
    z = (R - rho) * math.tan(math.radians(35)) * rng.uniform(0, 1, 5000) ** 0.05
    x = np.c_[rho * np.cos(phi), rho * np.sin(phi), z + r]
    rr = np.full(len(x), r)
    prof = heap_profile(x, rr, (0, 0), R, 0.0)
    plot_heap_profile(tmp_path / "p.png", x, rr, (0, 0), R, 0.0, prof)
    assert_profile_png(tmp_path / "p.png")


@pytest.mark.slow
def test_result_record_and_profile_png(heaps, tmp_path):
    rec = heaps["base"]
    for key in (
        "inputs",
        "result",
        "particles_inserted",
        "particles_left",
        "steps",
        "simulated_time_s",
        "wall_time_s",
        "engine",
        "seed",
    ):
        assert key in rec
    assert rec["particles_inserted"] >= rec["particles_left"] > 0
    assert rec["inputs"]["mu_r"] == 0.15 and rec["inputs"]["coarse_graining"] == 2.0
    assert rec["phase_end_times_s"].keys() == {"feed", "settle"}
    png = heaps.folders["base"] / rec["result"]["profile_png"]
    assert_profile_png(png)


def test_cup_density_of_cohesionless_spheres_in_packing_band(tmp_path):
    cfg = BulkDensityConfig(mu_r=0.0, w_jkr=0.0, seed=2, **SMALL_CUP)
    rec = BulkDensity(cfg).run(tmp_path, progress=False)
    res = rec["result"]
    d_mean = psd_moment_by_quadrature(cfg.psd, 1)
    ratio = cfg.cup_diameter * cfg.scale / d_mean
    # random loose (0.55) to close (0.64) packing of unbounded monodisperse spheres; a cup only
    # ~10 diameters wide loses ~ 0.1 d/D... of its packing at the wall (lower bound 0.45)
    assert ratio < 15
    assert 0.45 < res["solid_fraction"] < 0.64
    assert res["struck_off"] > 0
    assert res["bulk_density_kg_m3"] == pytest.approx(res["solid_fraction"] * RHO, rel=1e-9)


def test_cup_density_falls_with_cohesion(tmp_path):
    """More surface energy, looser powder (the trend of the paper's Fig. 8)."""
    frac = {}
    for w in (1e-4, 1e-3):
        cfg = BulkDensityConfig(mu_r=0.15, w_jkr=w, seed=2, **SMALL_CUP)
        frac[w] = BulkDensity(cfg).run(tmp_path / f"w{w:g}", progress=False)["result"][
            "solid_fraction"
        ]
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


@pytest.mark.parametrize(
    "argv, message",
    [
        (["run", "repose", "--mu-r", "-0.1"], "mu_r = -0.1 is out of range"),
        (["run", "repose", "--dt-fraction", "1.5"], "dt_fraction = 1.5 is out of range"),
        (["run", "bulk-density", "--e-scale", "0"], "e_scale = 0.0 is out of range"),
        (["run", "repose", "--material", "Unobtainium"], "Unobtainium"),
        (["run", "repose", "--set", "table_radius=1e-3"], "--set 'table_radius=1e-3'"),
        (["run", "repose", "--set", "table_diameter=wide"], "'wide' is not a float"),
        (
            ["run", "bulk-density", "--set", "cup_diameter=-1"],
            "cup_diameter = -1.0 is out of range",
        ),
    ],
)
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
    rho = RHO
    speed = f.exit_speed(rho)
    assert speed * f.fill * rho * math.pi * f.radius**2 == pytest.approx(f.rate, rel=1e-12)
    sim = scene.build()
    psd = scene.config.psd
    # jam the feeder region full of resting powder, as a pile grown into it would
    lo = (-f.radius, -f.radius, f.z0 - psd.d_max)
    hi = (f.radius, f.radius, f.z1 + psd.d_max)
    x, r = insert_random(
        lo,
        hi,
        np.full(4000, psd.d_min),
        np.random.default_rng(0),
        cylinder=True,
        max_tries=20000,
        require_all=False,
    )
    sim.add(Particles.spheres(x, r, 0, sim.materials))
    state = dict(phase="pour", inserted=0)
    rng = np.random.default_rng(1)
    phases = []
    while state["phase"] == "pour" and len(phases) < 40:
        phases.append(scene.phases.advance(sim, state, rng))
    assert phases[-1] == "settle"
    assert state["feed_stop_reason"] == "pile reached the feeder"
    assert state["fed_mass"] < 0.1 * scene.feed_mass


def test_feeder_keeps_the_psd_when_its_region_is_crowded():
    """A region with room for only a few particles per call: the sizes inserted still follow
    the PSD (what finds no room waits, instead of the large ones being favoured)."""
    from dataclasses import replace

    scene = BulkDensity(BulkDensityConfig(mu_r=0.0, w_jkr=0.0, **TINY_CUP))
    psd = scene.config.psd
    feeder = replace(
        scene.feeder, radius=1.6 * psd.d_max, z1=scene.feeder.z0 + 3.2 * psd.d_max, rate=1e3
    )
    sim = scene.build()
    state, rng, d = {}, np.random.default_rng(4), []
    for _ in range(300):
        feeder.feed(sim, state, rng, psd, 1e-9)
        d += list(2 * sim.p.r)
        sim.remove(np.ones(sim.p.n, dtype=bool))  # they fall away
    assert len(state["feed_pending"]) > 0  # the region was crowded
    mean_volume = math.pi / 6 * psd_moment_by_quadrature(psd, 3)
    assert psd.mean_volume() == pytest.approx(mean_volume, rel=1e-9)
    assert np.mean(np.array(d) ** 3) * np.pi / 6 == pytest.approx(mean_volume, rel=0.04)


# --------------------------------------------------------------------------- phase lists
def test_stop_conditions_on_hand_made_numbers():
    # growth: three samples at least, the last > 0, grown by less than tol of the last
    assert not conditions.stopped_growing([[0, 1.0], [1, 1.0]], 0.01)
    assert conditions.stopped_growing([[0, 0.5], [1, 1.0], [2, 1.005]], 0.01)
    assert not conditions.stopped_growing([[0, 0.5], [1, 1.0], [2, 1.02]], 0.01)
    assert not conditions.stopped_growing([[0, 0.0], [1, 0.0], [2, 0.0]], 0.01)  # nothing yet
    # the budget is spent when less than a mean particle is left
    assert conditions.budget_spent(0.9e-12, 1e-12) and not conditions.budget_spent(1e-12, 1e-12)
    # a blocked feeder: what waits exceeds five chunks of the rate and twenty particles
    rate, chunk, dt, m = 1e-5, 1000, 1e-7, 1e-12  # five chunks: 5e-9 kg
    assert conditions.feeder_blocked(6e-9, rate, chunk, dt, m)
    assert not conditions.feeder_blocked(4e-9, rate, chunk, dt, m)
    assert not conditions.feeder_blocked(6e-9, rate, chunk, dt, 1e-9)  # < 20 particles
    assert conditions.max_speed(np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 1.0]])) == 5.0
    assert conditions.max_speed(np.zeros((0, 3))) == 0.0
    assert conditions.slower_than(0.004, 0.005) and not conditions.slower_than(0.005, 0.005)


def test_scene_stop_predicates_on_small_states():
    scene = BulkDensity(BulkDensityConfig(mu_r=0.0, w_jkr=0.0, **TINY_CUP))
    sim = scene.build()
    mean = RHO * math.pi / 6 * psd_moment_by_quadrature(scene.config.psd, 3)
    assert not scene.budget_spent(sim, {"fed_mass": scene.feed_budget - 1.5 * mean})
    assert scene.budget_spent(sim, {"fed_mass": scene.feed_budget - 0.5 * mean})
    tol = scene.config.growth_tol
    assert scene.stopped_growing(sim, {"growth_samples": [[0, 1.0], [1, 2.0], [2, 2.0]]})
    assert not scene.stopped_growing(
        sim, {"growth_samples": [[0, 1.0], [1, 2.0], [2, 2.0 * (1 + 2 * tol)]]}
    )
    assert scene.settled(sim, {"settled_speed": 0.5 * scene.config.settle_speed})
    assert not scene.settled(sim, {"settled_speed": 2 * scene.config.settle_speed})
    assert not scene.feeder_blocked(sim, {"feed_pending": []})
    d = scene.config.psd.d_max
    assert scene.feeder_blocked(sim, {"feed_pending": [d] * 10000})


def test_the_scenes_phase_lists():
    """Feed (pour), then settle, then done; which reason wins when two hold at once."""
    heap = Repose(ReposeConfig(**SMALL_REPOSE))
    cup = BulkDensity(BulkDensityConfig(**TINY_CUP))
    assert heap.phases.names() == ["feed", "settle"] and cup.phases.names() == ["pour", "settle"]
    assert [p.next for p in heap.phases] == ["settle", DONE]
    assert [s.reason for s in heap.phases["feed"].done] == [
        "heap stopped growing",
        "fed mass reached",
        "heap reached the orifice",
    ]
    assert [s.reason for s in cup.phases["pour"].done] == [
        "fed mass reached",
        "pile reached the feeder",
        "cup full",
    ]
    grown = {"growth_samples": [[0, 1.0], [1, 2.0], [2, 2.0]], "fed_mass": 1.0}  # both hold
    assert heap.phases["feed"].stop_reason(heap.build(), dict(grown)) == "heap stopped growing"
    assert cup.phases["pour"].stop_reason(cup.build(), dict(grown)) == "fed mass reached"


def test_phases_walk_the_list_and_record_why_and_when():
    log = []

    def step(name):
        return lambda sim, state, rng: log.append(name)

    phases = Phases(
        [
            Phase(
                "fill",
                step("fill"),
                (Stop("full", lambda sim, st: st["n"] >= 2),),
                next="rest",
                reason_key="fill_stop",
            ),
            Phase("rest", step("rest"), (Stop("calm", lambda sim, st: True),), next=DONE),
        ]
    )
    sim, state = SimpleNamespace(time=0.0), {"phase": phases.first, "n": 0}
    seen = []
    while state["phase"] != DONE:
        sim.time += 0.1
        state["n"] += 1
        seen.append(phases.advance(sim, state, None))
    assert seen == ["fill", "rest", DONE] and log == ["fill", "fill", "rest"]
    assert state["fill_stop"] == "full"
    assert state["phase_times"] == pytest.approx({"fill": 0.2, "rest": 0.3})


@pytest.mark.parametrize(
    "bad, message",
    [
        ([], "at least one phase"),
        ([("a", "b"), ("a", DONE)], "unique"),
        ([("a", "nowhere")], "unknown 'nowhere'"),
        ([("a", "b"), ("b", "a")], "loop"),
        ([(DONE, DONE)], "unique and not"),
    ],
)
def test_a_broken_phase_list_is_refused(bad, message):
    stop = (Stop("x", lambda sim, st: True),)
    with pytest.raises(ValueError, match=message):
        Phases([Phase(name, lambda *a: None, stop, nxt) for name, nxt in bad])
    with pytest.raises(ValueError, match="no stop condition"):
        Phases([Phase("a", lambda *a: None, (), DONE)])


def test_the_powder_record_is_the_shipped_table_row():
    """The input record's powder holds the table's solid, PSD and coefficients, field by field
    (the form every shipped key was computed from)."""
    from dem.scenes import powder_spec

    pw = powder("Al2O3")
    cfg = BulkDensityConfig(powder=powder_spec("Al2O3"))
    rec = input_record("bulk-density", cfg)["powder"]
    assert sorted(rec) == [
        "c_res",
        "material",
        "mu_s",
        "name",
        "psd",
        "wall_c_res",
        "wall_material",
        "wall_mu_s",
    ]
    assert rec["name"] == "Al2O3" and rec["wall_material"] is None
    assert float(rec["mu_s"]) == pw.mu_s and float(rec["c_res"]) == pw.c_res
    assert float(rec["material"]["density"]) == pw.material.density
    assert float(rec["psd"]["d_min"]) == pw.psd.d_min
    # a sweep's override of mu_s lands in the record
    other = replace(cfg, powder=replace(cfg.powder, mu_s=0.3))
    assert input_record("bulk-density", other)["powder"]["mu_s"] == repr(0.3)
