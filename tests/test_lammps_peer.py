"""Tests of the LAMMPS peer run (the ``dem_lammps`` package).

Reference values are independent of the code under test: the paper's Table 5 (docs/physics.md,
"Powders and their data")
for the material, eq. 22 written out for the time step, the restitution formula for beta, the
JKR and dashpot formulas the coefficients are defined by, scipy's truncated log-normal for the
PSD and a brute-force pair loop for the contact count.

LAMMPS tests are skipped where the ``lammps`` pip wheel is absent
(``pip install "lammps>=2025.7.22" mpich``).
"""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

import dem_lammps as lp
from dem.errors import BackendError, DemInputError
from dem_lammps.errors import LammpsInputError, LammpsRunError, MpiNotFoundError

REPO = Path(__file__).resolve().parents[1]

# AlSi10Mg, Table 5 of the paper (docs/physics.md, "Powders and their data")
E_REAL, NU, RHO, MU_S, C_RES = 75e9, 0.33, 2670.0, 0.2, 0.54
MEDIAN_N, GSD_N, C_LOW, C_HIGH = 33.95e-6, 1.23, 20e-6, 60e-6
MU_R_RANGE, W_JKR_RANGE = (0.02, 0.12), (5e-4, 3.5e-3)


@pytest.fixture(scope="module")
def lammps_mod():
    pytest.importorskip("lammps")  # the package itself imports without libmpi
    return lp.load_lammps()


def test_bed_params_are_alsi10mg_of_table5():
    p = lp.bed_params()
    assert p["E"] == pytest.approx(1e-3 * E_REAL, rel=1e-15)
    assert (p["nu"], p["density"], p["mu_s"], p["c_res"]) == (NU, RHO, MU_S, C_RES)
    assert MU_R_RANGE[0] <= p["mu_r"] <= MU_R_RANGE[1]
    assert W_JKR_RANGE[0] <= p["w_jkr"] <= W_JKR_RANGE[1]
    assert p["gravity"] == 9.81
    # dt = 0.4 T_r at r_min = c_low / 2, eq. 22: T_r = pi r sqrt(rho / G) / (0.163 nu + 0.8766)
    g = p["E"] / (2.0 * (1.0 + NU))
    t_r = math.pi * (C_LOW / 2) * math.sqrt(RHO / g) / (0.163 * NU + 0.8766)
    assert p["dt"] == pytest.approx(0.4 * t_r, rel=1e-12)


def test_coefficient_mapping():
    params = lp.bed_params()
    r = np.full(10, 17e-6)
    c = lp.lammps_contact_coeffs(params, r)
    assert c["cohesion"] == params["w_jkr"]  # LAMMPS JKR cohesion = surface energy gamma
    c2 = lp.lammps_contact_coeffs({**params, "w_jkr_convention": "work_of_adhesion"}, r)
    assert c2["cohesion"] == pytest.approx(0.5 * params["w_jkr"])
    # beta of the restitution (docs/physics.md, "Normal and tangential damping"), as a positive
    # damping ratio
    lnc = math.log(C_RES)
    beta = -lnc / math.sqrt(lnc**2 + math.pi**2)
    assert c["beta"] == pytest.approx(beta, rel=1e-12)
    # reference contact: two 17 um spheres, R* = r / 2, m* = m / 2, E* = E / (2 (1 - nu^2))
    e_star = params["E"] / (2 * (1 - NU**2))
    r_star, m = 8.5e-6, 4 / 3 * math.pi * 17e-6**3 * RHO
    assert (c["E_star"], c["R_star_ref"], c["m_star_ref"]) == (
        pytest.approx(e_star, rel=1e-12),
        pytest.approx(r_star, rel=1e-12),
        pytest.approx(m / 2, rel=1e-12),
    )
    # a_ref is the zero-load JKR contact radius: LAMMPS's JKR force vanishes there
    a = c["a_ref"]
    f_jkr = 4 * e_star * a**3 / (3 * r_star) - math.sqrt(
        16 * math.pi * c["cohesion"] * e_star * a**3
    )
    assert abs(f_jkr) < 1e-9 * 4 * e_star * a**3 / (3 * r_star)
    # viscoelastic damping eta_n0 m* a equals the Tsuji dashpot 2 sqrt(5/6) beta sqrt(S_n m*)
    # at the reference contact (S_n = 2 E* a)
    assert c["eta_n0"] * (m / 2) * a == pytest.approx(
        2 * math.sqrt(5 / 6) * beta * math.sqrt(2 * e_star * a * m / 2), rel=1e-12
    )
    # rolling (Ai et al. 2011): k_r = 2.25 k_n mu_r^2 R*^2, C_r = 0.3 * 2 sqrt(I_r k_r),
    # I_r = 0.7 m r^2; LAMMPS sds takes k_r / R*^2 and C_r / R*^2
    k_r = 2.25 * (2 * e_star * a) * params["mu_r"] ** 2 * r_star**2
    assert c["k_roll"] * r_star**2 == pytest.approx(k_r, rel=1e-12)
    assert c["gamma_roll"] * r_star**2 == pytest.approx(
        0.6 * math.sqrt(0.7 * m * 17e-6**2 * k_r), rel=1e-12
    )
    args = lp.granular_model_args(c)
    assert args.startswith(f"jkr {params['E']:.9g} ") and "damping viscoelastic" in args
    assert f"tangential mindlin NULL 1 {MU_S:.9g}" in args and "rolling sds" in args
    assert lp.granular_model_args(c, 0.0).split()[4] == "0"  # cohesion off for settling


def test_make_test_bed_no_overlap():
    pos, r, box = lp.make_test_bed(300, seed=3)
    eps = 1e-12
    assert pos.shape == (300, 3)
    assert np.all(r >= C_LOW / 2 * (1 - eps)) and np.all(r <= C_HIGH / 2 * (1 + eps))
    assert lp.count_contacts(pos, r) == 0  # deposited at a 1 nm gap
    assert np.all(pos[:, 0] - r >= box[0, 0]) and np.all(pos[:, 0] + r <= box[0, 1])
    assert np.all(pos[:, 2] - r >= box[2, 0] - 1e-12)


def test_bed_diameters_follow_the_alsi10mg_psd():
    """Kolmogorov-Smirnov against the number-based log-normal of Table 5, capped."""
    _, r, _ = lp.make_test_bed(600, seed=4)
    dist = stats.lognorm(s=math.log(GSD_N), scale=MEDIAN_N)
    lo, hi = dist.cdf(C_LOW), dist.cdf(C_HIGH)
    ks = stats.kstest(2 * r, lambda d: (dist.cdf(np.clip(d, C_LOW, C_HIGH)) - lo) / (hi - lo))
    assert ks.pvalue > 1e-3


def test_count_contacts_against_brute_force():
    rng = np.random.default_rng(7)
    pos = rng.uniform(0, 200e-6, size=(150, 3))
    r = rng.uniform(10e-6, 20e-6, size=150)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    i, j = np.triu_indices(150, 1)
    assert lp.count_contacts(pos, r) == int(np.count_nonzero(d[i, j] < r[i] + r[j]))
    assert lp.count_contacts(pos, r, tol=2e-6) == int(
        np.count_nonzero(d[i, j] < r[i] + r[j] + 2e-6)
    )


def test_errors_are_in_the_project_hierarchy(monkeypatch):
    with pytest.raises(LammpsInputError, match="method"):
        lp.make_test_bed(10, method="hexagonal")
    assert issubclass(LammpsInputError, DemInputError) and issubclass(LammpsInputError, ValueError)
    with pytest.raises(LammpsInputError, match=r"\(N, 3\)"):
        lp.run_lammps_bed(
            np.zeros((3, 2)), np.full(3, 1e-5), np.zeros((3, 2)), lp.bed_params(), n_steps=1
        )
    # a launcher that fails: the driver reports it as a LammpsRunError
    import dem_lammps.driver as driver

    monkeypatch.setattr(driver, "find_mpiexec", lambda: "false")
    pos, r, box = lp.make_test_bed(50, seed=1, width=300e-6)
    with pytest.raises(LammpsRunError, match="worker failed") as ei:
        lp.run_lammps_bed(pos, r, box, lp.bed_params(), n_steps=1)
    assert isinstance(ei.value, BackendError) and isinstance(ei.value, RuntimeError)
    # no launcher at all
    import dem_lammps.mpi as mpi

    monkeypatch.delenv("PIDIM_MPIEXEC", raising=False)
    monkeypatch.setattr(mpi, "_env_prefixes", lambda: [])
    monkeypatch.setattr(mpi.shutil, "which", lambda name: None)
    with pytest.raises(MpiNotFoundError, match="mpiexec"):
        mpi.find_mpiexec()


def test_worker_does_not_import_the_engine_and_dem_does_not_import_dem_lammps():
    code = (
        "import sys, dem_lammps, dem_lammps.worker; "
        "print(sorted(m for m in sys.modules if m == 'dem' or m.startswith('dem.')))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"
    for f in (REPO / "dem").rglob("*.py"):
        text = f.read_text()
        assert "import dem_lammps" not in text and "from dem_lammps" not in text, f


def test_cli_usage():
    r = subprocess.run(
        [sys.executable, "-m", "dem_lammps"], capture_output=True, text=True, cwd=REPO
    )
    assert r.returncode == 2 and "bench" in r.stderr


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
    info = lp.lammps_version()
    assert info["has_granular"] and info["version"] >= 20250722


def test_tiny_bed_one_rank(lammps_mod):
    pos, r, box = lp.make_test_bed(200, seed=1)
    res = lp.run_lammps_bed(
        pos,
        r,
        box,
        lp.bed_params(),
        n_steps=200,
        nprocs=1,
        settle_stages=[(3000, 100.0, 0.0), (1000, 1.0, 1.0)],
    )
    assert res["particles"] == 200 and res["steps"] == 200 and res["ranks"] == 1
    assert res["lost_atoms"] == 0
    for k in ("wall_s", "loop_s", "particle_steps_per_s"):
        assert math.isfinite(res[k]) and res[k] > 0
    assert res["contacts_per_particle"] > 1.0
    # our geometric count agrees with LAMMPS's compute contact/atom
    assert res["contacts_per_particle_lammps"] == pytest.approx(
        res["contacts_per_particle"], abs=0.05
    )
    assert res["lammps_version"].endswith("2025") or res["lammps_version_int"] > 20250722
    assert np.all(np.isfinite(res["positions"]))


def test_tiny_bed_two_ranks(lammps_mod):
    pos, r, box = lp.make_test_bed(200, seed=2)
    res = lp.run_lammps_bed(pos, r, box, lp.bed_params(), n_steps=100, nprocs=2, settle_steps=500)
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
    a0 = (9 * math.pi * params["w_jkr"] * R**2 / E_star) ** (1 / 3)
    assert overlap == pytest.approx(a0**2 / (3 * R), rel=0.01)
    assert res["contacts_per_particle"] == 1.0


@pytest.mark.slow
def test_settled_bed_on_one_and_two_ranks(lammps_mod):
    """2,000-particle bed: ~4 p-p contacts per particle after settling, and the same settled
    state stepped on 1 and 2 ranks stays at the same contact density (speed is measured by
    ``benchmarks/bed.py``, not asserted here)."""
    pos, r, box = lp.make_test_bed(2000, seed=1)
    params = lp.bed_params()
    settled = lp.run_lammps_bed(
        pos,
        r,
        box,
        params,
        n_steps=0,
        nprocs=2,
        settle_stages=[(8000, 100.0, 0.0), (4000, 1.0, 1.0)],
    )
    assert 3.0 < settled["contacts_per_particle"] < 5.0
    one = lp.run_lammps_bed(settled["positions"], r, box, params, n_steps=1000, nprocs=1)
    two = lp.run_lammps_bed(settled["positions"], r, box, params, n_steps=1000, nprocs=2)
    for res in (one, two):
        assert res["lost_atoms"] == 0 and math.isfinite(res["particle_steps_per_s"])
        assert res["contacts_per_particle"] == pytest.approx(
            settled["contacts_per_particle"], abs=0.05
        )
