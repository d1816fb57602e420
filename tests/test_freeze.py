"""Freezing (docs/dem_engine.md, "Freezing"): a frozen particle never moves, a frozen bed
hit by a particle gives what an unfrozen one gives, energy across freeze and wake,
checkpoints with frozen particles, results independent of the chunk length, the forces
of frozen pairs kept across neighbour-list rebuilds, and the compacted lists of the step
(against their plain twin, and followed through wakes).

The bed: 150 spheres of about 50 um (tests.dem_cases' soft material, restitution 0.5,
mu_s 0.5) poured into a 0.5 mm square box and settled without freezing, once per session.
"""

import numba
import numpy as np
import pytest

import dem
from dem.freezing import Freezing
from dem.kernels.freeze import FROZEN, compact, list_woken
from dem.kernels.neighbours import build_pairs, reverse_index
from tests.dem_cases import R, material

L = 0.5e-3  # [m] box width
FREEZE = Freezing(speed=2e-3, steps=200, force=1.0)


def bed_materials(c_res=0.5, mu_s=0.5):
    return dem.MaterialSet([material()], {("m", "m"): dem.Interaction(mu_s=mu_s, c_res=c_res)})


def open_box(mat="m"):
    return [
        dem.Plane((0, 0, 0), (0, 0, 1), mat),
        dem.Plane((0, 0, 0), (1, 0, 0), mat),
        dem.Plane((L, 0, 0), (-1, 0, 0), mat),
        dem.Plane((0, 0, 0), (0, 1, 0), mat),
        dem.Plane((0, L, 0), (0, -1, 0), mat),
    ]


def new_bed(n=150, seed=0, **kw):
    rng = np.random.default_rng(seed)
    ms = bed_materials()
    x, r = dem.insert_random(
        (0, 0, 0), (L, L, 1.5e-3), np.full(n, 2 * R) * rng.uniform(0.9, 1.0, n), rng
    )
    p = dem.Particles.spheres(x, r, 0, ms)
    dt = dem.time_step(0.4, float(r.min()), material())
    return dem.Simulation(p, ms, dt, ((-1e-4,) * 3, (L + 1e-4, L + 1e-4, 3e-3)), open_box(), **kw)


@pytest.fixture(scope="module")
def settled_bed(tmp_path_factory):
    """The checkpoint of the settled bed (every particle slower than 1 mm/s)."""
    sim = new_bed()
    for _ in range(40):
        sim.run(2000)
        if np.abs(sim.p.v).max() < 1e-3:
            break
    assert np.abs(sim.p.v).max() < 1e-3, "the bed did not settle"
    path = tmp_path_factory.mktemp("bed") / "bed.npz"
    sim.save(path)
    return path


def loaded(path, freeze=FREEZE):
    sim = dem.Simulation.load(path)
    sim.set_freezing(freeze)
    return sim


def impactor(sim, seed, speed=0.5):
    """A sphere of radius R shot down onto the bed's middle from above its top, at a
    seeded place within 2R of the centre."""
    rng = np.random.default_rng(seed)
    top = float((sim.p.x[:, 2] + sim.p.r).max())
    xy = 0.5 * L + rng.uniform(-2 * R, 2 * R, 2)
    sim.add(
        dem.Particles.spheres(
            [[xy[0], xy[1], top + 1.5 * R]], [R], 0, sim.materials, v=[[0, 0, -speed]]
        )
    )


def test_freezing_thresholds_are_checked():
    with pytest.raises(dem.DemInputError, match=r"freeze speed \[m/s\] = -1"):
        Freezing(speed=-1)
    with pytest.raises(dem.DemInputError, match=r"freeze steps = 0 must be an integer"):
        Freezing(steps=0)
    with pytest.raises(dem.DemInputError, match=r"wake_force"):
        Freezing(wake_force=float("nan"))
    with pytest.raises(dem.DemInputError, match="freeze must be a dem.freezing.Freezing"):
        new_bed(n=2, freeze=1e-3)
    with pytest.raises(dem.DemInputError, match=r"freeze force \[-\] = 4.0"):
        Freezing(force=4.0)  # above wake_force: no hysteresis
    with pytest.raises(dem.DemInputError, match=r"freeze wake_speed \[m/s\] = 0.0001"):
        Freezing(wake_speed=1e-4)  # below the freeze speed
    with pytest.raises(dem.DemInputError, match=r"freeze every = 0 must be an integer"):
        Freezing(every=0)
    assert Freezing(speed=2e-3).wake_speed == 1e-2
    assert Freezing(**Freezing(speed=2e-3).to_dict()) == Freezing(speed=2e-3)


def test_a_frozen_particle_never_moves(settled_bed):
    """Step by step, through freezing and an impact that wakes part of the bed: a particle
    frozen before and after a step keeps its position bitwise and is at rest."""
    sim = loaded(settled_bed)
    sim.run(400, chunk=100)
    frozen0 = sim.frozen().sum()
    assert frozen0 > 0.8 * sim.p.n
    impactor(sim, 0)
    woke = 0
    for _ in range(600):
        before, x0 = sim.frozen(), sim.p.x.copy()
        sim.run(1, chunk=1)
        after = sim.frozen()
        still = before & after
        assert np.array_equal(sim.p.x[still], x0[still])
        assert not sim.p.v[after].any() and not sim.p.w[after].any()
        woke += int((before & ~after).sum())
    assert woke > 0


def observables(sim):
    """The impactor's final height and the bed's mean height [m]."""
    return np.array([sim.p.x[-1, 2], sim.p.x[:-1, 2].mean()])


@pytest.mark.slow
def test_impact_on_a_frozen_bed_matches_an_unfrozen_one(settled_bed):
    """Three seeded impacts on the bed, frozen and not: the mean outcome of the frozen runs
    (impactor height, mean bed height) lies within the seed-to-seed spread of the unfrozen
    ones; the frozen runs did freeze (they integrate fewer particle-steps: the impact wakes
    most of this small bed, so not many fewer)."""
    out = {True: [], False: []}
    work = {True: 0, False: 0}
    for freeze in (True, False):
        for seed in range(3):
            sim = loaded(settled_bed, FREEZE if freeze else None)
            sim.run(400, chunk=100)
            impactor(sim, seed)
            n0 = sim.integrated
            sim.run(12000, chunk=1000)
            work[freeze] += sim.integrated - n0
            out[freeze].append(observables(sim))
    frz, unf = np.array(out[True]), np.array(out[False])
    spread = unf.max(axis=0) - unf.min(axis=0)
    assert np.all(np.abs(frz.mean(axis=0) - unf.mean(axis=0)) <= spread)
    assert work[True] < work[False]


def test_energy_is_conserved_across_freeze_and_wake():
    """No gravity, elastic and frictionless: a 4 x 4 x 4 lattice at rest (gaps of 0.02 R)
    freezes whole; a sphere shot into it wakes the particles it reaches. The total energy
    after the impacts equals the energy before within 1e-4, as without freezing."""
    ms = bed_materials(c_res=1.0, mu_s=0.0)
    g = np.arange(4) * 2.02 * R
    lattice = np.array([[a, b, c] for a in g for b in g for c in g])
    x = np.vstack([lattice, [[-3 * R, 1.01 * R, 1.01 * R]]])
    v = np.zeros_like(x)
    v[-1, 0] = 0.3
    errors, frozen_seen = {}, {}
    for freeze in (FREEZE, None):
        p = dem.Particles.spheres(x, np.full(len(x), R), 0, ms, v=v)
        dt = dem.time_step(0.05, R, material())
        sim = dem.Simulation(
            p, ms, dt, ((-2e-3,) * 3, (2e-3,) * 3), gravity=(0, 0, 0), freeze=freeze
        )
        e0 = sim.energy()["total"]
        frozen = 0
        for _ in range(30):
            sim.run(1000, chunk=1000)
            frozen = max(frozen, int(sim.frozen().sum()))
        e1 = sim.energy()
        errors[freeze is not None] = abs(e1["total"] + e1["frozen_out"] - e0) / e0
        frozen_seen[freeze is not None] = frozen
        if freeze is not None:
            assert sim.integrated < 0.9 * sim.steps * sim.p.n  # the lattice was frozen
            assert int((~sim.frozen()).sum()) > 4  # the impacts woke several
    assert frozen_seen[True] >= 60 and frozen_seen[False] == 0
    assert errors[True] < 1e-4 and errors[False] < 1e-4


def test_checkpoint_with_frozen_particles_resumes_exactly(settled_bed, tmp_path):
    """A checkpoint taken while most of the bed is frozen, resumed through an impact that
    wakes it, equals the uninterrupted run bitwise (chunk boundaries alike)."""
    a = loaded(settled_bed)
    b = loaded(settled_bed)
    a.run(400, chunk=100)
    b.run(400, chunk=100)
    assert b.frozen().sum() > 0.5 * b.p.n
    b.save(tmp_path / "b.npz")
    c = dem.Simulation.load(tmp_path / "b.npz")
    assert np.array_equal(c.frozen(), b.frozen()) and c.freeze == b.freeze
    for sim in (a, c):
        impactor(sim, 1)
        sim.run(1500, chunk=500)
    for f in ("x", "v", "w"):
        assert getattr(a.p, f).tobytes() == getattr(c.p, f).tobytes()
    assert np.array_equal(a.frozen(), c.frozen())
    assert a.integrated == c.integrated and a.freeze_energy == c.freeze_energy


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs NUMBA_NUM_THREADS >= 2")
def test_freezing_is_bitwise_identical_across_thread_counts(settled_bed):
    """With the parallel threshold at 0 the 2-thread run really runs on 2 threads."""
    out = []
    try:
        for t in (1, 2):
            numba.set_num_threads(t)
            sim = loaded(settled_bed)
            sim.parallel_threshold = 0
            sim.run(400, chunk=100)
            assert sim.threads_used == t and sim.frozen().sum() > 0.5 * sim.p.n
            impactor(sim, 2)
            sim.run(2000, chunk=500)
            out.append((sim.p.x.copy(), sim.p.v.copy(), sim.frozen(), sim.integrated))
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    (xa, va, fa, na), (xb, vb, fb, nb) = out
    assert xa.tobytes() == xb.tobytes() and va.tobytes() == vb.tobytes()
    assert np.array_equal(fa, fb) and na == nb


def test_freeze_settings_key_a_run_only_when_freezing_is_on():
    """Off, the settings of freezing stay out of the input record (a run keeps the key it
    had before freezing existed); on, each of them is part of it."""
    from dem.scenes import SCENES

    scene, config = SCENES["bulk-density"]
    off = scene(config()).key()
    assert scene(config(freeze_steps=5, wake_force=2.0)).key() == off
    on = scene(config(freeze_speed=1e-3)).key()
    assert on != off
    assert scene(config(freeze_speed=1e-3, wake_force=2.0)).key() != on
    assert scene(config(freeze_speed=1e-3, freeze_steps=5)).key() != on
    with pytest.raises(dem.DemInputError, match=r"freeze speed \[m/s\] = -1.0"):
        config(freeze_speed=-1.0).validate()


def test_results_with_freezing_do_not_depend_on_the_chunk_length(settled_bed):
    """The forces of frozen pairs are kept between chunks and the freeze passes fall on
    multiples of ``every`` of the step count, so chunks of 100 and of 350 steps give the
    same run bitwise, through freezing, an impact and wakes."""
    out = []
    for chunk in (100, 350):
        sim = loaded(settled_bed)
        sim.run(400, chunk=chunk)
        impactor(sim, 1)
        sim.run(1400, chunk=chunk)
        out.append((sim.p.x.tobytes(), sim.p.v.tobytes(), sim.frozen(), sim.integrated))
    (xa, va, fa, na), (xb, vb, fb, nb) = out
    assert xa == xb and va == vb and np.array_equal(fa, fb) and na == nb


def test_frozen_pairs_keep_their_forces_across_rebuilds(settled_bed):
    """A particle shot through the empty space above the frozen bed forces neighbour-list
    rebuilds; it comes nowhere near the bed, which stays frozen (but for a few that the
    impulse rule wakes), and every pair of two particles frozen throughout keeps its force
    bitwise (carried, not recomputed)."""
    sim = loaded(settled_bed)
    sim.run(400, chunk=100)
    top = float((sim.p.x[:, 2] + sim.p.r).max())
    sim.add(
        dem.Particles.spheres(
            [[0.2 * L, 0.5 * L, top + 8 * R]], [R], 0, sim.materials, v=[[0.3, 0, 0]]
        )
    )
    sim.run(1, chunk=1)
    frozen0 = sim.frozen().copy()
    assert frozen0.sum() > 0.8 * (sim.p.n - 1)

    def frozen_pairs(s):
        nl = s._nl
        pi = np.repeat(np.arange(s.p.n), np.diff(nl["row"]))
        both = frozen0[pi] & frozen0[nl["pj"]] & (nl["active"] == 1)
        return {
            (int(i), int(j)): f.tobytes()
            for i, j, f in zip(pi[both], nl["pj"][both], nl["pf"][both])
        }

    before = frozen_pairs(sim)
    rebuilds, stayed = sim.rebuilds, frozen0.copy()
    for _ in range(10):  # a particle woken in 30 steps cannot freeze again (steps = 200)
        sim.run(30, chunk=30)
        stayed &= sim.frozen()
    assert sim.rebuilds - rebuilds >= 3
    assert stayed.sum() > 0.9 * frozen0.sum()
    frozen0 = stayed
    after = frozen_pairs(sim)
    assert after and all(before[k] == f for k, f in after.items())


def test_deleting_particles_keeps_the_forces_of_the_other_pairs(settled_bed):
    """Deleting particles of a frozen bed remaps the kept per-pair forces with the pair list
    (the pairs of the others keep theirs bitwise), wakes the frozen partners of the deleted
    ones (they lose a force), and the run goes on from them."""
    sim = loaded(settled_bed)
    sim.run(400, chunk=100)
    nl = sim._nl

    def forces(s):
        n = s._nl
        pi = np.repeat(np.arange(s.p.n), np.diff(n["row"]))
        ids = s.p.ids
        return {(int(ids[i]), int(ids[j])): f.tobytes() for i, j, f in zip(pi, n["pj"], n["pf"])}

    assert nl["pf"].shape[0] == nl["pj"].shape[0]
    before = forces(sim)
    gone = np.zeros(sim.p.n, dtype=bool)
    gone[[3, 70, 141]] = True
    lost = set(sim.p.ids[gone].tolist())
    pi = np.repeat(np.arange(sim.p.n), np.diff(nl["row"]))
    cut = gone[pi] | gone[nl["pj"]]
    partners = np.zeros(sim.p.n, dtype=bool)
    partners[pi[cut]] = partners[nl["pj"][cut]] = True
    partners &= ~gone
    assert sim.frozen()[partners].any()
    sim.remove(gone)
    assert not sim.frozen()[partners[~gone]].any()
    after = forces(sim)
    assert after == {k: f for k, f in before.items() if not lost & set(k)}
    sim.run(200, chunk=100)
    assert sim.frozen().sum() > 0.5 * sim.p.n


def lattice_pairs(seed):
    """A jittered 6 x 6 x 6 lattice of spheres of radius R at gaps of ~0.1 R: its pair
    list (row, pj, pi, rev_row, rev) and a seeded random freeze state (85 % frozen)."""
    rng = np.random.default_rng(seed)
    g = np.arange(6) * 2.1 * R
    x = np.array([[a, b, c] for a in g for b in g for c in g])
    x += rng.uniform(-0.02 * R, 0.02 * R, x.shape)
    n = len(x)
    r = np.full(n, R)
    cell = 2.5 * R
    dims = np.array([6, 6, 6], dtype=np.int64)
    row, pj = build_pairs(x, r, 0.3 * R, np.full(3, -R), cell, dims)
    rev_row, rev = reverse_index(row, pj, n)
    pi = np.repeat(np.arange(n), np.diff(row))
    frozen = np.zeros((n, 3), dtype=np.uint8)
    frozen[rng.random(n) < 0.85, 0] = FROZEN
    return (row, pj, pi, rev_row, rev), frozen


def needed(row, pj, frozen, full=False):
    """The plain-NumPy twin of the compaction: the pairs with a member not frozen (all with
    ``full``) and the particles not frozen or frozen in such a pair with one that is not."""
    pi = np.repeat(np.arange(row.shape[0] - 1), np.diff(row))
    fr = frozen[:, 0] == FROZEN
    pairs = ~(fr[pi] & fr[pj]) | full
    parts = ~fr
    mixed = fr[pi] != fr[pj]
    parts[pi[mixed]] = parts[pj[mixed]] = True
    return np.flatnonzero(pairs), np.flatnonzero(parts)


def compacted(row, pj, frozen, full=False):
    n, npair = row.shape[0] - 1, pj.shape[0]
    lists = (np.empty(npair, np.int64), np.zeros(npair, np.uint8))
    lists += (np.empty(n, np.int64), np.zeros(n, np.uint8))
    nk, npart = compact(row, pj, frozen, full, *lists)
    return lists, nk, npart


@pytest.mark.parametrize("seed", [0, 1])
def test_compacted_lists_are_what_a_step_can_touch(seed):
    """The compacted lists equal their plain twin: every pair with a member not frozen, in
    pair order, and every particle not frozen or frozen in such a pair; with ``full`` every
    pair. They are short when most is frozen."""
    (row, pj, *_), frozen = lattice_pairs(seed)
    for full in (True, False):
        (klist, _, plist, _), nk, npart = compacted(row, pj, frozen, full)
        pairs, parts = needed(row, pj, frozen, full)
        assert np.array_equal(klist[:nk], pairs) and np.array_equal(plist[:npart], parts)
    assert 0 < nk < 0.5 * pj.shape[0] and 0 < npart < row.shape[0] - 1
    frozen[:, 0] = FROZEN
    assert compacted(row, pj, frozen)[1:] == (0, 0)


def test_a_wake_lists_the_woken_particles_pairs_and_partners():
    """After frozen particles of the lists wake (and others freeze), the lists grown by
    ``list_woken`` hold every pair and particle the next step needs, each once; with no
    wake they stay as they were."""
    (row, pj, pi, rev_row, rev), frozen = lattice_pairs(2)
    (klist, kin, plist, pin), nk, npart = compacted(row, pj, frozen)
    pairs0, parts0 = klist[:nk].copy(), plist[:npart].copy()
    same = list_woken(row, pj, pi, rev_row, rev, frozen, klist, kin, nk, plist, pin, npart)
    assert same == (nk, npart)
    border = [p for p in parts0 if frozen[p, 0] == FROZEN]
    frozen[border[::3], 0] = 0  # woken
    active = [p for p in parts0 if frozen[p, 0] != FROZEN]
    frozen[active[::5], 0] = FROZEN  # frozen since: listed still, which is harmless
    nk, npart = list_woken(row, pj, pi, rev_row, rev, frozen, klist, kin, nk, plist, pin, npart)
    pairs, parts = needed(row, pj, frozen)
    assert set(pairs) <= set(klist[:nk]) and set(parts) <= set(plist[:npart])
    assert len(set(klist[:nk])) == nk and len(set(plist[:npart])) == npart
    assert not set(pairs) <= set(pairs0) and not set(parts) <= set(parts0)  # it grew
    assert np.array_equal(klist[: len(pairs0)], pairs0)


def test_a_step_visits_only_the_compacted_pairs_and_follows_wakes(settled_bed):
    """With most of the bed frozen the pair loop visits a small part of the pair list each
    step (all of it without freezing). An impact wakes part of the bed: one long chunk,
    whose lists grow at each wake and shrink after each freeze, gives the run of chunks of
    one step, whose lists are compacted afresh every step, bitwise."""
    plain = loaded(settled_bed, None)
    plain.run(1, chunk=1)
    v0, r0 = plain.pair_visits, plain.rebuilds
    plain.run(10, chunk=10)
    assert plain.rebuilds == r0 and plain.pair_visits - v0 == 10 * plain._nl["pj"].shape[0]
    out = []
    for chunk in (1, 600):
        sim = loaded(settled_bed)
        sim.run(400, chunk=100)
        v0, npair, frozen0 = sim.pair_visits, sim._nl["pj"].shape[0], sim.frozen().sum()
        sim.run(10, chunk=10)
        assert sim.pair_visits - v0 < 0.2 * 10 * npair
        impactor(sim, 1)
        sim.run(600, chunk=chunk)
        assert sim.frozen().sum() < frozen0 - 5  # it woke some (in this small bed: all)
        out.append((sim.p.x.tobytes(), sim.p.v.tobytes(), sim.p.w.tobytes(), sim.frozen()))
    (xa, va, wa, fa), (xb, vb, wb, fb) = out
    assert xa == xb and va == vb and wa == wb and np.array_equal(fa, fb)
