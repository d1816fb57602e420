"""The shipped powder data (paper Tables 1-5, docs/physics.md) and its loader dem.powders."""

import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from scipy import integrate, stats

import dem
from dem.errors import DemInputError
from dem.powders import PowderDataError, datasets_dir, load_powders, powder

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "datasets" / "powders"
T5 = "table5_simulation.csv"


@pytest.fixture(scope="module")
def powders():
    return load_powders(DATA)


def _copy(tmp_path):
    dst = tmp_path / "powders"
    shutil.copytree(DATA, dst)
    return dst


def _edit(path, old, new, count=1):
    text = path.read_text()
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, count))


# ---------------------------------------------------------------------------- round trip
def test_three_powders(powders):
    assert set(powders) == {"AlSi10Mg", "Al2O3", "PEEK"}
    for p in powders.values():
        assert isinstance(p, dem.powders.Powder)
        assert isinstance(p.material, dem.Material)
        assert isinstance(p.psd, dem.LogNormalPSD)
        with pytest.raises(AttributeError):
            p.mu_s = 1.0  # frozen


@pytest.mark.parametrize(
    "name, e, nu, rho, median, gsd, caps, a_ref, mu_s, mu_r, c_res, w, alpha, rho_s",
    [
        (
            "AlSi10Mg",
            75e9,
            0.33,
            2670,
            33.95e-6,
            1.23,
            (20e-6, 60e-6),
            3.27e-9,
            0.2,
            (0.02, 0.12),
            0.54,
            (5e-4, 3.5e-3),
            (60.73, 4.62),
            (1330, 12),
        ),
        (
            "Al2O3",
            390e9,
            0.225,
            3970,
            42.75e-6,
            1.24,
            (25e-6, 80e-6),
            6.14e-9,
            0.14,
            (0.014, 0.14),
            0.84,
            (5e-4, 2e-2),
            (61.96, 6.12),
            (1950, 16),
        ),
        (
            "PEEK",
            3.7e9,
            0.36,
            1300,
            47.71e-6,
            1.20,
            (30e-6, 80e-6),
            7.46e-9,
            0.52,
            (0.26, 0.52),
            0.84,
            (5e-4, 4e-3),
            (70.09, 5.62),
            (290, 3.5),
        ),
    ],
)
def test_spot_values_against_spec(
    powders, name, e, nu, rho, median, gsd, caps, a_ref, mu_s, mu_r, c_res, w, alpha, rho_s
):
    p = powders[name]
    approx = lambda v: pytest.approx(v, rel=1e-12)  # noqa: E731
    assert p.material.youngs_modulus == approx(e)
    assert p.material.poisson_ratio == approx(nu)
    assert p.material.density == approx(rho)
    assert (p.psd.median, p.psd.gsd) == (approx(median), approx(gsd))
    assert (p.psd.d_min, p.psd.d_max) == (approx(caps[0]), approx(caps[1]))
    assert p.A_refN == approx(a_ref)
    assert p.mu_s == approx(mu_s) and p.c_res == approx(c_res)
    assert p.mu_r_range == (approx(mu_r[0]), approx(mu_r[1]))
    assert p.w_jkr_range == (approx(w[0]), approx(w[1]))
    assert (p.angle_of_repose.value, p.angle_of_repose.u95) == (approx(alpha[0]), approx(alpha[1]))
    assert p.angle_of_repose.unit == "deg" and p.angle_of_repose.k == approx(2.26)
    assert (p.bulk_density.value, p.bulk_density.u95) == (approx(rho_s[0]), approx(rho_s[1]))
    assert p.bulk_density.k == approx(2.78) and p.bulk_density.p == approx(0.95)
    assert p.e_sim_range == (approx(1e-4 * e), approx(e))


def test_mass_based_and_extra_mu_s(powders):
    a = powders["AlSi10Mg"]
    assert (a.median_mass, a.gsd_mass) == (pytest.approx(35.33e-6), pytest.approx(1.26))
    assert a.mu_s_values == (0.2, 0.4)
    assert powders["PEEK"].median_mass == pytest.approx(50e-6)
    assert powders["Al2O3"].mu_s_values == (pytest.approx(0.14),)


def test_tables_2_3_pairs(powders):
    a, o, k = powders["AlSi10Mg"], powders["Al2O3"], powders["PEEK"]
    # Table 2 raw values, one row per powder/substrate, blank PEEK on Al2O3 kept as None
    assert a.sliding_friction_real["Al2O3"].value == pytest.approx(0.45)
    assert a.sliding_friction_real["Al2O3"].u95 == pytest.approx(0.1493)
    assert k.sliding_friction_real["Al2O3"] is None
    assert a.substrate_rz["Al2O3"] == pytest.approx(17.4e-6)
    # Table 3: Al sphere (stands for AlSi10Mg) on the PEEK substrate
    assert a.restitution_real["PEEK"].value == pytest.approx(0.80)
    # particle-particle: Table 5, = Table 2/3 diagonals (Al2O3 corrected by 1/2.37)
    assert o.sliding_friction_real["Al2O3"].value / 2.37 == pytest.approx(o.mu_s, abs=0.005)
    for p in (a, o, k):
        assert p.restitution_real[p.name].value == pytest.approx(p.c_res)
    # particle-wall: mu_s from Table 2 (Al2O3 wall / 2.37), c_res mean of both pairings
    wi = a.wall_interaction("Al2O3", mu_r=0.05, w_jkr=1e-3)
    assert isinstance(wi, dem.Interaction)
    assert wi.mu_s == pytest.approx(0.45 / 2.37)
    assert wi.c_res == pytest.approx(0.5 * (0.42 + 0.54))
    assert (wi.mu_r, wi.w_jkr) == (0.05, 1e-3)
    assert k.wall_interaction("AlSi10Mg").c_res == pytest.approx(0.5 * (0.97 + 0.80))
    with pytest.raises(DemInputError, match="Table 2 has no sliding friction"):
        k.wall_interaction("Al2O3")
    assert k.wall_interaction("Al2O3", mu_s=0.3).c_res == pytest.approx(0.5 * (0.91 + 0.78))
    pp = a.interaction(mu_r=0.1, w_jkr=2e-3)
    assert (pp.mu_s, pp.c_res, pp.mu_r, pp.w_jkr) == (0.2, 0.54, 0.1, 2e-3)


def test_material_set_and_scaling(powders):
    a = powders["AlSi10Mg"]
    m = a.scaled_material(1e-3)
    assert m.youngs_modulus == pytest.approx(75e9 * 1e-3) and m.poisson_ratio == 0.33
    ms = a.material_set(mu_r=0.05, w_jkr=1e-3, walls=("AlSi10Mg", "PEEK"), e_scale=1e-3)
    assert [x.name for x in ms.materials] == ["AlSi10Mg", "wall:AlSi10Mg", "wall:PEEK"]
    assert ms.materials[2].youngs_modulus == pytest.approx(3.7e9 * 1e-3)  # PEEK, Table 5
    # Table 3: the Al sphere on the PEEK substrate 0.80, the PEEK sphere on AlSi10Mg 0.97
    assert ms.interaction("AlSi10Mg", "wall:PEEK").c_res == pytest.approx(0.5 * (0.80 + 0.97))


def test_powder_lookup_and_unknown():
    assert powder("Al2O3").material.density == 3970
    with pytest.raises(PowderDataError, match="unknown powder 'Cu'"):
        powder("Cu")


# ---------------------------------------------------------------------------- A_ref, T_r
# Independent references: docs/physics.md ("Powders and their data") / Table 5 as printed, the PSD
# integrated with scipy's
# quadrature (no use of dem.LogNormalPSD), eq. 22 written out here.
SPEC_T5 = {  # median_N [m], gsd_N, c_low [m], c_high [m], A_refN [m^2], E [Pa], nu, rho, T_r [s]
    "AlSi10Mg": (33.95e-6, 1.23, 20e-6, 60e-6, 3.27e-9, 75e9, 0.33, 2670.0, 1.04e-8),
    "Al2O3": (42.75e-6, 1.24, 25e-6, 80e-6, 6.14e-9, 390e9, 0.225, 3970.0, 6.79e-9),
    "PEEK": (47.71e-6, 1.20, 30e-6, 80e-6, 7.46e-9, 3.7e9, 0.36, 1300.0, 4.93e-8),
}


def _capped_mean(name, f):
    """E[f(d)] of the number-based log-normal of diameters, capped to [c_low, c_high]."""
    median, gsd, lo, hi = SPEC_T5[name][:4]
    dist = stats.lognorm(s=math.log(gsd), scale=median)
    num = integrate.quad(lambda d: f(d) * dist.pdf(d), lo, hi, epsabs=0, epsrel=1e-12)[0]
    return num / (dist.cdf(hi) - dist.cdf(lo))


def _a_ref_quad(name):
    return _capped_mean(name, lambda d: math.pi * d * d)  # eq. 31


def _rayleigh(r, e, nu, rho):
    """Eq. 22: T_r = pi r sqrt(rho / G) / (0.163 nu + 0.8766), G = E / (2 (1 + nu))."""
    return math.pi * r * math.sqrt(rho / (e / (2.0 * (1.0 + nu)))) / (0.163 * nu + 0.8766)


@pytest.mark.parametrize("name", sorted(SPEC_T5))
def test_reference_surface_beside_table(powders, name):
    rep = powders[name].reference_surface_report()
    a_quad = _a_ref_quad(name)
    assert rep["table"] == pytest.approx(SPEC_T5[name][4], rel=1e-12)
    assert rep["computed"] == pytest.approx(a_quad, rel=1e-9)
    assert rep["rel_diff"] == pytest.approx(a_quad / SPEC_T5[name][4] - 1.0, abs=1e-9)
    assert rep["r_ref"] == pytest.approx(_capped_mean(name, lambda d: 0.5 * d), rel=1e-9)
    assert rep["surface_of_r_ref"] == pytest.approx(4 * math.pi * rep["r_ref"] ** 2, rel=1e-12)


def test_alsi10mg_has_the_large_a_ref_gap(powders):
    d = {n: abs(p.reference_surface_report()["rel_diff"]) for n, p in powders.items()}
    assert d["AlSi10Mg"] > 0.15
    assert d["Al2O3"] < 0.05 and d["PEEK"] < 0.05


@pytest.mark.parametrize("name", sorted(SPEC_T5))
def test_rayleigh_time_matches_table5(powders, name):
    p = powders[name]
    _, _, c_low, _, _, e, nu, rho, t_table = SPEC_T5[name]
    t = _rayleigh(c_low / 2, e, nu, rho)
    assert p.rayleigh_time() == pytest.approx(t, rel=1e-12)
    assert dem.rayleigh_time(p.psd.d_min / 2, p.material) == pytest.approx(t, rel=1e-12)
    # Table 5 prints T_r to three figures (docs/physics.md, "Time step and scaling")
    assert t == pytest.approx(t_table, rel=0.01) and p.T_r == pytest.approx(t_table, rel=1e-12)
    # upper end of T_sim: Rayleigh time at the smallest E_sim (1e-4 E_real), 100 T_r
    assert p.rayleigh_time(1e-4) == pytest.approx(
        _rayleigh(c_low / 2, 1e-4 * e, nu, rho), rel=1e-12
    )
    assert p.t_sim_range[1] == pytest.approx(100 * t_table, rel=1e-12)


# ---------------------------------------------------------------------------- corrupted data
def test_wrong_unit_names_file_column_and_expected_unit(tmp_path):
    d = _copy(tmp_path)
    _edit(d / T5, "E_real [Pa]", "E_real [m]")
    with pytest.raises(PowderDataError) as ei:
        load_powders(d)
    msg = str(ei.value)
    assert T5 in msg and "'E_real'" in msg and "[Pa]" in msg and "[m]" in msg


def test_dimensional_unit_for_gsd_is_refused(tmp_path):
    # the paper prints sigma_N in m; a header that follows it must not pass
    d = _copy(tmp_path)
    _edit(d / T5, "gsd_N [-]", "gsd_N [m]")
    with pytest.raises(PowderDataError, match=r"'gsd_N'.*expected \[-\]"):
        load_powders(d)


def test_angle_unit_is_not_dimensionless(tmp_path):
    d = _copy(tmp_path)
    _edit(d / "table4_targets.csv", "alpha_s_real [deg]", "alpha_s_real [-]")
    with pytest.raises(PowderDataError, match=r"table4_targets.csv.*'alpha_s_real'.*\[deg\]"):
        load_powders(d)


def test_convertible_unit_is_converted(tmp_path):
    d = _copy(tmp_path)
    _edit(d / T5, "c_low [um]", "c_low [mm]")
    _edit(
        d / T5,
        "AlSi10Mg,75e9,75e5,75e9,0.33,2670,5e-4,3.5e-3,3.27e-9,33.95,1.23,20,",
        "AlSi10Mg,75e9,75e5,75e9,0.33,2670,5e-4,3.5e-3,3.27e-9,33.95,1.23,0.020,",
    )
    _edit(d / T5, ",1.24,25,", ",1.24,0.025,")
    _edit(d / T5, ",1.20,30,", ",1.20,0.030,")
    p = load_powders(d)
    assert p["AlSi10Mg"].psd.d_min == pytest.approx(20e-6)


def test_missing_column(tmp_path):
    d = _copy(tmp_path)
    _edit(d / T5, "c_res_sim [-]", "c_rest [-]")
    with pytest.raises(PowderDataError) as ei:
        load_powders(d)
    msg = str(ei.value)
    assert T5 in msg and "missing column 'c_res_sim'" in msg and "c_res_sim [-]" in msg


def test_poisson_ratio_out_of_range(tmp_path):
    d = _copy(tmp_path)
    _edit(d / T5, ",0.33,2670,", ",0.6,2670,")
    with pytest.raises(PowderDataError) as ei:
        load_powders(d)
    msg = str(ei.value)
    assert T5 in msg and "'nu'" in msg and "0.6" in msg and "AlSi10Mg" in msg
    assert "0 < nu < 0.5" in msg


def test_restitution_out_of_range(tmp_path):
    d = _copy(tmp_path)
    _edit(d / "table3_restitution.csv", ",0.97,", ",1.07,")
    with pytest.raises(
        PowderDataError,
        match=r"table3_restitution.csv.*'c_res_real'.*"
        r"0 < c_res_real <= 1",
    ):
        load_powders(d)


def test_negative_friction_and_size(tmp_path):
    d = _copy(tmp_path)
    _edit(d / "table2_sliding_friction.csv", ",0.26,0.0025,", ",-0.26,0.0025,")
    with pytest.raises(PowderDataError, match=r"'mu_s_real'.*0 <= mu_s_real"):
        load_powders(d)
    d2 = _copy(tmp_path / "b")
    _edit(d2 / "table1_psd.csv", "PEEK,50,", "PEEK,-50,")
    with pytest.raises(PowderDataError, match=r"table1_psd.csv.*'median_m'.*0 < median_m"):
        load_powders(d2)


def test_non_finite_value_is_refused(tmp_path):
    # the range check is dem.units.check_range: inf is refused even where unbounded above
    d = _copy(tmp_path)
    _edit(d / T5, "AlSi10Mg,75e9,", "AlSi10Mg,inf,")
    with pytest.raises(
        PowderDataError,
        match=r"table5_simulation.csv line 2 \(AlSi10Mg\): "
        r"column 'E_real'.*not finite",
    ):
        load_powders(d)


def test_caps_order(tmp_path):
    d = _copy(tmp_path)
    _edit(d / T5, ",1.23,20,60,", ",1.23,60,20,")
    with pytest.raises(PowderDataError, match=r"'c_low'.*'c_high'.*c_low < c_high"):
        load_powders(d)


def test_empty_required_cell(tmp_path):
    d = _copy(tmp_path)
    _edit(d / T5, ",0.54,1.04e-8,", ",,1.04e-8,")
    with pytest.raises(PowderDataError, match=r"'c_res_sim' is empty"):
        load_powders(d)


def test_missing_file(tmp_path):
    d = _copy(tmp_path)
    (d / "table4_targets.csv").unlink()
    with pytest.raises(PowderDataError, match="table4_targets.csv.*not found"):
        load_powders(d)


# ---------------------------------------------------------------------------- locating
def test_default_location_is_source_tree(monkeypatch):
    monkeypatch.delenv("PIDIM_DATASETS", raising=False)
    assert datasets_dir() == DATA


def test_env_override(tmp_path, monkeypatch):
    d = _copy(tmp_path)
    _edit(d / T5, ",0.33,2670,", ",0.3,2670,")
    monkeypatch.setenv("PIDIM_DATASETS", str(tmp_path))
    assert datasets_dir() == d
    assert load_powders()["AlSi10Mg"].material.poisson_ratio == 0.3


def test_env_override_not_found(tmp_path, monkeypatch):
    monkeypatch.setenv("PIDIM_DATASETS", str(tmp_path / "nowhere"))
    with pytest.raises(PowderDataError, match="PIDIM_DATASETS"):
        load_powders()


# ---------------------------------------------------------------------------- script, CLI
def test_make_tables_check_passes_and_can_fail(tmp_path):
    script = REPO / "datasets" / "make_tables.py"
    ok = subprocess.run([sys.executable, str(script), "--check"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    d = _copy(tmp_path)
    _edit(d / "table4_targets.csv", "60.73", "60.74")
    bad = subprocess.run(
        [sys.executable, str(script), "--check", "--out", str(d)], capture_output=True, text=True
    )
    assert bad.returncode == 1 and "table4_targets.csv" in bad.stderr


def test_make_tables_regenerates_identical_files(tmp_path):
    script = REPO / "datasets" / "make_tables.py"
    subprocess.run(
        [sys.executable, str(script), "--out", str(tmp_path)], check=True, capture_output=True
    )
    for f in DATA.glob("*.csv"):
        assert (tmp_path / f.name).read_bytes() == f.read_bytes()


def test_cli_prints_table():
    r = subprocess.run(
        [sys.executable, "-m", "dem.powders"], capture_output=True, text=True, cwd=REPO
    )
    assert r.returncode == 0, r.stderr
    out = r.stdout
    gap = f"{_a_ref_quad('AlSi10Mg') / 3.27e-9 - 1:+.1%}"  # eq. 31 by quadrature vs Table 5
    for s in (
        "AlSi10Mg",
        "Al2O3",
        "PEEK",
        "A_refN Table 5",
        "3.27e-09",
        gap,
        "60.73 +- 4.62",
        "0.02 - 0.12",
    ):
        assert s in out


def test_cli_refuses_a_bad_folder(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "dem.powders", "--path", str(tmp_path / "none")],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    assert r.returncode == 2 and "does not exist" in r.stderr


def test_dem_does_not_import_pidim():
    code = "import sys, dem.powders; dem.powders.load_powders(); print('pidim' in sys.modules)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"


def test_public_names_of_the_package():
    import dem.powders as P

    for name in (
        "AL2O3_SUBSTRATE_CORRECTION",
        "ENV_VAR",
        "FILES",
        "OPTIONAL",
        "ORDERED",
        "ROUGH_SUBSTRATE",
        "Measurement",
        "Powder",
        "PowderDataError",
        "datasets_dir",
        "format_table",
        "load_powders",
        "main",
        "powder",
    ):
        assert hasattr(P, name), name
    assert issubclass(P.PowderDataError, DemInputError)
    assert P.AL2O3_SUBSTRATE_CORRECTION == 1.0 / 2.37  # section 3.2
