"""Bad and extreme input at every boundary: the pidim CLI and API, and the dem API.

Each case asserts a non-zero exit with exactly one line on stderr naming the parameter and no
traceback (CLIs), or a specific error whose one-line message names the parameter (API), or,
where the input is legitimate, a correct result. No DEM step is run: every check happens
before the kernels, so the module needs no compilation.
"""

import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import sympy

import dem
import pidim
from dem.units import check_range
from pidim.cli import main as pidim_main
from pidim.errors import ExpressionError, PidimError, VariableError
from tests.dem_cases import BOX, R, material, materials

PAPER_ARGS = ["E=Pa", "w=J/m^2", "rho=kg/m^3", "A=m^2", "rho_s=kg/m^3", "g=m/s^2"]
PAPER = pidim.as_variables([pidim.parse_variable_spec(s) for s in PAPER_ARGS])
NAN, INF = float("nan"), float("inf")


def one_line(exc_info):
    msg = str(exc_info.value)
    assert msg and "\n" not in msg and len(msg) < 500, msg
    return msg


def run_pidim(capsys, argv):
    code = pidim_main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code, err, culprit):
    assert code != 0
    assert err.strip() and err.strip().count("\n") == 0 and len(err) < 500, err
    assert "Traceback" not in err
    assert culprit in err, err


# ------------------------------------------------------------------ pidim CLI: bad input

DEEP = "(" * 500 + "E" + ")" * 500
NESTED = "(" * 60 + "E" + ")" * 60
LONG = "*".join(["E"] * 50000)  # 99,999 characters


@pytest.mark.parametrize(
    "argv, culprit",
    [
        (["check", "E**(1/0)", "E=Pa"], "division by zero"),  # was "nan: dimensionless"
        (["check", "1/0*E", "E=Pa"], "division by zero"),
        (["check", "E**(0**-1)", "E=Pa"], "division by zero"),
        (["check", "E**(1e999)", "E=Pa"], "non-finite number inf"),  # was a ValueError traceback
        (["check", "E**(9**9**9)", "E=Pa"], "too large"),  # was a hang
        (["check", "E**(10**100)", "E=Pa"], "exponent 1e+100"),
        (["check", DEEP, "E=Pa"], "too long"),  # was a traceback
        (["check", NESTED, "E=Pa"], "nests parentheses 60 deep"),
        (["check", LONG, "E=Pa"], "too long"),  # was a RecursionError
        (["check", "", "E=Pa"], "empty expression"),
        (["check", "E**pi", "E=Pa"], "not a rational number"),  # was a 7-digit fraction
        (["check", "E*" + "-" * 990 + "1", "E=Pa"], "too complex"),
        (["check", "0*E", "E=Pa"], "zero"),  # was "0: dimensionless"
        (["check", "E*w", "E=Pa", "E=m"], "duplicate variable name 'E'"),
        (["check", "E"], "variables"),
        (["groups", *PAPER_ARGS, "--all", "--limit", "0"], "--limit"),  # was: one set shown
        (["groups", *PAPER_ARGS, "--all", "--limit", "-3"], "--limit"),
        (["groups", *PAPER_ARGS, "--all", "--limit", "two"], "--limit"),
        (["groups", *PAPER_ARGS, "--limit", "2"], "--limit"),  # was silently ignored
        (["groups", *PAPER_ARGS, "--all", "--repeating", "E,rho,A"], "--repeating"),
        (["groups", "--paper", "E=Pa"], "--paper"),
        (["groups", "E=", "w=J/m^2"], "'E='"),  # was: E dimensionless
        (["groups", "E=Pa", "E=m"], "duplicate variable name 'E'"),
        (["groups", "x=m**nan", "y=m"], "m**nan"),  # was a ValueError traceback
        (["groups", "x=m**(9**9**9)", "y=m"], "exponent must be a plain number"),  # was a hang
        (["groups", "x=m**2000", "y=m"], "exponent 2000 is too large"),
        (["groups", "g=nan m/s^2", "L=m"], "non-finite magnitude"),
        (["groups", "g=1e999 m/s^2", "L=m"], "non-finite magnitude"),
        (["groups", "L=kg*", "t=s"], "malformed unit 'kg*'"),
        (["matrix"], "variables"),
    ],
)
def test_pidim_cli_bad_input_is_one_line(capsys, argv, culprit):
    code, out, err = run_pidim(capsys, argv)
    assert code == 2
    assert_one_line_error(code, err, culprit)
    assert err.startswith("pidim: error:")


# through the real entry point (each case also runs in-process above; a subprocess costs the
# interpreter's start, so two are enough to show that nothing escapes as a traceback)
@pytest.mark.parametrize(
    "argv, culprit",
    [
        (["check", "E**(1/0)", "E=Pa"], "division by zero"),
        (["check", NESTED, "E=Pa"], "nests parentheses"),
    ],
)
def test_pidim_cli_subprocess_has_no_traceback(argv, culprit):
    res = subprocess.run(
        [sys.executable, "-m", "pidim.cli", *argv], capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 2
    assert_one_line_error(res.returncode, res.stderr, culprit)
    assert res.stdout == ""


# ------------------------------------------------------------------ pidim CLI: legitimate extremes


def test_limit_one_lists_exactly_one_set(capsys):
    code, out, err = run_pidim(capsys, ["groups", *PAPER_ARGS, "--all", "--limit", "1"])
    assert code == 0 and err == ""
    assert "1 valid repeating sets (capped)" in out
    assert "[1] repeating: A, E, g" in out and "[2]" not in out


def test_limit_help_says_at_least_one(capsys):
    with pytest.raises(SystemExit):
        pidim.cli._build_parser().parse_args(["groups", "--help"])
    assert "integer >= 1" in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize(
    "expr, residual",
    [
        ("(" * 50 + "E" + ")" * 50, "[mass]^1 [length]^-1 [time]^-2"),  # at the nesting limit
        ("*".join(["E"] * 450), "[mass]^450 [length]^-450 [time]^-900"),  # 899 characters
        ("E**(1/3)", "[mass]^1/3 [length]^-1/3 [time]^-2/3"),
        ("E**(-1000)*E**1000", "dimensionless"),  # at the exponent limit
    ],
)
def test_long_but_legal_expressions_are_answered(capsys, expr, residual):
    code, out, err = run_pidim(capsys, ["check", expr, "E=Pa"])
    assert err == ""
    assert out.splitlines()[0].endswith(residual)
    assert code == (0 if residual == "dimensionless" else 1)


# ------------------------------------------------------------------ pidim API


@pytest.mark.parametrize(
    "product, culprit",
    [
        ("E**(1/0)", "division by zero"),
        (sympy.Symbol("E", positive=True) ** sympy.nan, "non-finite"),
        (sympy.Pow(sympy.Symbol("E", positive=True), sympy.oo, evaluate=False), "not finite"),
        ({"E": NAN}, "exponent of E"),
        ({"E": INF, "w": 1}, "exponent of E"),
        (DEEP, "too long"),
        ("E*" + "-" * 990 + "1", "too complex"),  # within the length limit, 990 deep
        ("E**" * 300 + "1", "is not a number"),  # a symbol in the exponent, shortened
    ],
)
def test_residual_dimension_refuses_non_finite_and_oversized(product, culprit):
    with pytest.raises(ExpressionError, match=culprit) as e:
        pidim.residual_dimension(product, PAPER)
    one_line(e)


def test_pigroup_refuses_non_finite_exponent():
    with pytest.raises(PidimError, match="exponent of 'E'") as e:
        pidim.PiGroup({"E": INF}, PAPER)
    one_line(e)


@pytest.mark.parametrize("limit", [0, -1, 2.5, True])
def test_repeating_sets_limit_must_be_positive_integer(limit):
    with pytest.raises(PidimError, match="limit") as e:
        pidim.repeating_sets(PAPER, limit=limit)
    one_line(e)
    assert len(pidim.repeating_sets(PAPER, limit=np.int64(2))) == 2


@pytest.mark.parametrize(
    "unit, culprit",
    [
        ("m**nan", r"m\*\*nan"),
        ("m**(10**10)", "plain number"),
        ("inf m", "non-finite"),
        ("furlongs_per_blorp", "furlongs_per_blorp"),
        ("m" * 300, "at most 200"),
    ],
)
def test_variable_unit_errors_name_the_unit(unit, culprit):
    with pytest.raises(VariableError, match=culprit) as e:
        pidim.Variable("x", unit)
    one_line(e)


def test_variable_spec_without_unit():
    with pytest.raises(VariableError, match="'E=' has no unit") as e:
        pidim.parse_variable_spec("E=")
    one_line(e)
    assert pidim.parse_variable_spec("E=1").is_dimensionless  # the stated way to say it


def test_to_rational_refuses_nan():
    with pytest.raises(ValueError, match="not a finite number"):
        pidim.to_rational(NAN)


def test_evaluate_missing_column_names_it():
    g = pidim.pi_groups(PAPER)[0]
    df = pd.DataFrame({"E": [1e9, 2e9], "w": [1e-3, 2e-3]})
    with pytest.raises(PidimError, match=r"no data for variable '\w+' \(data has E, w\)") as e:
        g.evaluate(df)
    one_line(e)


def test_evaluate_refuses_negative_value_under_a_root():
    g = pidim.as_group("w/(E*sqrt(A))", PAPER)
    with pytest.raises(PidimError, match=r"'A' has a negative value .* position 1") as e:
        g.evaluate({"w": 1e-3, "E": 1e9, "A": np.array([1e-6, -1e-6])})
    one_line(e)
    value = g.evaluate({"w": 1e-3, "E": 1e9, "A": 1e-6})
    assert float(value) == pytest.approx(1e-3 / (1e9 * 1e-3))


# ------------------------------------------------------------------ dem: materials and ranges


@pytest.mark.parametrize(
    "kwargs, culprit",
    [
        (dict(mu_r=INF), "mu_r = inf is not finite"),  # was accepted
        (dict(mu_r=NAN), "mu_r"),
        (dict(mu_s=INF), "mu_s = inf"),
        (dict(mu_s=-0.1), "mu_s = -0.1 is out of range"),
        (dict(mu_s="0.2"), "mu_s: expected a number"),
        (dict(c_res=1.0000001), "c_res = 1.0000001 is out of range"),
        (dict(c_res=NAN), "c_res"),
        (dict(w_jkr=INF), "w_jkr"),
        (dict(w_jkr=1.0 * dem.units.ureg.m), "w_jkr: expected a quantity in J/m^2"),
        (dict(rolling_damping=NAN), "rolling_damping"),
    ],
)
def test_interaction_fields_finite_and_in_range(kwargs, culprit):
    with pytest.raises(dem.DemInputError, match=re.escape(culprit)) as e:
        dem.Interaction(**kwargs)
    one_line(e)


@pytest.mark.parametrize(
    "args, culprit",
    [
        (("m", 0.0, 0.3, 2500.0), r"youngs_modulus \[Pa\] = 0.0 is out of range"),
        (("m", INF, 0.3, 2500.0), r"youngs_modulus \[Pa\] = inf is not finite"),
        (("m", 1e8, 0.3, NAN), r"density \[kg/m\^3\] = nan"),
        (("m", 1e8, 0.3, -1.0), r"density \[kg/m\^3\] = -1.0 is out of range"),
        (("m", 1e8, -1.0, 2500.0), "poisson_ratio = -1.0 is out of range"),
        (("m", 1e8, NAN, 2500.0), "poisson_ratio"),
        (("m", 1e8, 0.3, 2500 * dem.units.ureg.Pa), "density: expected a quantity in kg/m"),
        (("", 1e8, 0.3, 2500.0), "Material.name"),
    ],
)
def test_material_fields_finite_and_in_range(args, culprit):
    with pytest.raises(dem.DemInputError, match=culprit) as e:
        dem.Material(*args)
    one_line(e)


@pytest.mark.parametrize(
    "make, culprit",
    [
        (lambda: dem.MaterialSet([]), "empty"),
        (lambda: dem.MaterialSet(["m"]), r"materials\[0\] = 'm' is not a dem.Material"),
        (
            lambda: dem.MaterialSet([material()], {"mm": dem.Interaction()}),
            "pair of material names",
        ),
    ],
)
def test_material_set_structure(make, culprit):
    with pytest.raises(dem.DemInputError, match=culprit) as e:
        make()
    one_line(e)


def test_check_range_refuses_inf_unless_asked():
    with pytest.raises(dem.DemInputError, match="x = inf is not finite"):
        check_range(INF, "x", 0.0)
    with pytest.raises(dem.DemInputError, match="x = -inf is not finite"):
        check_range(-INF, "x")
    with pytest.raises(dem.DemInputError, match="x = 'a' is not a number"):
        check_range("a", "x", 0.0)
    assert check_range(INF, "x", 0.0, finite=False) == INF
    with pytest.raises(dem.DemInputError, match="x = nan is out of range"):
        check_range(NAN, "x", 0.0, finite=False)


def test_time_step_names_the_cli_flag_too():
    with pytest.raises(dem.DemInputError, match=r"pass force=True \(CLI: --force\)") as e:
        dem.time_step(1.5, R, material())
    one_line(e)
    with pytest.raises(dem.DemInputError, match="dt_fraction"):
        dem.time_step(NAN, R, material())
    with pytest.raises(dem.DemInputError, match=r"r_min \[m\] = inf"):
        dem.rayleigh_time(INF, material())


# ------------------------------------------------------------------ dem: particles


@pytest.mark.parametrize(
    "kwargs, culprit",
    [
        (dict(r=[R, NAN]), r"r\[1\] = nan"),
        (dict(r=[R, 0.0]), r"r\[1\] = 0.0 is out of range: radii must be > 0"),
        (dict(x=[[0, 0, 0], [1e-3, 0, NAN]]), r"x\[1\] = \[0.001, 0.0, nan\] \[m\] is not finite"),
        (dict(v=[[0, 0, 0], [INF, 0, 0]]), r"v\[1\] = \[inf, 0.0, 0.0\] \[m/s\]"),
        (dict(w=[[NAN, 0, 0], [0, 0, 0]]), r"w\[0\]"),
        (dict(mat=1), r"material id 1 \(at index 0\) is out of range: allowed 0 <= id <= 0"),
        (dict(mat=-1), "material id -1"),  # was: silently the last
        (dict(mat=0.5), r"mat\[0\] = 0.5 is not an integer"),
        (dict(x=[[0, 0], [1, 1]]), "x has shape"),
        (dict(r=[R, R, R]), "r has shape"),
    ],
)
def test_particles_spheres_name_the_array_and_index(kwargs, culprit):
    ms = materials()
    args = dict(x=[[0, 0, 0], [1e-3, 0, 0]], r=[R, R], mat=0, v=None, w=None)
    args.update(kwargs)
    with pytest.raises(dem.DemInputError, match=culprit) as e:
        dem.Particles.spheres(args["x"], args["r"], args["mat"], ms, v=args["v"], w=args["w"])
    one_line(e)


def raw_particles(n=2, **override):
    """Particles built directly (bypassing Particles.spheres), as a checkpoint or a user
    might, so that only the Simulation's own checks stand between them and the kernels."""
    p = dem.Particles.spheres([[i * 3 * R, 0, 0] for i in range(n)], [R] * n, 0, materials())
    for name, value in override.items():
        setattr(p, name, np.asarray(value, dtype=getattr(p, name).dtype))
    return p


def sim(p=None, **kw):
    ms = materials()
    args = dict(dt=dem.time_step(0.05, R, material()), domain=BOX, gravity=(0, 0, -9.81))
    args.update(kw)
    return dem.Simulation(
        raw_particles() if p is None else p, ms, args.pop("dt"), args.pop("domain"), **args
    )


@pytest.mark.parametrize(
    "make, culprit",
    [
        # non-finite state: was an InstabilityError blaming the time step
        (lambda: sim(raw_particles(v=[[0, 0, 0], [NAN, 0, 0]])), r"v\[1\] = \[nan, 0.0, 0.0\]"),
        (lambda: sim(raw_particles(x=[[0, 0, 0], [0, INF, 0]])), r"x\[1\]"),
        (lambda: sim(raw_particles(r=[R, NAN])), r"r\[1\] = nan"),
        (lambda: sim(raw_particles(m=[0.0, 1.0])), r"m\[0\] = 0.0 is out of range"),
        (lambda: sim(gravity=(0, 0, NAN)), r"gravity = \[0.0, 0.0, nan\] \[m/s\^2\] is not finite"),
        (lambda: sim(gravity=(0, -9.81)), "gravity must be a 3-vector"),
        # material id: was a bare IndexError
        (lambda: sim(raw_particles(mat=[0, 3])), r"material id 3 \(at index 1\) is out of range"),
        # time step and domain
        (lambda: sim(dt=0.0), r"dt = 0.0 \[s\] is out of range"),
        (lambda: sim(dt=-1e-9), r"dt = -1e-09"),
        (lambda: sim(dt=NAN), "dt = nan"),
        (lambda: sim(dt=INF), "dt = inf"),
        (lambda: sim(dt=1e-9 * dem.units.ureg.m), "dt: expected a quantity in s"),
        (lambda: sim(domain=((0, 0, 0), (1e-3, 0, 1e-3))), r"hi > lo .*axis 1"),
        (lambda: sim(domain=((0, 0, 0), (1e-3, INF, 1e-3))), "domain hi"),
        (lambda: sim(domain=(0, 1)), "domain lo must be a 3-vector"),
        (lambda: sim(max_overlap=0.0), "max_overlap = 0.0 is out of range"),
        (lambda: sim(max_overlap=NAN), "max_overlap"),
        (lambda: sim(skin=-1e-6), r"skin \[m\] = -1e-06"),
        (lambda: sim(energy_guard=INF), "energy_guard = inf"),
        (lambda: sim(walls=["floor"]), r"walls\[0\] = 'floor' is not a dem wall"),
        (lambda: sim(model="hertz"), "model must be a dem.ContactModel"),
    ],
)
def test_simulation_inputs_are_validated_at_construction(make, culprit):
    with pytest.raises(dem.DemInputError, match=culprit) as e:
        make()
    one_line(e)


def test_coincident_particles_are_named():
    p = raw_particles(3, x=[[0, 0, 0], [3 * R, 0, 0], [3 * R, 0, 1e-13]])
    with pytest.raises(
        dem.DemInputError, match="particles 1 and 2 are coincident at the start.*separate them"
    ) as e:
        sim(p)
    one_line(e)


def test_initial_overlap_beyond_the_guard_is_named():
    p = raw_particles(2, x=[[0, 0, 0], [1.8 * R, 0, 0]])
    with pytest.raises(
        dem.DemInputError,
        match=r"particles 0 and 1 overlap by 0.2 of the smaller radius at the "
        r"start, beyond max_overlap = 0.05",
    ) as e:
        sim(p)
    one_line(e)
    # within the guard it is a legitimate start
    s = sim(raw_particles(2, x=[[0, 0, 0], [1.99 * R, 0, 0]]))
    assert s.p.n == 2
    assert sim(raw_particles(2, x=[[0, 0, 0], [1.8 * R, 0, 0]]), max_overlap=0.5).p.n == 2


def test_particle_outside_the_domain_is_named():
    p = raw_particles(2, x=[[0, 0, 0], [1.0, 0, 0]])  # 1 m: metres for millimetres
    with pytest.raises(dem.DemInputError, match="particle 1 at .* is outside the domain") as e:
        sim(p)
    one_line(e)


def test_huge_domain_names_the_cell_grid():
    # was: an error quoting a negative cell count (int64 overflow)
    with pytest.raises(dem.DemInputError) as e:
        sim(domain=((-1000.0,) * 3, (1000.0,) * 3))
    msg = one_line(e)
    assert "domain 2e+03 x 2e+03 x 2e+03 m is too large for the neighbour grid" in msg
    assert "cells of 0.00011 m" in msg and "largest radius 5e-05 m" in msg
    assert "shrink the domain" in msg
    counts = [float(t) for t in msg.split("= ")[1].split(" cells")[0].split()]
    assert counts and all(c > 0 for c in counts)


def test_add_refuses_bad_particles_and_keeps_the_state():
    s = sim()
    ms = s.materials
    bad = [
        (dem.Particles.spheres([[0, 0, 1e-13]], [R], 0, ms), "coincident on insertion"),
        (dem.Particles.spheres([[0, 0, 1.5 * R]], [R], 0, ms), "overlap by 0.5"),
        (dem.Particles.spheres([[0, 0, 5e-3]], [R], 0, ms), "outside the domain"),
        (raw_particles(1, v=[[0, NAN, 0]]), r"v\[0\]"),
        (raw_particles(1, mat=[7]), "material id 7"),
    ]
    for p, culprit in bad:
        with pytest.raises(dem.DemInputError, match=culprit) as e:
            s.add(p)
        one_line(e)
        assert s.p.n == 2 and s._whist.shape[0] == 2
    s.add(dem.Particles.spheres([[0, 3 * R, 0]], [R], 0, ms))  # a legitimate insertion
    assert s.p.n == 3 and s.p.ids.tolist() == [0, 1, 2]


# ------------------------------------------------------------------ dem: walls


@pytest.mark.parametrize(
    "make, culprit",
    [
        (
            lambda: dem.Disc((0, 0, 0), -1e-3, "m"),
            r"Disc.radius = -0.001 must be a finite number > 0",
        ),
        (lambda: dem.Disc((0, 0, 0), INF, "m"), "Disc.radius = inf"),
        (lambda: dem.Cylinder((0, 0, 0), 1e-3, 0.0, "m"), "Cylinder.height = 0.0"),
        (lambda: dem.Cone((0, 0, 0), 1e-3, 2e-3, 0.0, "m"), "Cone.height = 0.0"),
        (lambda: dem.Cone((0, 0, 0), 1e-3, NAN, 1e-3, "m"), "Cone.top_radius = nan"),
        (lambda: dem.Cone((0, 0, 0), 0.0, 0.0, 1e-3, "m"), "not both 0"),
        (lambda: dem.Plane((0, 0, 0), (0, 0, 0), "m"), "Plane.normal must be a finite non-zero"),
        (lambda: dem.Plane((0, NAN, 0), (0, 0, 1), "m"), "Plane.point must be a finite 3-vector"),
        (lambda: dem.Disc((0, 0, 0), 1e-3, "m", axis=(0, INF, 0)), "Disc.axis"),
        (lambda: dem.Plane((0, 0, 0), (0, 0, 1), None), "Plane.material"),
        (lambda: dem.walls.wall_from_dict({"type": "Sphere"}), "wall type 'Sphere' is unknown"),
    ],
)
def test_walls_validated_at_construction(make, culprit):
    with pytest.raises(dem.DemInputError, match=culprit) as e:
        make()
    one_line(e)


def test_inverted_cone_is_legitimate():
    cone = dem.Cone((0, 0, 0), 1e-3, 0.2e-3, 1e-3, "m")  # narrower at the top: a valid shell
    assert cone.segment() == (0.0, 1e-3, 1e-3, 0.2e-3)


# ------------------------------------------------------------------ dem CLI (timestep)


@pytest.mark.parametrize(
    "argv, culprit",
    [
        (["timestep", "--dt-fraction", "1.5"], "--force"),
        (["timestep", "--poisson-ratio", "0.5"], "poisson_ratio = 0.5"),
        (["timestep", "--r-min", "-1"], "r_min"),
        (["timestep", "--e-scale", "0"], "youngs_modulus"),
    ],
)
def test_dem_timestep_cli_bad_input(capsys, argv, culprit):
    from dem.cli import main as dem_main

    code = dem_main(argv)
    out, err = capsys.readouterr()
    assert code == 2
    assert_one_line_error(code, err, culprit)


def test_dem_timestep_cli_subprocess_names_the_flag():
    res = subprocess.run(
        [sys.executable, "-m", "dem.cli", "timestep", "--dt-fraction", "2"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 2
    assert_one_line_error(res.returncode, res.stderr, "--force")


# ------------------------------------------------------------------ dem CLI (run)
# each of these is refused before any step runs (no kernel compiles), and leaves no folder


@pytest.mark.parametrize(
    "argv, culprit",
    [
        (["--scale", "inf"], "--scale: 'inf' is not finite"),
        (["--scale", "nan"], "--scale: 'nan' is not finite"),
        (["--mu-r", "inf"], "--mu-r: 'inf' is not finite"),
        (["--w-jkr=-1e-3"], "w_jkr [J/m^2] = -0.001 is out of range"),
        (["--quick", "--scale", "-1"], "scale = -1.0 is out of range"),
        (["--quick", "--coarse-graining", "0.5"], "coarse_graining = 0.5 is out of range"),
        (["--seed", "1.5"], "--seed: '1.5' is not a int"),
        (["--set", "mu_r=inf"], "--set mu_r: 'inf' is not finite"),
        (["--set", "mu_r=0.1", "--mu-r", "0.2"], "give it once"),
        (["--set", "chunk=0"], "chunk = 0 must be >= 1"),
        (["--set", "max_time=-1"], "max_time [s] = -1.0 is out of range"),
        (["--set", "growth_tol=0"], "growth_tol = 0.0 is out of range"),
        (["--cohesion", "glue"], "--cohesion: invalid choice: 'glue'"),
        (["--rolling", "sticky"], "--rolling: invalid choice: 'sticky'"),
        (["--e-scale", "2"], "e_scale = 2.0 is out of range"),
        (["--settle-speed", "0"], "settle_speed [m/s] = 0.0 is out of range"),
        (["--material", "Unobtainium"], "Unobtainium"),
    ],
)
def test_dem_run_cli_bad_input(capsys, tmp_path, argv, culprit):
    from dem.cli import main as dem_main

    out = tmp_path / "run"
    code = dem_main(["run", "bulk-density", "--out", str(out), "--no-progress", *argv])
    _, err = capsys.readouterr()
    assert code == 2
    assert_one_line_error(code, err, culprit)
    assert not out.exists()


def test_dem_run_cli_subprocess_has_no_traceback(tmp_path):
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "dem.cli",
            "run",
            "repose",
            "--scale",
            "inf",
            "--out",
            str(tmp_path / "r"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 2
    assert_one_line_error(res.returncode, res.stderr, "--scale")


def test_dem_usage_errors_are_one_line(capsys):
    from dem.cli import main as dem_main

    code = dem_main(["run"])
    _, err = capsys.readouterr()
    assert_one_line_error(code, err, "scene")
