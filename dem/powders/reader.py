"""A unit-checked CSV reader: headers carry units, cells come back as SI floats.

:func:`read_table` reads one file against a schema (:mod:`dem.powders.schema`): every column
of the schema must be there with a unit of the expected dimension (pint parses it), a numeric
cell is converted to SI and range-checked with :func:`dem.units.check_range`. Any failure is a
:class:`PowderDataError` naming the file, the line, the column and the expected unit or range.
"""

import csv
from collections.abc import Iterable, Mapping
from pathlib import Path

import pint

from ..errors import DemInputError
from ..units import check_range, range_text, ureg
from .errors import PowderDataError
from .schema import ColumnSpec

# pint counts angles (and percent) as dimensionless: an angle column is told apart by its unit.
_ANGLE_UNITS = {"degree", "radian", "arcminute", "arcsecond", "turn", "gradian"}

Row = dict[str, float | str | int | None]


def split_header(h: str) -> tuple[str, str | None]:
    """``"E_real [Pa]"`` -> ``("E_real", "Pa")``; ``"powder"`` -> ``("powder", None)``."""
    h = h.strip()
    if h.endswith("]") and "[" in h:
        name, unit = h[:-1].split("[", 1)
        return name.strip(), unit.strip()
    return h, None


def parse_unit(text: str) -> pint.Unit:
    """pint unit for a header's bracket text; ``-``, ``1`` or empty mean dimensionless."""
    if text in ("-", "1", ""):
        return ureg.dimensionless
    return ureg.parse_units(text)


def _allowed(name, rng, si):
    return range_text(name, *rng) + (f" [{si}]" if si not in ("", "-") else "")


def _column_factor(fname, path, name, expected, si, unit_text):
    """Factor from the header's unit to ``si``, after checking the header's dimension."""
    if unit_text is None:
        raise PowderDataError(
            f"{fname}: column {name!r} has no unit; expected '{name} [{expected}]' (file {path})"
        )
    try:
        unit = parse_unit(unit_text)
    except (
        pint.errors.UndefinedUnitError,
        pint.errors.DefinitionSyntaxError,
        AttributeError,
        TypeError,
        ValueError,
    ) as exc:
        raise PowderDataError(
            f"{fname}: column {name!r}: cannot parse unit [{unit_text}] ({exc}); expected "
            f"[{expected}] (file {path})"
        ) from None
    exp = parse_unit(expected)
    ok = unit.dimensionality == exp.dimensionality
    if ok and exp.dimensionality == ureg.dimensionless.dimensionality:
        ok = (expected == "deg") == (str(unit) in _ANGLE_UNITS)
    if not ok:
        raise PowderDataError(
            f"{fname}: column {name!r} has unit [{unit_text}] ({unit.dimensionality}); "
            f"expected [{expected}] ({exp.dimensionality}) (file {path})"
        )
    return float(ureg.Quantity(1.0, unit).to(parse_unit(si)).magnitude)


def read_table(
    path: Path, schema: Mapping[str, ColumnSpec], optional: Iterable[str] = ()
) -> list[Row]:
    """Rows of one CSV as dicts of bare column name -> SI float (text columns: str, or None
    where empty and allowed), each with its file line number under ``"_line"``.

    ``schema`` maps a header (``"E_real [Pa]"``) to its spec; ``optional`` names the bare
    columns whose cells may be empty (read as None). Columns not in the schema are ignored.
    """
    path = Path(path)
    fname = path.name
    if not path.is_file():
        raise PowderDataError(f"{path}: powder data file not found")
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        try:
            header = next(reader)
        except StopIteration:
            raise PowderDataError(f"{path}: file is empty (expected a header row)") from None
        rows = [r for r in reader if any(c.strip() for c in r)]

    found = {}  # bare name -> (index, unit text)
    for i, h in enumerate(header):
        name, unit = split_header(h)
        found[name] = (i, unit)
    # bare name -> (index, None) for text, (index, factor to SI, range, SI unit) for numbers
    conv = {}
    for col, spec in schema.items():
        name, _ = split_header(col)
        if spec is None:
            if name not in found:
                raise PowderDataError(f"{fname}: missing column {name!r} (file {path})")
            conv[name] = (found[name][0], None)
            continue
        expected, si, rng = spec
        if name not in found:
            raise PowderDataError(
                f"{fname}: missing column {name!r}; expected a header '{name} [{expected}]' "
                f"(file {path})"
            )
        idx, unit_text = found[name]
        factor = _column_factor(fname, path, name, expected, si, unit_text)
        conv[name] = (idx, factor, rng, si, unit_text)

    opt = set(optional)
    out = []
    for ln, r in enumerate(rows, start=2):
        d: Row = {}
        label = r[0] if r else "?"
        for name, spec in conv.items():
            idx = spec[0]
            cell = r[idx].strip() if idx < len(r) else ""
            if spec[1] is None:
                d[name] = cell or None
                if cell == "" and name not in opt:
                    raise PowderDataError(
                        f"{fname} line {ln}: column {name!r} is empty (file {path})"
                    )
                continue
            _, factor, rng, si, unit_text = spec
            if cell == "":
                if name in opt:
                    d[name] = None
                    continue
                raise PowderDataError(
                    f"{fname} line {ln} ({label}): column {name!r} is "
                    f"empty; allowed {_allowed(name, rng, si)} "
                    f"(file {path})"
                )
            try:
                v = float(cell) * factor
            except ValueError:
                raise PowderDataError(
                    f"{fname} line {ln} ({label}): column {name!r}: "
                    f"{cell!r} is not a number (file {path})"
                ) from None
            try:
                check_range(v, name, *rng)
            except DemInputError as exc:
                raise PowderDataError(
                    f"{fname} line {ln} ({label}): column {name!r} = {cell} [{unit_text}]: "
                    f"{exc}{f' [{si}]' if si not in ('', '-') else ''} (file {path})"
                ) from None
            d[name] = v
        d["_line"] = ln
        out.append(d)
    return out
