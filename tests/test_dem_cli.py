"""The ``dem`` command line: models, the time step against the paper's Table 5 and eq. 22, and
``dem run <scene>`` built from the scene's config fields."""

import argparse
import math
import re
from dataclasses import fields

import pytest

from dem.cli import build_parser, main, scene_options
from dem.errors import DemInputError
from dem.models import keywords
from dem.scenes import QUICK, SCENES, powder_spec
from dem.scenes.config import flag_of, settings_of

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
        # the field's name with dashes, but --np for ranks (mpiexec's word)
        dashed = "--" + f.name.replace("_", "-")
        assert a.option_strings == [flag_of(f)] == ["--np" if f.name == "ranks" else dashed]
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


# ------------------------------------------------------------- sub-model flags of the scenes
def _registered(slot):
    """The keywords the registry holds for ``slot``, read from its rows."""
    from dem.kernels.registry import ROWS

    return sorted(row.keyword for row in ROWS[slot])


@pytest.mark.parametrize("scene", list(SCENES))
@pytest.mark.parametrize("slot", ["damping", "rolling"])
def test_model_flags_list_the_registry_choices(scene, slot, capsys):
    actions = {a.dest: a for a in _scene_parser(scene)._actions}
    assert sorted(actions[slot].choices) == _registered(slot)
    with pytest.raises(SystemExit):
        main(["run", scene, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    choices = re.search(rf"--{slot} \{{([^}}]*)\}}", text).group(1).split(",")
    assert sorted(choices) == _registered(slot)
    for keyword in _registered(slot):  # each choice with its registry line
        from dem.models import REGISTRY

        assert f"{keyword}: {' '.join(REGISTRY[(slot, keyword)].doc.split())}" in text


def test_cohesion_flag_offers_every_adhesive_normal_model_with_every_load():
    from dem.kernels.registry import ROWS

    choices = {a.dest: a for a in _scene_parser("bulk-density")._actions}["cohesion"].choices
    adhesive = [r.keyword for r in ROWS["normal"] if r.adhesive]
    assert "jkr-fmin" in adhesive
    for normal in adhesive:
        for load in _registered("friction_load"):
            keyword = normal if load == "net" else f"{normal}-{load}"
            assert keyword in choices
            m = SCENES["bulk-density"][1](cohesion=keyword).contact_model()
            assert (m.normal, m.friction_load) == (normal, load)
    # the keywords of dem-inputs-1 are still there, with their meaning
    for keyword, (normal, load) in {
        "none": ("hertz", "net"),
        "jkr": ("jkr", "net"),
        "jkr-thornton": ("jkr", "thornton"),
        "jkr-overlap": ("jkr", "overlap"),
    }.items():
        m = SCENES["bulk-density"][1](cohesion=keyword).contact_model()
        assert (m.normal, m.friction_load) == (normal, load)


def _scene_of(argv):
    args = build_parser().parse_args(argv)
    scene_cls, config_cls = SCENES[args.scene]
    given = {f.name: getattr(args, f.name) for f in settings_of(config_cls)}
    opts = scene_options(args.scene, args.quick, given, args.set)
    return scene_cls(config_cls(powder=powder_spec(args.material), **opts))


@pytest.mark.parametrize("damping", ["none", "viscoelastic"])
def test_chosen_damping_reaches_the_runs_contact_model(damping):
    from dem.scenes.inputs import input_record

    default = _scene_of(["run", "bulk-density", "--quick"])
    scene = _scene_of(["run", "bulk-density", "--quick", "--damping", damping])
    assert scene.config.contact_model().damping == damping
    # the run's simulation keeps it (viscoelastic is not reduced away: eta_n0 > 0)
    sim = scene.empty_simulation((-1e-3,) * 3, (1e-3,) * 3)
    assert sim.model.damping == damping
    assert sim.model.to_dict() == scene.config.contact_model().to_dict()
    # recorded in the record's contact model, which changes the key
    record = input_record(scene.name, scene.config)
    assert record["contact_model"]["damping"] == damping and "damping" not in record
    assert scene.key() != default.key()
    assert scene.config.to_record() == default.config.to_record()  # no top-level entry
    # --set gives the same run as the flag
    assert _scene_of(["run", "bulk-density", "--quick", "--set", f"damping={damping}"]).key() == (
        scene.key()
    )


def test_default_damping_keeps_the_record_and_key():
    from dem.scenes.inputs import input_record

    default = _scene_of(["run", "repose", "--quick"])
    tsuji = _scene_of(["run", "repose", "--quick", "--damping", "tsuji"])
    assert tsuji.key() == default.key()
    assert input_record("repose", tsuji.config) == input_record("repose", default.config)
    assert "damping" not in tsuji.config.to_record()


def test_viscoelastic_matches_tsuji_at_the_reference_contact():
    """eta_n0 of each pair makes the viscoelastic dashpot equal Tsuji's at two median spheres
    at the JKR zero-load contact radius, by the kernels themselves."""
    from dem.kernels.damping import tsuji, viscoelastic
    from dem.kernels.ids import P_ESTAR

    config = SCENES["bulk-density"][1](damping="viscoelastic", w_jkr=2e-3, coarse_graining=2)
    ms = config.materials()
    pairs = ms.pairs_of([0], [1])
    table = ms.table(pairs)
    solid = ms.materials[0]
    r = config.psd.median / 2
    m_star = 4 / 3 * math.pi * r**3 * solid.density / 2
    for i, j, inter in pairs:
        prm = table[i, j]
        a0 = (9 * math.pi * inter.w_jkr * (r / 2) ** 2 / table[0, 0][P_ESTAR]) ** (1 / 3)
        tsuji_prm = SCENES["bulk-density"][1](w_jkr=2e-3, coarse_graining=2).materials()
        t = tsuji_prm.table(tsuji_prm.pairs_of([0], [1]))[i, j]
        f_t, eta_t = tsuji.py_func(0.0, 1.0, t, a0, m_star)
        f_v, _ = viscoelastic.py_func(0.0, 1.0, prm, a0, m_star)
        assert inter.eta_n0 > 0 and f_v == pytest.approx(f_t, rel=1e-12)
        # elsewhere the two differ: viscoelastic ~ a, Tsuji ~ sqrt(a)
        f_t2, _ = tsuji.py_func(0.0, 1.0, t, 4 * a0, m_star)
        f_v2, _ = viscoelastic.py_func(0.0, 1.0, prm, 4 * a0, m_star)
        assert f_v2 / f_t2 == pytest.approx(2.0, rel=1e-12)


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--damping", "glue"], ["argument --damping", "invalid choice: 'glue'"]),
        (["--cohesion", "dmt"], ["argument --cohesion", "invalid choice: 'dmt'"]),
    ],
)
def test_bad_model_choice_is_a_clear_argparse_error(argv, words, capsys):
    assert main(["run", "bulk-density", "--quick", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dem: error: ") and err.count("\n") == 1
    for word in words:
        assert word in err
    slot = argv[0][2:]
    for keyword in keywords(slot):  # the allowed values are named
        assert f"'{keyword}'" in err


def test_bad_model_by_set_names_the_slot_and_allowed_values(capsys):
    assert main(["run", "bulk-density", "--quick", "--set", "damping=glue"]) == 2
    err = capsys.readouterr().err
    assert f"damping model 'glue' is unknown; allowed: {_registered('damping')}" in err


@pytest.mark.slow
def test_quick_cup_with_viscoelastic_damping(tmp_path, capsys):
    """The quick cup of cohesionless spheres (so that the packing band below holds) with
    ``--damping viscoelastic``: the run records the damping in its contact model and key,
    and packs like a random packing of spheres in a narrow cup."""
    import json

    flags = ["run", "bulk-density", "--quick", "--mu-r", "0", "--w-jkr", "0", "--seed", "2"]
    out = tmp_path / "cup"
    assert main([*flags, "--damping", "viscoelastic", "--out", str(out), "--no-progress"]) == 0
    capsys.readouterr()
    record = json.loads((out / "result.json").read_text())
    inputs = json.loads((out / "inputs.json").read_text())
    scene = _scene_of([*flags, "--damping", "viscoelastic"])
    assert record["key"] == inputs["key"] == scene.key()
    assert record["key"] != _scene_of(flags).key()
    assert inputs["inputs"]["contact_model"]["damping"] == "viscoelastic"
    # the run's (reduced) model: Hertz without adhesion, viscoelastic kept (eta_n0 > 0)
    assert record["contact_model"]["damping"] == "viscoelastic"
    assert record["contact_model"]["rolling"] == "none"  # mu_r = 0
    assert record["status"] == "ok", record["status_reason"]
    res = record["result"]
    assert record["particles_left"] > 0 and res["struck_off"] > 0
    assert 0.45 < res["solid_fraction"] < 0.64
    rho = scene.config.powder.material.density
    assert res["bulk_density_kg_m3"] == pytest.approx(res["solid_fraction"] * rho, rel=1e-9)


def test_a_backend_whose_package_is_missing_says_how_to_install(monkeypatch, capsys):
    import dem.scenes.backend as backend

    monkeypatch.setitem(backend.BACKENDS, "lammps", "no_such_package_pidim:Backend")
    with pytest.raises(DemInputError, match=r"--backend lammps: .*install it with pip install"):
        backend.make_backend("lammps")
    assert (
        main(["run", "bulk-density", "--quick", "--backend", "lammps", "--out", "/nonexistent/x"])
        != 0
    )
    assert "install it with" in capsys.readouterr().err
