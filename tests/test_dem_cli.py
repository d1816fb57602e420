"""The ``dem`` command line."""

from dem.cli import main


def test_models_lists_every_slot(capsys):
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    for word in ("hertz", "tsuji", "mindlin", "jkr", "cdt", "relative", "epsd"):
        assert word in out


def test_timestep_prints_rayleigh_time(capsys):
    assert main(["timestep"]) == 0
    assert "3.2859e-07 s" in capsys.readouterr().out


def test_bad_input_is_one_line_error(capsys):
    assert main(["timestep", "--dt-fraction", "1.5"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dem: error: dt_fraction") and err.count("\n") == 1
