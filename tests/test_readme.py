"""The README's test command is the one CI runs, and the README names only what exists."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text()
    command = [line for line in README.splitlines() if "pytest" in line and "pip install" in line]
    assert len(command) == 1
    assert command[0].strip() in ci.splitlines()


def test_readme_paths_exist_in_the_repository():
    """Every path the README quotes is in the repository (nothing outside it, such as a
    specification kept beside the checkout); a bare ``name.py`` is a script in
    ``benchmarks/``."""
    quoted = set(re.findall(r"`([^`\s]+)`", README))
    paths = [q for q in quoted if "/" in q and not q.startswith(("-", "<"))]
    scripts = [q for q in quoted if re.fullmatch(r"[\w-]+\.py", q)]
    assert paths and scripts
    missing = [p for p in paths if ".." in Path(p).parts or not (ROOT / p).exists()]
    missing += [s for s in scripts if not (ROOT / "benchmarks" / s).is_file()]
    assert not missing, f"README names what the repository lacks: {missing}"


def test_every_benchmark_is_in_the_readme():
    listed = set(re.findall(r"`([\w-]+\.py)`", README))
    scripts = {p.name for p in (ROOT / "benchmarks").glob("*.py")}
    assert scripts <= listed, f"benchmarks missing from the README: {sorted(scripts - listed)}"
