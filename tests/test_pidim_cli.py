"""The pidim command line via ``main([...])``."""

import pytest

from pidim.cli import main

PAPER_ARGS = ["E=Pa", "w=J/m^2", "rho=kg/m^3", "A=m^2", "rho_s=kg/m^3", "g=m/s^2"]


def run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_groups_default(capsys):
    code, out, err = run(capsys, ["groups", *PAPER_ARGS])
    assert code == 0 and err == ""
    assert "6 variables, rank 3: 3 Π groups" in out
    assert "repeating: A, E, g" in out
    assert "w/(sqrt(A)*E)" in out and "w^1 A^-1/2 E^-1" in out


def test_groups_repeating_and_integer(capsys):
    code, out, _ = run(capsys, ["groups", *PAPER_ARGS, "--repeating", "E,rho,A", "--integer"])
    assert code == 0
    assert "repeating: A, E, rho" in out
    assert "rho_s/rho" in out and "w^2 A^-1 E^-2" in out


def test_groups_all(capsys):
    code, out, _ = run(capsys, ["groups", *PAPER_ARGS, "--all"])
    assert code == 0
    assert "15 valid repeating sets" in out
    assert "[15] repeating:" in out and "[16]" not in out


def test_check_not_dimensionless_exit_1(capsys):
    code, out, err = run(capsys, ["check", "E**(-5/2)*w*rho*(A*rho)**(-1/2)*rho_s", *PAPER_ARGS])
    assert code == 1
    assert "[length]^-3 [time]^3" in out


def test_check_dimensionless_exit_0(capsys):
    code, out, _ = run(capsys, ["check", "E*A^(1/2)/w", *PAPER_ARGS])
    assert code == 0 and "dimensionless" in out


@pytest.mark.parametrize(
    "argv, culprit",
    [
        (["groups", "E=furlongs_per_blorp", "w=J/m^2"], "furlongs_per_blorp"),
        (["groups", "E", "w=J/m^2"], "'E'"),
        (["groups", "=Pa"], "'=Pa'"),
        (["groups", *PAPER_ARGS, "--repeating", "E,rho,rho_s"], "rho_s"),
        (["groups", *PAPER_ARGS, "--repeating", "E,rho"], "does not span"),
        (["groups", *PAPER_ARGS, "--repeating", "E,rho,zz"], "zz"),
        (["check", "E*zeta", *PAPER_ARGS], "zeta"),
        (["check", "E*(", *PAPER_ARGS], "malformed"),
        (["groups"], "no variables"),
        ([], "command"),
        (["frobnicate"], "frobnicate"),
    ],
)
def test_bad_input_exit_2_one_line(capsys, argv, culprit):
    code, out, err = run(capsys, argv)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("pidim: error:")
    assert culprit in err
    assert "Traceback" not in err


def test_paper(capsys):
    code, out, err = run(capsys, ["paper"])
    assert code == 0 and err == ""
    assert "Pi_rho_s" in out and "[length]^-3 [time]^3" in out
    assert "[length]^1/2 [time]^-3/2" in out
    assert "Consistent dimensionless set" in out
    code2, out2, _ = run(capsys, ["groups", "--paper"])
    assert code2 == 0 and out2 == out


def test_matrix(capsys):
    code, out, _ = run(capsys, ["matrix", "E=Pa", "w=J/m^2", "rho=kg/m^3"])
    assert code == 0 and "[mass]" in out and "rank 3" in out


def test_help_returns_zero(capsys):
    assert main(["--help"]) == 0
    assert "groups" in capsys.readouterr().out
