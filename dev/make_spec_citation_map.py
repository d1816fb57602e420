# ruff: noqa: E501  (a throwaway script of the citation map; deleted with dev/)
"""Write /tmp/spec_map.txt: every SPEC / outside-repository citation in the repository, found
by content (line numbers are recomputed on each run: other helpers are moving code)."""
import re
import subprocess
from pathlib import Path

ROOT = Path("/work/main")
SECTION = {  # SPEC section -> docs/physics.md heading
    "1": "The calibration route", "2": "Contact model", "3": "Time step and scaling",
    "4": "Powders and their data", "5": "The virtual experiments", "6": "Dimensional analysis",
    "7": "What the project asks beyond the paper", "8": "Measured facts about this engine",
}
# specific rewrites first (exact substrings), then generic patterns
EXACT = [
    ("are in ``shared/SPEC.md``.", "are in ``docs/physics.md``."),
    ("(``shared/SPEC.md`` section 2 states the", '(``docs/physics.md``, "Contact model", states the'),
    ("(``shared/SPEC.md`` section 2).", '(``docs/physics.md``, "Contact model").'),
    ("interaction coefficients and the mixing rules (SPEC section 2).",
     'coefficients and mixing rules (docs/physics.md, "Effective properties").'),
    ("Particle size distributions: number-based log-normal with caps (SPEC section 4).",
     'Number-based log-normal size distributions with caps (docs/physics.md, '
     '"Powders and their data").'),
    ("virtual experiment (SPEC section 5; paper section 3.2).",
     'virtual experiment (paper 3.2; docs/physics.md, "The virtual experiments").'),
    ("(paper Tables 1-5, SPEC section 4)", "(paper Tables 1-5, docs/physics.md)"),
    ("(SPEC.md, Table 5)", "(Table 5; docs/physics.md)"),
    ("beta of the restitution (SPEC section 2)",
     'beta of the restitution (docs/physics.md, "Normal and tangential damping")'),
    ("SPEC section 4 / Table 5 as printed", 'docs/physics.md ("Powders and their data") / Table 5 '
     'as printed'),
    ("listed in the project's specification. SI units throughout. This page states the conventions",
     "listed in [Physics, data and the paper's corrections](physics.md). SI units throughout. "
     "This page states the conventions"),
    ("(`shared/seed/girnth2024-dimensionless-dem.txt`)",
     "(Girnth et al. 2024, Progress in Additive Manufacturing, CC BY 4.0; see `docs/physics.md`)"),
    ('(``shared/seed/girnth2024-dimensionless-dem.txt``)',
     '(Progress in Additive Manufacturing, CC BY 4.0; see ``docs/physics.md``)'),
]
GENERIC = re.compile(r"SPEC(?:\.md)? (?:section|§) ?(\d)")


def rewrite(line):
    for a, b in EXACT:
        if a in line:
            return line.replace(a, b)
    if GENERIC.search(line):
        return GENERIC.sub(lambda m: f'docs/physics.md, "{SECTION[m.group(1)]}"', line)
    return None


def wrap(line, py):
    """Split a too-long line at spaces (<= 100 characters), continuing comments as comments."""
    if not py or len(line) <= 100:
        return [line]
    indent = re.match(r"\s*(#:? |# )?", line).group(0)
    cont = re.match(r"\s*", line).group(0) + ("# " if indent.strip().startswith("#") else "")
    out, rest = [], line
    while len(rest) > 100:
        cuts = [k for k in range(len(cont) + 1, 101) if rest[k] == " "
                and rest[:k].count('"') % 2 == 0]
        if not cuts:
            break
        cut = cuts[-1]
        out.append(rest[:cut])
        rest = cont + rest[cut + 1:]
    return out + [rest]


files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT,
                       capture_output=True, text=True).stdout.split()
files = [f for f in files if f.endswith((".py", ".md", ".toml", ".txt", ".cfg"))
         and not f.startswith("docs/_build") and f not in ("docs/physics.md",)]
rows, problems = [], []
for f in sorted(files):
    try:
        text = (ROOT / f).read_text().splitlines()
    except (OSError, UnicodeDecodeError):
        continue
    for i, line in enumerate(text, 1):
        cites = (re.search(r"\bSPEC\b(?!_)", line) and "SPECIALISE" not in line) \
            or "shared/" in line or "project's specification" in line
        if not cites:
            continue
        new = rewrite(line)
        if new is None:
            if f != "README.md":
                problems.append(f"UNMAPPED {f}:{i}: {line}")
            continue
        parts = wrap(new, f.endswith(".py"))
        for p in parts:
            if f.endswith(".py") and len(p) > 100:
                problems.append(f"TOO LONG ({len(p)}) {f}:{i}: {p}")
        rows.append(f"{f}:{i}: {line} -> " + "\\n".join(parts))

HEAD = """# SPEC citations -> docs/physics.md. One line per citation, WHOLE-LINE replacements:
#   file:line: <old line, verbatim> -> <new line>
# "\\n" in a new line means: split the line there (Python lines kept <= 100 chars, ruff E501;
# a split docstring or comment line may want a manual reflow of the lines after it).
# Regenerate with: python3 /tmp/make_spec_map.py (finds the lines by content; other helpers
# are moving code, so the line numbers are those of the moment it ran).
# SPEC section -> docs/physics.md heading: 1 "The calibration route", 2 "Contact model",
#   3 "Time step and scaling", 4 "Powders and their data", 5 "The virtual experiments",
#   6 "Dimensional analysis", 7 "What the project asks beyond the paper",
#   8 "Measured facts about this engine".
# Already applied by me (a file I own): README.md now points to docs/physics.md.
# Not touched: tests/test_powders.py's SPEC_T5 is an identifier, not a citation (could become
#   TABLE5 if its owner wishes).
"""
TAIL = """# datasets/README.md and datasets/make_tables.py are not SPEC citations but point to the
# paper's text outside the repository (../shared/seed/); the published paper is cited instead.
# Anchors for finer citations ({ref}`label` inside docs/, the heading text elsewhere):
#   physics-route, physics-contact, physics-effective "Effective properties",
#   physics-hertz "Hertz normal force", physics-damping "Normal and tangential damping",
#   physics-tangential "Mindlin tangential force and the Coulomb limit", physics-jkr "JKR cohesion",
#   physics-rolling "Rolling friction", physics-walls "Walls and what a scene compiles",
#   physics-timestep, physics-powders, physics-psd "Size distribution and reference particle",
#   physics-peek "A target the data cannot reach", physics-experiments, physics-groups,
#   physics-beyond, physics-measured, physics-corrections "The corrections at a glance".
# Equation labels ({eq}`label`): eq-effective-radius-mass, eq-effective-moduli, eq-hertz,
#   eq-tangent-stiffness, eq-tsuji, eq-mindlin, eq-coulomb, eq-jkr, eq-jkr-break, eq-jkr-pulloff,
#   eq-rolling-cdt, eq-rayleigh, eq-reference-particle, eq-relevance, eq-paper-groups,
#   eq-paper-k, eq-paper-fit, eq-consistent-groups.
"""
body = HEAD + "\n".join(rows) + "\n" + "".join(f"# {p}\n" for p in problems) + TAIL
Path("/tmp/spec_map.txt").write_text(body)
print(body)
