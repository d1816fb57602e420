"""``python -m dem.powders [--path FOLDER]``: print the paper's powder data (Tables 1-5)."""

import argparse
import sys

from ..errors import DemInputError
from .loader import ENV_VAR, load_powders
from .report import format_table


def main(argv: list[str] | None = None) -> int:
    """Print :func:`format_table` of the powders read from ``--path`` (default: the shipped
    tables); 0 on success, 2 (message on stderr) when the data is refused."""
    ap = argparse.ArgumentParser(
        prog="python -m dem.powders", description="Print the paper's powder data (Tables 1-5)."
    )
    ap.add_argument(
        "--path",
        help="folder with the table*.csv files "
        f"(default: ${ENV_VAR}/powders or <repo>/datasets/powders)",
    )
    args = ap.parse_args(argv)
    try:
        print(format_table(load_powders(args.path)))
    except DemInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0
