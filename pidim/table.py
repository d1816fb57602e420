"""Plain-text tables for the command line and reports."""

from __future__ import annotations

__all__ = ["format_table", "groups_table"]


def format_table(headers, rows, indent: str = "  ") -> str:
    """Left-aligned text table with a dashed rule under the header."""
    rows = [[str(c) for c in row] for row in rows]
    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(headers)]

    def line(cells):
        return (indent + "  ".join(c.ljust(w) for c, w in zip(cells, widths))).rstrip()

    out = [line(headers), line(["-" * w for w in widths])]
    out += [line(r) for r in rows]
    return "\n".join(out)


def groups_table(groups, integer: bool = False, residual: bool = False) -> str:
    """Table of Π groups: name, expression, exponents (and residual dimension)."""
    headers = ["group", "expression", "exponents"] + (["residual"] if residual else [])
    rows = []
    for g in groups:
        shown = g.integer() if integer else g
        row = [g.name or "", str(shown.expr), shown.exponent_string()]
        if residual:
            row.append(str(g.residual))
        rows.append(row)
    return format_table(headers, rows)
