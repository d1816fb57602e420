"""The scenes on the LAMMPS backend (:mod:`dem_lammps.scene_backend`).

Skipped where the ``lammps`` module is not importable. The fast tests check what the backend
refuses, the records and keys, and that LAMMPS holds exactly our particles chunk after chunk
(the feeder's insertions, the spill removal, deletions of our own); the slow one runs a tiny
cup on both engines with the same seeds and compares rho_s.
"""

import numpy as np
import pytest

pytest.importorskip("lammps")
try:
    from dem_lammps.mpi import load_lammps

    load_lammps()
except (ImportError, OSError) as exc:  # pragma: no cover - a wheel without its MPI
    pytest.skip(f"lammps does not load: {exc}", allow_module_level=True)

from dem.errors import DemInputError  # noqa: E402
from dem.scenes import DONE, QUICK, BulkDensity, BulkDensityConfig, Interrupted  # noqa: E402
from dem.scenes.inputs import input_record  # noqa: E402
from dem.scenes.runner import new_state  # noqa: E402
from dem_lammps.errors import LammpsInputError  # noqa: E402
from dem_lammps.scene_backend import LammpsBackend, refusals  # noqa: E402

#: the sub-models LAMMPS runs like for like (docs/lammps.md)
LIKE_LAMMPS = dict(cohesion="jkr-fmin-thornton", damping="viscoelastic", rolling="epsd")
#: a cup of 0.2 x the paper's (0.39 mm across, about 6 particles wide at k = 2)
TINY = dict(QUICK["bulk-density"], scale=0.2)


def cup(backend="lammps", **kw):
    opts = dict(TINY, mu_r=0.15, w_jkr=2.5e-4, seed=1, backend=backend, **LIKE_LAMMPS)
    opts.update(kw)
    return BulkDensity(BulkDensityConfig(**opts))


def test_refuses_the_sub_models_lammps_lacks_naming_flag_and_closest(tmp_path):
    scene = BulkDensity(BulkDensityConfig(backend="lammps", w_jkr=1e-3, mu_r=0.1, **TINY))
    with pytest.raises(LammpsInputError) as err:
        scene.run(tmp_path / "run", progress=False)
    msg = str(err.value)
    # the defaults: JKR breaking at delta_c, Tsuji damping, CDT rolling
    assert "--cohesion jkr-thornton" in msg and "jkr-fmin-thornton" in msg
    assert "--damping tsuji" in msg and "viscoelastic" in msg
    assert "--rolling cdt" in msg and "epsd" in msg and "sds" in msg
    assert isinstance(err.value, DemInputError)
    assert not (tmp_path / "run").exists()  # refused before anything is written


@pytest.mark.parametrize(
    "kw, flag",
    [
        (dict(rolling="relative"), "--rolling relative"),
        (dict(cohesion="jkr-fmin"), "--cohesion jkr-fmin"),
        (dict(cohesion="jkr-fmin-overlap"), "|F_n + 2F_c|"),
        (dict(freeze_speed=1e-3), "--freeze-speed"),
    ],
)
def test_each_refusal_names_its_flag(kw, flag):
    with pytest.raises(LammpsInputError, match=f"{flag.replace('|', '[|]').replace('+', '[+]')}"):
        LammpsBackend().check(cup(**kw))


def test_like_for_like_models_and_reduced_ones_pass():
    LammpsBackend().check(cup())
    # without adhesion Tsuji damping maps exactly (coeff_restitution); mu_r = 0 drops CDT
    LammpsBackend().check(cup(w_jkr=0.0, damping="tsuji", rolling="cdt", mu_r=0.0))
    c = cup(w_jkr=0.0, damping="tsuji", mu_r=0.0).config
    assert refusals(c.contact_model().reduced_to(c.materials().interactions.values())) == []


def test_backend_is_recorded_only_when_not_ours():
    ours, theirs = cup(backend="dem"), cup()
    assert "backend" not in input_record(ours.name, ours.config)
    assert "backend" not in ours.config.to_record()
    assert input_record(theirs.name, theirs.config)["backend"] == "lammps"
    assert theirs.key() != ours.key()
    with pytest.raises(DemInputError, match="backend"):
        BulkDensityConfig(backend="gromacs").validate()


def _lammps_atoms(be):
    """LAMMPS's atoms as (tags, x) sorted by tag."""
    tag, x, *_ = be._local()
    order = np.argsort(tag)
    return tag[order], np.array(x[order])


def test_lammps_holds_exactly_our_particles_through_feeding_and_deletions():
    scene = cup(scale=0.15)
    sim = scene.build()
    be = LammpsBackend()
    be.check(scene)
    be.attach(scene, sim)
    state, rng = new_state(scene.phases.first), np.random.default_rng(scene.config.seed)
    try:
        forced, changes = 0, []
        for k in range(400):  # to the end of the pour and the settling
            if state["phase"] == DONE or (forced and sim.removed > forced):
                break  # spilled particles deleted as well
            be.advance(sim, scene.config.chunk)
            scene.phases.advance(sim, state, rng)
            if k == 40:  # a deletion of our own, in the middle of the arrays
                mask = np.zeros(sim.p.n, dtype=bool)
                mask[sim.p.n // 3 : sim.p.n // 3 + 5] = True
                forced = int(mask.sum())
                sim.remove(mask)
            changes.append(be._push(sim))
            tags, x = _lammps_atoms(be)
            assert len(tags) == sim.p.n
            # the same particles: each of ours at its LAMMPS atom's position
            mine = np.argsort(be._tags)
            assert np.array_equal(be._tags[mine], tags)
            assert np.array_equal(sim.p.x[mine], x)
        cost = be.info()["cost"]
        assert state["inserted"] > 0 and cost["created"] == state["inserted"]
        assert forced == 5 and cost["deleted"] == sim.removed > forced  # spills too
        assert sim.p.n == state["inserted"] - sim.removed
        assert cost["setups"] < cost["runs"]  # unchanged chunks run on without a set-up
        # the test pushes itself: the run after each push that changed atoms still sets up
        assert cost["setups"] >= sum(changes[:-1]) > 0
    finally:
        be.close()


def test_run_record_names_the_backend_and_version(tmp_path):
    """A run of a cup 0.15 x the paper's (about 10 s): measured, the record says LAMMPS and
    its version, and the set-ups cost a small part of LAMMPS's time."""
    scene = cup(scale=0.15)
    rec = scene.run(tmp_path, progress=False)
    assert rec["status"] == "ok", rec["status_reason"]
    assert rec["backend"] == "lammps" and rec["lammps_version"][-4:].isdigit()
    assert rec["engine"].endswith(f"dynamics lammps {rec['lammps_version']}")
    assert rec["key"] == scene.key() != cup(scale=0.15, backend="dem").key()
    assert rec["result"]["bulk_density_kg_m3"] > 0
    cost = rec["backend_info"]["cost"]
    assert cost["steps"] <= rec["steps"] and cost["created"] == rec["particles_inserted"]
    assert cost["restart_s"] < 0.5 * cost["run_wall_s"]
    assert rec["particles_left"] == rec["particles_inserted"] - rec["particles_removed"]


def test_a_resumed_run_restarts_lammps_with_its_contact_history(tmp_path):
    """The checkpoint's companions (LAMMPS's restart file and atom map) bring back the same
    atoms; one more chunk from them agrees with the run that went on (to rounding: the
    restored run starts with a set-up), and a run stopped and resumed finishes."""
    from dem import Simulation

    scene = cup(scale=0.15)
    sim = scene.build()
    a = LammpsBackend()
    a.attach(scene, sim)
    state, rng = new_state(scene.phases.first), np.random.default_rng(1)
    try:
        for _ in range(60):
            a.advance(sim, scene.config.chunk)
            scene.phases.advance(sim, state, rng)
        ckpt = tmp_path / "checkpoint.npz"
        sim.save(ckpt)
        a.save(ckpt, sim)
        twin = Simulation.load(ckpt)
        b = LammpsBackend()
        b.attach(scene, twin, ckpt)
        try:
            assert b.info()["cost"]["restored"] == 1
            assert np.array_equal(_lammps_atoms(a)[1], _lammps_atoms(b)[1])
            a.advance(sim, scene.config.chunk)
            b.advance(twin, scene.config.chunk)
            assert twin.p.n == sim.p.n > 0
            assert np.allclose(twin.p.x, sim.p.x, rtol=0, atol=1e-6 * scene.config.psd.d_min)
        finally:
            b.close()
    finally:
        a.close()
    # through the runner: stopped, then resumed from the checkpoint and its companions
    with pytest.raises(Interrupted):
        cup(scale=0.15).run(tmp_path / "run", progress=False, stop_after_chunks=50)
    assert (tmp_path / "run" / "checkpoint.npz.lammps").exists()
    rec = cup(scale=0.15).run(tmp_path / "run", progress=False)
    assert rec["status"] == "ok" and rec["backend_info"]["cost"]["restored"] == 1


@pytest.mark.slow
def test_tiny_cup_agrees_between_the_engines(tmp_path):
    """rho_s of a tiny cup on both engines, three seeds each, the same sub-models: the
    means agree within 6 % (about twice the seed-to-seed spread of either at this size, ~60
    particles in the cup), and the LAMMPS record says so."""
    rho = {"dem": [], "lammps": []}
    for seed in (1, 2, 3):
        for backend in rho:
            rec = cup(backend=backend, seed=seed).run(tmp_path / f"{backend}{seed}", progress=False)
            assert rec["status"] == "ok", rec["status_reason"]
            assert rec["backend"] == backend
            rho[backend].append(rec["result"]["bulk_density_kg_m3"])
    assert rec["lammps_version"] and rec["backend_info"]["cost"]["runs"] > 0
    ours, theirs = np.mean(rho["dem"]), np.mean(rho["lammps"])
    assert theirs == pytest.approx(ours, rel=0.06), rho


@pytest.mark.slow
def test_quick_cup_agrees_between_the_engines(tmp_path):
    """The quick cup itself (scale 0.3, k = 2, about 770 particles fed) on both engines,
    like for like, one seed: rho_s within 4 % (measured: 1344 and 1357 kg/m^3 at seed 1,
    1366 and 1364 at seed 2; the seed-to-seed sd of either is about 1 %, so two
    realisations differ by about 1.4 % sd)."""
    rho = {}
    for backend in ("dem", "lammps"):
        rec = cup(backend=backend, scale=QUICK["bulk-density"]["scale"]).run(
            tmp_path / backend, progress=False
        )
        assert rec["status"] == "ok", rec["status_reason"]
        rho[backend] = rec["result"]["bulk_density_kg_m3"]
    assert rho["lammps"] == pytest.approx(rho["dem"], rel=0.04), rho


def test_pair_coefficients_are_those_of_dem_lammps_coefficients():
    """The scene's particle-particle model equals the bed's mapping
    (:func:`dem_lammps.coefficients.lammps_contact_coeffs`) for the same material and PSD
    median: JKR with gamma, viscoelastic eta_n0, Mindlin, sds rolling k and gamma."""
    from dem_lammps.coefficients import lammps_contact_coeffs
    from dem_lammps.scene_backend import granular_args

    c = cup().config
    ms = c.materials()
    solid = ms.materials[0]
    inter = ms.interaction(solid.name, solid.name)
    model = c.contact_model().reduced_to(ms.interactions.values())
    words = granular_args(model, inter, solid, solid, c.psd.median / 2, wall=False).split()
    params = dict(
        E=solid.youngs_modulus, nu=solid.poisson_ratio, density=solid.density,
        w_jkr=inter.w_jkr, c_res=inter.c_res, mu_s=inter.mu_s, mu_r=inter.mu_r,
    )  # fmt: skip
    ref = lammps_contact_coeffs(params, [c.psd.median / 2])
    assert words[:1] == ["jkr"] and words[5:7] == ["damping", "viscoelastic"]
    got = dict(E=words[1], eta_n0=words[2], nu=words[3], cohesion=words[4])
    got.update(mu_s=words[11], k_roll=words[14], gamma_roll=words[15], mu_r=words[16])
    for k, v in got.items():
        assert float(v) == pytest.approx(ref[k], rel=1e-9), k


@pytest.mark.parametrize("w_jkr", [0.0, 2.5e-4])
def test_our_sds_rolling_is_the_deck_that_lammps_runs_for_epsd(w_jkr):
    """``--rolling sds`` derives its spring and dashpot where the LAMMPS backend maps EPSD:
    the particle pair's and every wall's ``pair_style granular`` model is the same string
    under ``rolling sds`` as under ``rolling epsd`` (so a LAMMPS run of either is the same
    run, and our ``sds`` run differs from it in the engine alone)."""
    from dem_lammps.scene_backend import granular_args

    decks = {}
    for rolling in ("epsd", "sds"):
        c = cup(rolling=rolling, w_jkr=w_jkr).config
        ms = c.materials()
        model = c.contact_model().reduced_to(ms.interactions.values())
        solid = ms.materials[0]
        decks[rolling] = [
            granular_args(model, ms.interaction(solid.name, m.name), solid, m, c.psd.median / 2,
                          wall=m.name != solid.name)
            for m in ms.materials
        ]  # fmt: skip
    assert len(decks["sds"]) == 2 and "rolling sds" in decks["sds"][1]
    for epsd, sds in zip(decks["epsd"], decks["sds"], strict=True):
        we, ws = epsd.split(), sds.split()
        assert we[:-3] == ws[:-3]
        np.testing.assert_allclose([float(x) for x in ws[-3:]], [float(x) for x in we[-3:]],
                                   rtol=1e-11)  # fmt: skip
    assert decks["sds"][0] != decks["sds"][1]  # the wall's reference contact is its own


def test_walls_map_to_regions_along_z_only():
    from dem.walls import Cone, Cylinder, Disc, Plane
    from dem_lammps.scene_backend import region_command

    d = 1e-5
    disc = region_command("w0", Disc((0, 0, 0), 1e-3, "wall"), d)
    assert disc.split()[2:] == "cylinder z 0 0 0.001 -1e-08 0 side out units box".split()
    tube = region_command("w1", Cylinder((0, 0, 0), 5e-4, 2e-4, "wall"), d)
    assert tube.endswith("0 0.0002 open 1 open 2 units box")
    funnel = region_command("w2", Cone((0, 0, 1e-3), 1e-4, 3e-4, 5e-4, "wall"), d)
    assert "cone z 0 0 0.0001 0.0003 0.001 0.0015 open 1 open 2" in funnel
    down = region_command("w3", Cone((0, 0, 1e-3), 1e-4, 3e-4, 5e-4, "wall", (0, 0, -1)), d)
    assert "cone z 0 0 0.0003 0.0001 0.0005 0.001" in down
    assert "plane 0 0 0 0 0 1 side in" in region_command("w4", Plane((0, 0, 0), (0, 0, 2), "w"), d)
    with pytest.raises(LammpsInputError, match="along z only"):
        region_command("w5", Cylinder((0, 0, 0), 5e-4, 2e-4, "wall", (1, 0, 0)), d)


def test_a_wall_of_another_solid_keeps_our_effective_moduli():
    """LAMMPS mixes a wall contact as if both bodies had the fix's (E, nu): the pair chosen
    gives our E* and G* of the two solids."""
    from dem.materials import Material, effective_modulus, effective_shear_modulus
    from dem_lammps.scene_backend import lammps_elastic

    a, b = Material("p", 7.5e7, 0.33, 2670.0), Material("w", 2e8, 0.28, 7800.0)
    e, nu = lammps_elastic(a, b)
    same = Material("x", e, nu, 1.0)
    assert effective_modulus(same, same) == pytest.approx(effective_modulus(a, b), rel=1e-12)
    assert effective_shear_modulus(same, same) == pytest.approx(
        effective_shear_modulus(a, b), rel=1e-12
    )
    assert lammps_elastic(a, a) == (7.5e7, 0.33)


def test_the_heap_runs_on_lammps_with_its_table_and_lip(tmp_path):
    """The repose scene's walls (a disc and its lip) and feeder on LAMMPS: the first chunks
    run, the particles fall towards the table, none is lost by LAMMPS."""
    from dem.scenes import Repose, ReposeConfig

    scene = Repose(ReposeConfig(**dict(QUICK["repose"], mu_r=0.15, w_jkr=2.5e-4, **LIKE_LAMMPS)))
    cfg = scene.config
    sim = scene.build()
    be = LammpsBackend()
    be.check(scene)
    be.attach(scene, sim)
    assert sum("wall/gran/region" in c for c in be.commands) == len(scene.walls) == 2
    state, rng = new_state(scene.phases.first), np.random.default_rng(0)
    try:
        for _ in range(30):
            be.advance(sim, cfg.chunk)
            scene.phases.advance(sim, state, rng)
        assert state["inserted"] > 0 and be.info()["cost"]["lost"] == 0
        assert sim.p.x[:, 2].min() < scene.feeder.z0  # they fall
        assert np.all(np.isfinite(sim.p.v))
    finally:
        be.close()


@pytest.mark.parametrize(
    "kw",
    [
        dict(w_jkr=0.0, damping="tsuji", rolling="epsd"),  # hertz/material, coeff_restitution
        dict(cohesion="none", damping="none", rolling="cdt", mu_r=0.0),  # no damping, rolling
    ],
)
def test_the_cohesionless_mappings_run(kw):
    scene = cup(scale=0.15, **kw)
    sim = scene.build()
    be = LammpsBackend()
    be.check(scene)
    be.attach(scene, sim)
    state, rng = new_state(scene.phases.first), np.random.default_rng(0)
    try:
        for _ in range(10):
            be.advance(sim, scene.config.chunk)
            scene.phases.advance(sim, state, rng)
        pair = next(c for c in be.commands if c.startswith("pair_coeff"))
        assert pair.split()[3] == "hertz/material"
        assert ("coeff_restitution" in pair) == (kw["damping"] == "tsuji")
        assert ("rolling sds" in pair) == (kw["rolling"] == "epsd")
        assert state["inserted"] == sim.p.n > 0
    finally:
        be.close()


@pytest.mark.parametrize("twisting", ["marshall", "marshall-lammps"])
def test_marshall_twisting_maps_to_lammps_marshall(twisting):
    """Both of our Marshall models run on LAMMPS as its ``twisting marshall`` (exactly the
    second, ours with LAMMPS's spring)."""
    from dem_lammps.scene_backend import granular_args

    c = cup(twisting=twisting).config
    ms = c.materials()
    solid = ms.materials[0]
    model = c.contact_model().reduced_to(ms.interactions.values())
    assert model.twisting == twisting and refusals(model) == []
    args = granular_args(model, ms.interaction(solid.name, solid.name), solid, solid, 1e-5, False)
    assert args.endswith(" twisting marshall")
    assert "twisting" not in granular_args(
        cup().config.contact_model(), ms.interaction(solid.name, solid.name), solid, solid,
        1e-5, False,
    )  # fmt: skip
