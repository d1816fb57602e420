"""Tests of the LAMMPS peer run (dem/lammps_peer.py).

LAMMPS tests are skipped where the ``lammps`` pip wheel is absent
(``pip install "lammps>=2025.7.22" mpich``).
"""

import math

import numpy as np
import pytest

from dem import lammps_peer as lp


@pytest.fixture(scope="module")
def lammps_mod():
    pytest.importorskip("lammps")  # the package itself imports without libmpi
    return lp.load_lammps()


def test_coefficient_mapping():
    params = lp.bed_params()
    # Rayleigh time step for r_min = 10 um, E = 75 MPa
    assert params["dt"] == pytest.approx(1.3143e-7, rel=1e-3)
    r = np.full(10, 17e-6)
    c = lp.lammps_contact_coeffs(params, r)
    assert c["cohesion"] == params["w_jkr"]  # LAMMPS JKR cohesion = surface energy gamma
    c2 = lp.lammps_contact_coeffs({**params, "w_jkr_convention": "work_of_adhesion"}, r)
    assert c2["cohesion"] == pytest.approx(0.5 * params["w_jkr"])
    assert c["beta"] == pytest.approx(0.19247, rel=1e-4)
    assert c["eta_n0"] > 0 and c["k_roll"] > 0 and c["gamma_roll"] > 0
    args = lp.granular_model_args(c)
    assert args.startswith("jkr ") and "damping viscoelastic" in args
    assert "tangential mindlin NULL" in args and "rolling sds" in args


def test_make_test_bed_no_overlap():
    pos, r, box = lp.make_test_bed(300, seed=3)
    assert pos.shape == (300, 3) and np.all(r >= 10e-6) and np.all(r <= 30e-6)
    assert lp.count_contacts(pos, r) == 0  # deposited at a 1 nm gap
    assert np.all(pos[:, 0] - r >= box[0, 0]) and np.all(pos[:, 0] + r <= box[0, 1])
    assert np.all(pos[:, 2] - r >= box[2, 0] - 1e-12)


def test_load_lammps(lammps_mod):
    lmp = lammps_mod.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        assert lmp.has_package("GRANULAR")
        assert lmp.has_style("pair", "granular")
        assert lmp.has_style("fix", "wall/gran")
        assert lmp.version() >= 20250722
    finally:
        lmp.close()
    assert lp.find_mpiexec()


def test_tiny_bed_one_rank(lammps_mod):
    pos, r, box = lp.make_test_bed(200, seed=1)
    res = lp.run_lammps_bed(pos, r, box, lp.bed_params(), n_steps=200, nprocs=1,
                            settle_stages=[(3000, 100.0, 0.0), (1000, 1.0, 1.0)])
    assert res["particles"] == 200 and res["steps"] == 200 and res["ranks"] == 1
    assert res["lost_atoms"] == 0
    for k in ("wall_s", "loop_s", "particle_steps_per_s"):
        assert math.isfinite(res[k]) and res[k] > 0
    assert res["contacts_per_particle"] > 1.0
    # our geometric count agrees with LAMMPS's compute contact/atom
    assert res["contacts_per_particle_lammps"] == pytest.approx(res["contacts_per_particle"],
                                                                abs=0.05)
    assert res["lammps_version"].endswith("2025") or res["lammps_version_int"] > 20250722
    assert np.all(np.isfinite(res["positions"]))


def test_tiny_bed_two_ranks(lammps_mod):
    pos, r, box = lp.make_test_bed(200, seed=2)
    res = lp.run_lammps_bed(pos, r, box, lp.bed_params(), n_steps=100, nprocs=2,
                            settle_steps=500)
    assert res["ranks"] == 2 and res["lost_atoms"] == 0
    assert math.isfinite(res["particle_steps_per_s"])


def test_jkr_pair_sticks_at_equilibrium_overlap(lammps_mod):
    """Two touching spheres, no gravity: JKR adhesion pulls them to the
    zero-load overlap delta0 = a0^2 / (3 R*), a0 = (9 pi gamma R*^2 / E*)^(1/3)
    (LAMMPS cohesion = surface energy gamma)."""
    params = {**lp.bed_params(), "gravity": 0.0}
    r = np.array([20e-6, 20e-6])
    pos = np.array([[200e-6, 200e-6, 200e-6], [240e-6 - 1e-10, 200e-6, 200e-6]])
    box = np.array([[0, 400e-6], [0, 400e-6], [0, 400e-6]])
    res = lp.run_lammps_bed(pos, r, box, params, n_steps=3000, nprocs=1)
    d = np.linalg.norm(res["positions"][1] - res["positions"][0])
    overlap = 40e-6 - d
    R = 10e-6
    E_star = params["E"] / (2 * (1 - params["nu"] ** 2))
    a0 = (9 * math.pi * params["w_jkr"] * R ** 2 / E_star) ** (1 / 3)
    assert overlap == pytest.approx(a0 ** 2 / (3 * R), rel=0.01)
    assert res["contacts_per_particle"] == 1.0


@pytest.mark.slow
def test_settled_bed_scales_to_two_ranks(lammps_mod):
    """2,000-particle bed: ~4 p-p contacts per particle after settling; 2 ranks faster."""
    pos, r, box = lp.make_test_bed(2000, seed=1)
    params = lp.bed_params()
    settled = lp.run_lammps_bed(pos, r, box, params, n_steps=0, nprocs=2,
                                settle_stages=[(8000, 100.0, 0.0), (4000, 1.0, 1.0)])
    assert 3.0 < settled["contacts_per_particle"] < 5.0
    one = lp.run_lammps_bed(settled["positions"], r, box, params, n_steps=1000, nprocs=1)
    two = lp.run_lammps_bed(settled["positions"], r, box, params, n_steps=1000, nprocs=2)
    assert 3.0 < one["contacts_per_particle"] < 5.0
    assert two["particle_steps_per_s"] > 1.2 * one["particle_steps_per_s"]
