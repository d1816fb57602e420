"""The ``dem`` command line: models, the time step against the paper's Table 5 and eq. 22, and
``dem run <scene>`` built from the scene's config fields."""

import argparse
import math
import re
from dataclasses import fields

import pytest

from dem.cli import build_parser, main, scene_options
from dem.models import keywords
from dem.scenes import QUICK, SCENES, powder_spec
from dem.scenes.config import settings_of

# the paper's AlSi10Mg (Table 5; docs/physics.md): E_real, nu, solid density, c_low, and the
# Rayleigh
# time at E_real that Table 5 prints (3 significant digits)
E_REAL, NU, RHO, C_LOW, T_R_TABLE5 = 75e9, 0.33, 2670.0, 20e-6, 1.04e-8


def test_models_lists_every_slot(capsys):
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    for word in ("hertz", "tsuji", "mindlin", "jkr", "cdt", "relative", "epsd"):
        assert word in out


def _printed(out, label):
    return float(re.search(label + r" = ([0-9.e+-]+) s", out).group(1))


def test_timestep_is_the_rayleigh_time_of_table_5(capsys):
    """Default: AlSi10Mg from the shipped tables at E_sim = 1e-3 E_real, f = 0.4. Eq. 22 by
    hand, T_r = pi r_min sqrt(rho / G) / (0.163 nu + 0.8766) with G = E / (2 (1 + nu)), and
    Table 5's T_r at E_real scaled by sqrt(E_real / E_sim) (T_r ~ E^-1/2)."""
    assert main(["timestep"]) == 0
    out = capsys.readouterr().out
    t_r, dt = _printed(out, "Rayleigh time T_r"), _printed(out, r"time step f T_r = 0.4 x T_r")
    e_sim = 1e-3 * E_REAL
    g = e_sim / (2 * (1 + NU))
    eq22 = math.pi * (C_LOW / 2) * math.sqrt(RHO / g) / (0.163 * NU + 0.8766)
    assert t_r == pytest.approx(eq22, rel=1e-4)  # printed to 5 digits
    assert t_r == pytest.approx(T_R_TABLE5 * math.sqrt(1e3), rel=5e-3)  # Table 5's 3 digits
    assert dt == pytest.approx(0.4 * eq22, rel=1e-4)


def test_timestep_flags_override_the_table(capsys):
    """E x 4 halves T_r; r_min x 2 doubles it (eq. 22 is linear in r, ~ E^-1/2)."""
    main(["timestep"])
    base = _printed(capsys.readouterr().out, "Rayleigh time T_r")
    main(["timestep", "--youngs-modulus", str(4 * E_REAL), "--r-min", str(C_LOW)])
    assert _printed(capsys.readouterr().out, "Rayleigh time T_r") == pytest.approx(base, rel=1e-4)


def test_bad_input_is_one_line_error(capsys):
    assert main(["timestep", "--dt-fraction", "1.5"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dem: error: dt_fraction") and err.count("\n") == 1


# --------------------------------------------------------------------------- dem run <scene>
def _choices(parser):
    """The sub-commands of a parser by name."""
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


def _scene_parser(scene):
    return _choices(_choices(build_parser())["run"])[scene]


def test_run_offers_exactly_the_scenes():
    assert list(_choices(_choices(build_parser())["run"])) == list(SCENES)


@pytest.mark.parametrize("scene", list(SCENES))
def test_every_config_field_is_a_flag_with_its_default_and_unit(scene):
    config_cls = SCENES[scene][1]
    parser = _scene_parser(scene)
    actions = {a.dest: a for a in parser._actions}
    for f in settings_of(config_cls):
        a = actions[f.name]
        assert a.option_strings == ["--" + f.name.replace("_", "-")]
        assert a.default is None  # so that an explicit flag is told from the default
        shown = (
            f.metadata.get("none")
            if f.default is None
            else (f"{f.default:g}" if isinstance(f.default, float) else str(f.default))
        )
        assert f"(default: {shown}" in a.help, (f.name, a.help)
        if f.metadata.get("unit"):
            assert f"[{f.metadata['unit']}]" in a.help
        if f.metadata.get("slot"):
            assert list(a.choices) == keywords(f.metadata["slot"])
        if f.name in QUICK[scene]:
            assert "--quick:" in a.help
    # the powder is chosen by name from the tables, not as a field
    assert "powder" not in actions and actions["material"].default == "AlSi10Mg"
    # every field but the powder has its flag
    assert {f.name for f in fields(config_cls)} - set(actions) == {"powder"}


def test_scene_defaults_differ_where_the_configs_do(capsys):
    with pytest.raises(SystemExit):
        main(["run", "bulk-density", "--help"])
    cup = " ".join(capsys.readouterr().out.split())
    with pytest.raises(SystemExit):
        main(["run", "repose", "--help"])
    heap = " ".join(capsys.readouterr().out.split())
    # growth_window: 0.005 for the cup, the shared 0.02 for the heap
    assert "this much simulated time [s] (default: 0.005)" in cup
    assert "this much simulated time [s] (default: 0.02;" in heap
    assert "--cup-diameter" in cup and "--cup-diameter" not in heap
    assert "--table-diameter" in heap and "--table-diameter" not in cup


@pytest.mark.parametrize("scene", list(SCENES))
def test_explicit_flags_win_over_quick_and_equal_set(scene):
    """--quick fills its sizes; a flag (or --set) wins; a flag and --set of one setting give
    the same run (the same key)."""
    name, value = next(iter(QUICK[scene].items()))
    flag = "--" + name.replace("_", "-")
    args = build_parser().parse_args(["run", scene, "--quick", flag, str(2 * value)])
    given = {f.name: getattr(args, f.name) for f in settings_of(SCENES[scene][1])}
    opts = scene_options(scene, args.quick, given, args.set)
    assert opts[name] == 2 * value
    assert {k: v for k, v in opts.items() if k != name} == {
        k: v for k, v in QUICK[scene].items() if k != name
    }
    by_set = scene_options(scene, True, settings=[f"{name}={2 * value!r}"])
    scene_cls, config_cls = SCENES[scene]
    keys = {
        scene_cls(config_cls(powder=powder_spec("AlSi10Mg"), **o)).key() for o in (opts, by_set)
    }
    assert len(keys) == 1
