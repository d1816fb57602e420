"""The README's test command is the one CI runs."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    command = [line for line in readme.splitlines() if "pytest" in line and "pip install" in line]
    assert len(command) == 1
    assert command[0].strip() in ci.splitlines()
