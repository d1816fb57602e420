"""Command line interface: ``pidim groups``, ``pidim check``, ``pidim matrix``, ``pidim paper``,
and the subcommands that installed applications register (entry-point group
``pidim.commands``; this project's ``calibration`` package adds ``pidim calibrate``).

Exit codes: 0 success; 1 ``check`` found a product that is not
dimensionless; 2 bad input (unknown unit, malformed ``name=unit``, invalid
repeating set, unknown symbol, non-finite or oversized expression, bad option
value), reported as one line on stderr.
"""

from __future__ import annotations

import argparse
import sys

from .check import parse_product, residual_dimension
from .errors import PidimError
from .groups import default_repeating, pi_groups, repeating_sets
from .matrix import DimensionalMatrix
from .paper import paper_report
from .table import groups_table
from .variables import as_variables, parse_variable_spec

__all__ = ["main"]


class _UsageError(Exception):
    pass


def _positive_int(text):
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {value}")
    return value


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line instead of usage + message
        raise _UsageError(message)


def _build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="pidim", description="Dimensional analysis with exact Π groups.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    var_help = "variables as name=unit, e.g. rho=kg/m^3 (quote units with spaces)"

    g = sub.add_parser("groups", help="print the Π groups of a set of variables")
    g.add_argument("variables", nargs="*", help=var_help)
    g.add_argument("--repeating", help="comma-separated repeating variables, e.g. E,rho,A")
    g.add_argument("--isolate", help="comma-separated variables that must appear in one group only")
    g.add_argument(
        "--all", action="store_true", help="list every valid repeating set and its groups"
    )
    g.add_argument(
        "--limit",
        type=_positive_int,
        default=None,
        metavar="N",
        help="with --all: list at most N sets (an integer >= 1; default: all)",
    )
    g.add_argument("--integer", action="store_true", help="show integer-cleared exponents")
    g.add_argument("--paper", action="store_true", help="print the paper's Π analysis instead")

    c = sub.add_parser("check", help="residual dimension of a product of powers")
    c.add_argument("expression", help='e.g. "E**(-5/2)*w*rho*(A*rho)**(-1/2)*rho_s"')
    c.add_argument("variables", nargs="+", help=var_help)

    m = sub.add_parser("matrix", help="print the dimensional matrix and its rank")
    m.add_argument("variables", nargs="+", help=var_help)

    sub.add_parser("paper", help="print the Π analysis of Girnth et al. (2024)")
    for ep in _plugins():
        ep.load()(sub)
    return p


#: entry-point group through which applications add subcommands to ``pidim``; each entry
#: point is a function ``register(subparsers)`` that adds its parser and sets ``handler``
#: (``handler(args, out) -> exit code``) as its default. pidim itself knows none of them.
PLUGIN_GROUP = "pidim.commands"


def _plugins():
    from importlib.metadata import entry_points

    return sorted(entry_points(group=PLUGIN_GROUP), key=lambda ep: ep.name)


def _variables(specs):
    if not specs:
        raise PidimError("no variables given: pass name=unit arguments")
    return as_variables([parse_variable_spec(s) for s in specs])


def _cmd_groups(args, out) -> int:
    if args.paper:
        given = [
            f
            for f, v in (
                ("variables", args.variables),
                ("--repeating", args.repeating),
                ("--isolate", args.isolate),
                ("--all", args.all),
                ("--limit", args.limit),
            )
            if v
        ]
        if given:
            raise _UsageError(
                f"--paper prints the paper's fixed analysis; it takes no {', '.join(given)}"
            )
        print(paper_report(), file=out)
        return 0
    if args.limit is not None and not args.all:
        raise _UsageError("argument --limit: only applies with --all")
    if args.all and args.repeating is not None:
        raise _UsageError(
            "argument --repeating: not allowed with --all (which lists every repeating set)"
        )
    variables = _variables(args.variables)
    dm = DimensionalMatrix(variables)
    print(f"{len(variables)} variables, rank {dm.rank}: {dm.n_groups} Π groups", file=out)
    if args.all:
        sets = repeating_sets(variables, isolate=args.isolate or (), limit=args.limit)
        capped = " (capped)" if args.limit is not None and len(sets) >= args.limit else ""
        print(f"{len(sets)} valid repeating sets{capped}", file=out)
        for i, rep in enumerate(sets, 1):
            groups = pi_groups(variables, rep, isolate=args.isolate or ())
            print(f"\n[{i}] repeating: {', '.join(rep) or '(none)'}", file=out)
            print(groups_table(groups, integer=args.integer), file=out)
        return 0
    if args.repeating is not None:
        rep = args.repeating
    else:
        rep = default_repeating(variables, isolate=args.isolate or ())
    groups = pi_groups(variables, rep, isolate=args.isolate or ())
    shown = groups[0].repeating if groups else tuple(rep)
    print(f"repeating: {', '.join(shown) or '(none)'}", file=out)
    print(groups_table(groups, integer=args.integer), file=out)
    return 0


def _cmd_check(args, out) -> int:
    variables = _variables(args.variables)
    expr = parse_product(args.expression, variables)
    residual = residual_dimension(expr, variables)
    print(f"{expr}: {residual}", file=out)
    if residual.is_dimensionless:
        return 0
    print(f"not dimensionless: residual dimension {residual}", file=out)
    return 1


def _cmd_matrix(args, out) -> int:
    dm = DimensionalMatrix(_variables(args.variables))
    print(dm, file=out)
    print(f"rank {dm.rank}, {dm.n_groups} Π groups", file=out)
    return 0


def main(argv=None) -> int:
    """Run the ``pidim`` command; returns the exit code (0, 1 or 2)."""
    out, err = sys.stdout, sys.stderr
    try:
        args = _build_parser().parse_args(argv)
        handler = (
            getattr(args, "handler", None)
            or {
                "groups": _cmd_groups,
                "check": _cmd_check,
                "matrix": _cmd_matrix,
                "paper": lambda a, o: _print_paper(o),
            }[args.command]
        )
        return handler(args, out)
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except _UsageError as exc:
        print(f"pidim: error: {_one_line(exc)} (see pidim --help)", file=err)
        return 2
    except ValueError as exc:  # PidimError and the plain ValueErrors of number parsing
        print(f"pidim: error: {_one_line(exc)}", file=err)
        return 2
    except (RecursionError, MemoryError) as exc:
        print(
            f"pidim: error: input too complex to process ({type(exc).__name__}); "
            "simplify the expression or give fewer variables",
            file=err,
        )
        return 2


def _one_line(exc) -> str:
    """The message of ``exc`` on one line (whitespace runs, newlines included, become a space)."""
    return " ".join(str(exc).split()) or type(exc).__name__


def _print_paper(out) -> int:
    print(paper_report(), file=out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
