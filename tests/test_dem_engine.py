"""Engine invariants: neighbour list, energy, guards, checkpoints, threads, specialisation."""

import numba
import numpy as np
import pytest

import dem
from dem.kernels import ids
from dem.kernels.neighbours import build_pairs
from dem.kernels.step import pair_forces
from dem.kernels.walls import revolved_distance
from tests.dem_cases import R, material, materials
from tests.naive import brute_force_pairs, revolved_surface_points

PSD = dem.LogNormalPSD(33.95e-6, 1.23, 20e-6, 60e-6)


def box_walls(L, mat="m"):
    return [
        dem.Plane((0, 0, 0), (0, 0, 1), mat),
        dem.Plane((0, 0, L), (0, 0, -1), mat),
        dem.Plane((0, 0, 0), (1, 0, 0), mat),
        dem.Plane((L, 0, 0), (-1, 0, 0), mat),
        dem.Plane((0, 0, 0), (0, 1, 0), mat),
        dem.Plane((0, L, 0), (0, -1, 0), mat),
    ]


def gas(n=200, L=1e-3, f=0.05, speed=0.3, seed=1, **inter):
    """Spheres of random velocities in a closed box without gravity."""
    rng = np.random.default_rng(seed)
    ms = materials(**inter)
    x, r = dem.insert_random(
        (0, 0, 0), (L, L, L), np.full(n, 2 * R) * rng.uniform(0.8, 1.0, n), rng
    )
    p = dem.Particles.spheres(x, r, 0, ms, v=rng.normal(0, speed, (n, 3)))
    dt = dem.time_step(f, float(r.min()), material(), force=True)
    return dem.Simulation(
        p,
        ms,
        dt,
        ((-1e-4,) * 3, (L + 1e-4,) * 3),
        box_walls(L),
        gravity=(0, 0, 0),
        force_dt=True,
        max_overlap=0.5,
    )


def pile(n=300, seed=0, **kw):
    """A cohesive, frictional polydisperse pile falling into a walled box: every slot on."""
    rng = np.random.default_rng(seed)
    al = dem.Material("al", 75e6, 0.33, 2670.0)
    ms = dem.MaterialSet([al], {("al", "al"): dem.Interaction(0.2, 0.05, 0.54, 1e-3)})
    L = 0.5e-3
    x, r = dem.insert_random((0, 0, 0), (L, L, 2 * L), PSD.sample(n, rng), rng)
    p = dem.Particles.spheres(x, r, 0, ms)
    return dem.Simulation(
        p,
        ms,
        dem.time_step(0.4, 10e-6, al),
        ((-1e-4,) * 3, (L + 1e-4, L + 1e-4, 3 * L)),
        box_walls(L, "al")[:1] + box_walls(L, "al")[2:],
        **kw,
    )


# ------------------------------------------------------------------ neighbour list


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_neighbour_list_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = 600
    r = PSD.sample(n, rng) / 2
    x = rng.uniform(0, 0.6e-3, (n, 3))  # dense and overlapping on purpose
    reach = float(rng.uniform(1e-6, 8e-6))
    cell = 2 * r.max() + reach
    lo = np.zeros(3)
    dims = np.ceil(0.6e-3 / cell * np.ones(3)).astype(np.int64)
    row, pj = build_pairs(x, r, reach, lo, cell, dims)
    got = [(i, int(j)) for i in range(n) for j in pj[row[i] : row[i + 1]]]
    assert got == brute_force_pairs(x, r, reach)


def test_pair_list_holds_every_contact_while_particles_move():
    sim = gas(n=300, f=0.2)
    checked = 0
    for _ in range(20):
        sim.run(97, chunk=97)
        if sim._need_rebuild:
            continue  # the next step rebuilds first
        nl = sim._nl
        listed = {
            (i, int(j)) for i in range(sim.p.n) for j in nl["pj"][nl["row"][i] : nl["row"][i + 1]]
        }
        touching = set(brute_force_pairs(sim.p.x, sim.p.r, 0.0))
        assert touching <= listed
        checked += len(touching)
    assert sim.rebuilds > 1 and checked > 0


# ------------------------------------------------------------------ energy


def test_energy_drift_closed_box_undamped():
    sim = gas(n=500, f=0.05)
    e0 = sim.energy()["total"]
    sim.run(30000, chunk=5000)
    e1 = sim.energy()["total"]
    assert sim.model == dem.ContactModel("hertz", "none", "none", "none", "none")
    assert abs(e1 - e0) / e0 < 1e-4


# ------------------------------------------------------------------ guards


def test_time_step_above_rayleigh_is_refused():
    with pytest.raises(
        dem.DemInputError, match=r"dt_fraction f = T_sim/T_r = 1.5 > 1 .*0 < f <= 1"
    ):
        dem.time_step(1.5, R, material())
    p = dem.Particles.spheres([[0, 0, 0]], [R], 0, materials())
    with pytest.raises(dem.DemInputError, match=r"exceeds the Rayleigh time .*f = T_sim/T_r"):
        dem.Simulation(p, materials(), 2 * dem.rayleigh_time(R, material()), ((-1,) * 3, (1,) * 3))


def test_overlap_guard_names_the_stiffness():
    soft = dem.Material("m", 1e4, 0.3, 2500.0)
    ms = dem.MaterialSet([soft], {("m", "m"): dem.Interaction()})
    p = dem.Particles.spheres(
        [[-R - 1e-9, 0, 0], [R + 1e-9, 0, 0]], [R, R], 0, ms, v=[[0.5, 0, 0], [-0.5, 0, 0]]
    )
    sim = dem.Simulation(
        p, ms, dem.time_step(0.01, R, soft), ((-1e-3,) * 3, (1e-3,) * 3), gravity=(0, 0, 0)
    )
    with pytest.raises(dem.InstabilityError, match=r"exceeds max_overlap = 0.05.*raise E") as e:
        sim.run(100000)
    assert e.value.cause == "overlap" and e.value.knob == "youngs_modulus"


def test_overlap_guard_names_the_time_step():
    sim = gas(n=200, f=2.0)
    with pytest.raises(dem.InstabilityError, match=r"lower dt \(dt = ") as e:
        sim.run(10000)
    assert e.value.knob == "dt"


def test_overlap_guard_near_the_stiffness_limit_names_both_knobs(monkeypatch):
    """Too few steps per contact, and an impact that would overlap nearly max_overlap even
    when exactly integrated (PEEK's quick cups): the advice names the step and the
    stiffness."""
    sim = gas(n=200, f=2.0)
    peak = 0.9 * sim.max_overlap  # near the limit, below it
    monkeypatch.setattr(sim, "_impact_overlap", lambda v: (0.5, peak))
    with pytest.raises(
        dem.InstabilityError, match=r"lower dt .*already overlaps .* of the radius.*raising E"
    ):
        sim.run(10000)


def test_energy_guard_fires_on_unstable_integration():
    sim = gas(n=200, f=1.0)
    with pytest.raises(dem.InstabilityError, match=r"total energy grew .* lower dt \(dt = ") as e:
        sim.run(200000, chunk=500)
    assert e.value.cause == "energy"


def test_nonfinite_guard():
    # far above the Rayleigh time with the overlap guard switched off, velocities overflow
    sim = gas(n=100, f=20.0)
    sim.max_overlap = np.inf
    with pytest.raises(dem.InstabilityError, match=r"non-finite .* lower dt or E") as e:
        sim.run(100000, chunk=100000)
    assert e.value.cause == "nonfinite"


def test_absurd_surface_energy_is_refused():
    ms = materials(w_jkr=1e3)
    p = dem.Particles.spheres([[0, 0, 0], [2 * R, 0, 0]], [R, R], 0, ms)
    with pytest.raises(dem.DemInputError, match="w_jkr is so large .* lower w_jkr"):
        dem.Simulation(p, ms, 1e-8, ((-1e-3,) * 3, (1e-3,) * 3))


def test_guard_leaves_the_last_checkpoint_intact(tmp_path):
    sim = gas(n=200, f=1.0)
    sim.run(500)
    sim.save(tmp_path / "ok.npz")
    saved = sim.p.x.copy()
    with pytest.raises(dem.InstabilityError):
        sim.run(200000, chunk=500)
    restored = dem.Simulation.load(tmp_path / "ok.npz")
    assert np.array_equal(restored.p.x, saved) and restored.steps == 500


# ------------------------------------------------------------------ checkpoints, threads


def test_checkpoint_round_trip_is_exact(tmp_path):
    a = pile()
    a.run(1500)
    a.save(tmp_path / "c.npz")
    b = dem.Simulation.load(tmp_path / "c.npz")
    for f in ("x", "v", "w", "r", "m", "ids"):
        assert np.array_equal(getattr(a.p, f), getattr(b.p, f))
    a.run(1000)
    b.run(1000)
    assert a.steps == b.steps and a.time == b.time
    assert np.array_equal(a.p.x, b.p.x) and np.array_equal(a.p.w, b.p.w)


def test_bad_checkpoint_file_is_a_clear_error(tmp_path):
    (tmp_path / "bad.npz").write_text("not a checkpoint")
    with pytest.raises(dem.DemInputError, match="not a dem checkpoint"):
        dem.Simulation.load(tmp_path / "bad.npz")


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs NUMBA_NUM_THREADS >= 2")
def test_results_bitwise_identical_across_thread_counts():
    """The pile (300 particles, every slot on) with the parallel threshold at 0, so that the
    2-thread run really runs on 2 threads (8 chunks against 4)."""
    out = []
    try:
        for t in (1, 2):
            numba.set_num_threads(t)
            s = pile(parallel_threshold=0)
            s.run(1500)
            assert s.threads_used == t
            out.append((s.p.x.copy(), s.p.v.copy(), s.p.w.copy()))
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    for a, b in zip(*out):
        assert a.tobytes() == b.tobytes()


def test_deleting_particles_keeps_the_others_history():
    """A far-away particle that falls out of the domain changes nothing for the others."""
    a = pile()
    extra = dem.Particles.spheres(
        [[0.25e-3, 0.25e-3, 1.4e-3]], [15e-6], 0, a.materials, v=[[0, 0, 1.0]]
    )
    b = pile()
    b.add(extra)
    a.run(3000)
    b.run(3000)
    assert b.removed == 1 and b.p.n == a.p.n
    assert np.array_equal(a.p.x, b.p.x)


# ------------------------------------------------------------------ specialisation


def test_specialised_step_agrees_with_generic_step():
    results = {}
    for spec in (True, False):
        s = pile(specialise=spec)
        s.run(300)
        results[spec] = s.p.x.copy()
    assert np.array_equal(results[True], results[False])


def test_specialised_pair_loop_compiles_out_jkr():
    """w_jkr = 0 leaves no JKR arithmetic in the machine code of the pair loop (the JKR
    contact radius is the only code there that calls pow)."""
    fresh = numba.njit(parallel=ids.PARALLEL)(pair_forces.py_func)  # uncached: inspectable

    @numba.njit
    def compile_for(code):
        z3 = np.zeros((2, 3))
        z1 = np.ones(2)
        zi = np.zeros(2, dtype=np.int64)
        return fresh(
            z3,
            z3,
            z3,
            z1,
            z1,
            z1,
            zi,
            np.ones((1, 1, ids.NPARAM)),
            zi[:1],
            zi[1:],
            np.zeros((1, 6)),
            np.zeros(1, dtype=np.uint8),
            z3,
            z3,
            z3,
            z3,
            np.zeros((2, 3), dtype=np.uint8),
            False,
            zi[:1],  # klist: freezing is off, so the loop runs over every pair
            1,
            1e-9,
            1,
            numba.literally(code),
        )

    full = dem.ContactModel()
    no_jkr = dem.ContactModel(cohesion="none")
    pows = {}
    for model in (full, no_jkr):
        code = ids.encode(*model.ids, ids.WALL_PLANE)
        compile_for(code)
        sig = [s for s in fresh.signatures if s[-1].literal_value == code][0]
        asm = fresh.inspect_asm(sig)
        pows[model.cohesion] = sum(
            1 for line in asm.splitlines() if "pow" in line and ("movabs" in line or "call" in line)
        )
    assert pows["jkr-thornton"] > 0 and pows["none"] == 0


# ------------------------------------------------------------------ geometry, insertion


@pytest.mark.parametrize(
    "wall",
    [
        dem.Disc((0.1e-3, 0, 0), 1e-3, "m"),
        dem.Cylinder((0, 0, 0), 0.975e-3, 2.3e-3, "m"),
        dem.Cone((0, 0, 4e-3), 0.25e-3, 1.5e-3, 2e-3, "m"),
        dem.Cone((0, 0, 0), 1e-3, 0.2e-3, 1e-3, "m", axis=(1, 1, 0)),
    ],
)
def test_revolved_wall_distance_matches_sampled_surface(wall):
    table = wall.row(0)[None, :]
    s0, r0, s1, r1 = wall.segment()
    pts = revolved_surface_points(wall.centre, wall.axis, s0, r0, s1, r1)
    rng = np.random.default_rng(0)
    for q in rng.uniform(-3e-3, 5e-3, (40, 3)):
        d, nx, ny, nz = revolved_distance(table, 0, *q)
        ref = np.linalg.norm(pts - q, axis=1)
        assert d == pytest.approx(ref.min(), abs=1e-5)
        closest = q - d * np.array([nx, ny, nz])
        assert np.linalg.norm(pts - closest, axis=1).min() < 1e-5


def test_rayleigh_time_matches_table_5():
    for (e, nu, rho, dlow), tr in [
        ((75e9, 0.33, 2670, 20e-6), 1.04e-8),
        ((390e9, 0.225, 3970, 25e-6), 6.79e-9),
        ((3.7e9, 0.36, 1300, 30e-6), 4.93e-8),
    ]:
        assert dem.rayleigh_time(dlow / 2, dem.Material("x", e, nu, rho)) == pytest.approx(
            tr, rel=0.01
        )


def test_insertion_is_non_overlapping_seeded_and_within_caps():
    rng = np.random.default_rng(5)
    d = PSD.sample(2000, rng)
    assert d.min() >= 20e-6 and d.max() <= 60e-6
    assert np.median(d) == pytest.approx(33.95e-6, rel=0.03)
    x, r = dem.insert_random(
        (0, 0, 0), (1e-3, 1e-3, 1e-3), d, np.random.default_rng(1), cylinder=True
    )
    x2, _ = dem.insert_random(
        (0, 0, 0), (1e-3, 1e-3, 1e-3), d, np.random.default_rng(1), cylinder=True
    )
    assert np.array_equal(x, x2)
    gaps = np.linalg.norm(x[:, None] - x[None], axis=-1) - r[:, None] - r[None, :]
    assert gaps[np.triu_indices(len(r), 1)].min() >= 0
    assert np.all(np.hypot(x[:, 0] - 5e-4, x[:, 1] - 5e-4) <= 5e-4 - r + 1e-12)


@pytest.mark.parametrize(
    "bad, message",
    [
        (lambda: dem.Material("m", 1e8, 0.5, 2500.0), r"poisson_ratio = 0.5 is out of range"),
        (lambda: dem.Material("m", -1.0, 0.3, 2500.0), r"youngs_modulus \[Pa\] = -1.0"),
        (lambda: dem.Interaction(c_res=0.0), r"c_res = 0.0 is out of range: allowed 0.0 < c_res"),
        (lambda: dem.Interaction(c_res=1.2), r"c_res <= 1.0"),
        (lambda: dem.Interaction(w_jkr=-1e-3), r"w_jkr"),
        (lambda: dem.Particles.spheres([[0, 0, 0]], [-1e-6], 0, materials()), r"radii must be > 0"),
        (lambda: dem.LogNormalPSD(30e-6, 1.2, 60e-6, 20e-6), r"0 < d_min < d_max"),
        (lambda: dem.ContactModel(rolling="spring"), r"rolling model 'spring' is unknown"),
    ],
)
def test_bad_input_names_the_parameter(bad, message):
    with pytest.raises(dem.DemInputError, match=message):
        bad()


def test_units_are_checked_with_pint():
    u = dem.units.ureg
    m = dem.Material("m", 75 * u.GPa, 0.33, 2.67 * u("g/cm^3"))
    assert m.youngs_modulus == 75e9 and m.density == pytest.approx(2670.0)
    with pytest.raises(dem.DemInputError, match=r"youngs_modulus: expected a quantity in Pa"):
        dem.Material("m", 75 * u.meter, 0.33, 2670.0)
