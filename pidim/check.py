"""Dimension check of user-given products of powers.

A product is given as a mapping name -> exponent, a sympy expression whose
symbols are variable names, a string such as
``"E**(-5/2)*w*rho*(A*rho)**(-1/2)*rho_s"`` (``^`` is accepted for ``**``;
``sqrt`` and the constant ``pi`` are allowed), or a :class:`~pidim.PiGroup`.
"""

from __future__ import annotations

import ast
import io
import math
import tokenize
from collections.abc import Mapping
from fractions import Fraction

import sympy
from sympy.parsing.sympy_parser import convert_xor, parse_expr, standard_transformations

from .errors import DimensionError, ExpressionError
from .groups import PiGroup
from .units import Dimension, to_rational
from .variables import as_variables

__all__ = ["parse_product", "exponents_of", "residual_dimension", "check_dimensionless", "as_group"]

_ALLOWED_FUNCTIONS = {"sqrt": sympy.sqrt, "pi": sympy.pi}

#: Longest expression text accepted (characters).
MAX_EXPRESSION_LENGTH = 1000
#: Deepest nesting of parentheses accepted.
MAX_NESTING = 50
#: Largest magnitude of a numeric exponent.
MAX_EXPONENT = 1000
#: Largest magnitude of a number (a literal or a constant sub-expression).
_MAX_NUMBER = Fraction(10) ** 300

_NON_FINITE = (sympy.nan, sympy.zoo, sympy.oo, -sympy.oo)


def _show(text: str, width: int = 60) -> str:
    """``repr`` of ``text`` cut to ``width`` characters, for one-line messages."""
    if len(text) <= width:
        return repr(text)
    return repr(text[:width]) + f"... ({len(text)} characters)"


def _short(expr, width: int = 60) -> str:
    """``str(expr)`` cut to ``width`` characters, for one-line messages."""
    text = str(expr)
    return text if len(text) <= width else text[:width] + "..."


def _one_line(exc) -> str:
    return " ".join(str(exc).split())


def _identifiers(text: str) -> list[str]:
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(text).readline))
    except (tokenize.TokenError, SyntaxError, IndentationError) as exc:
        raise ExpressionError(f"malformed expression {_show(text)}: {_one_line(exc)}") from None
    return [t.string for t in tokens if t.type == tokenize.NAME]


def _nesting(text: str) -> int:
    depth = deepest = 0
    for ch in text:
        if ch in "([{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in ")]}":
            depth -= 1
    return deepest


def _constant(node, text):
    """Exact value of a sub-expression made of numbers only, or ``None`` when it holds a
    symbol or something :class:`~fractions.Fraction` cannot represent (a root).

    Raises ExpressionError on a division by zero, a non-finite literal, or a number or an
    exponent beyond the stated limits (so that sympy is never asked to build a huge
    number such as ``9**9**9``)."""
    if isinstance(node, ast.Constant):
        value = node.value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ExpressionError(f"{value!r} is not a number in expression {_show(text)}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ExpressionError(
                f"non-finite number {value!r} in expression {_show(text)}: exponents and "
                "factors must be finite"
            )
        value = Fraction(value)
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        value = _constant(node.operand, text)
        if value is None:
            return None
        value = -value if isinstance(node.op, ast.USub) else value
    elif isinstance(node, ast.BinOp) and isinstance(
        node.op, (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)
    ):
        a, b = _constant(node.left, text), _constant(node.right, text)
        if isinstance(node.op, ast.Div) and b == 0:
            raise ExpressionError(f"division by zero in expression {_show(text)}")
        if a is None or b is None:
            return None
        if isinstance(node.op, ast.Pow):
            if b.denominator != 1:
                return None  # a root: left to sympy (bounded: |a| and |b| are)
            if a == 0 and b < 0:
                raise ExpressionError(
                    f"division by zero (0 to a negative power) in expression {_show(text)}"
                )
            if a != 0 and abs(b) * abs(math.log10(abs(a))) > 300:
                raise ExpressionError(
                    f"number {a}**{b} in expression {_show(text)} is too large: numbers "
                    "must stay below 1e300 in magnitude"
                )
            value = a ** int(b)
        else:
            value = {ast.Add: a + b, ast.Sub: a - b, ast.Mult: a * b}.get(type(node.op))
            if value is None:
                value = a / b
    else:
        return None
    if abs(value) > _MAX_NUMBER:
        raise ExpressionError(
            f"a number in expression {_show(text)} is too large: numbers "
            "must stay below 1e300 in magnitude"
        )
    return value


def _check_numbers(tree, text):
    """Walk the parsed text: numbers finite and bounded, exponents at most MAX_EXPONENT."""
    for node in ast.walk(tree):
        if isinstance(node, ast.BinOp):
            _constant(node, text)  # raises on division by zero or huge numbers
            if isinstance(node.op, ast.Pow):
                e = _constant(node.right, text)
                if e is not None and abs(e) > MAX_EXPONENT:
                    shown = e if len(str(e)) <= 20 else f"{float(e):.3g}"
                    raise ExpressionError(
                        f"exponent {shown} in expression {_show(text)} is too large: allowed "
                        f"|exponent| <= {MAX_EXPONENT}"
                    )
        elif isinstance(node, ast.Constant):
            _constant(node, text)


def _precheck(text) -> str:
    """Length, nesting and numbers of an expression text, before sympy sees it."""
    if not isinstance(text, str):
        raise ExpressionError(f"expression must be a string, got {type(text).__name__}")
    if not text.strip():
        raise ExpressionError("empty expression: give a product of powers such as 'E*sqrt(A)/w'")
    if len(text) > MAX_EXPRESSION_LENGTH:
        raise ExpressionError(
            f"expression {_show(text, 30)} is too long: at most {MAX_EXPRESSION_LENGTH} "
            "characters are accepted"
        )
    depth = _nesting(text)
    if depth > MAX_NESTING:
        raise ExpressionError(
            f"expression {_show(text, 30)} nests parentheses {depth} deep: at most "
            f"{MAX_NESTING} levels are accepted"
        )
    try:
        tree = ast.parse(text.replace("^", "**").strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return text  # sympy's parser gives the message (or accepts its own syntax)
    try:
        _check_numbers(tree, text)
    except RecursionError:
        raise ExpressionError(
            f"expression {_show(text, 30)} is too complex (nested too deeply)"
        ) from None
    return text


def parse_product(text: str, variables) -> sympy.Expr:
    """Parse a string into a sympy expression of the variables' symbols.

    The text may hold at most :data:`MAX_EXPRESSION_LENGTH` characters and
    :data:`MAX_NESTING` levels of parentheses; numeric exponents must be finite
    with ``|exponent| <= MAX_EXPONENT``.

    Raises:
        ExpressionError: on an unknown symbol (named in the message), malformed
            text, a division by zero, a non-finite number, or text beyond the
            limits above.
    """
    _precheck(text)
    pool = {v.name: v.symbol for v in as_variables(variables)}
    unknown = [
        n
        for n in dict.fromkeys(_identifiers(text))
        if n not in pool and n not in _ALLOWED_FUNCTIONS
    ]
    if unknown:
        raise ExpressionError(f"unknown symbol(s) in expression: {', '.join(unknown)}")
    try:
        expr = parse_expr(
            text,
            local_dict={**_ALLOWED_FUNCTIONS, **pool},
            transformations=standard_transformations + (convert_xor,),
        )
    except (RecursionError, MemoryError):
        raise ExpressionError(f"expression {_show(text, 30)} is too complex to parse") from None
    except Exception as exc:  # sympy raises many kinds
        raise ExpressionError(f"malformed expression {_show(text)}: {_one_line(exc)}") from None
    if isinstance(expr, sympy.Basic) and expr.has(*_NON_FINITE):
        raise ExpressionError(
            f"expression {_show(text)} is not finite (it evaluates to {_short(expr)}): check for a "
            "division by zero"
        )
    return expr


def _collect(expr, scale, out, names):
    """Accumulate exponents of ``expr ** scale`` into ``out``; return the numeric factor."""
    if expr.is_Symbol:
        if expr.name not in names:
            raise ExpressionError(f"unknown symbol in expression: {_short(expr.name)}")
        out[expr.name] = out.get(expr.name, 0) + scale
        return sympy.Integer(1)
    if expr.is_number:
        if expr.has(*_NON_FINITE):
            raise ExpressionError(f"non-finite number {_short(expr)} in the product")
        return expr**scale
    if expr.is_Mul:
        coeff = sympy.Integer(1)
        for arg in expr.args:
            coeff *= _collect(arg, scale, out, names)
        return coeff
    if expr.is_Pow:
        base, exp = expr.as_base_exp()
        where = f"exponent {_short(exp)} in {_short(expr)}"
        if not exp.is_number:
            raise ExpressionError(f"{where} is not a number")
        if exp.has(*_NON_FINITE):
            raise ExpressionError(f"{where} is not finite")
        if exp.is_rational is False:
            raise ExpressionError(f"{where} is not a rational number")
        try:
            e = to_rational(exp)
        except ValueError as exc:
            raise ExpressionError(f"{where}: {exc}") from None
        return _collect(base, scale * e, out, names)
    raise ExpressionError(f"not a product of powers: {_short(expr)}")


def _decompose(product, variables):
    """(numeric coefficient, exponents dict, variables tuple)."""
    if isinstance(product, PiGroup):
        pool = (
            as_variables(variables) if variables is not None else tuple(product.variables.values())
        )
        return sympy.Integer(1), product.exponents, pool
    pool = as_variables(variables)
    names = {v.name for v in pool}
    if isinstance(product, Mapping):
        exps = {}
        for key, value in product.items():
            key = getattr(key, "name", key)
            if key not in names:
                raise ExpressionError(f"unknown symbol in product: {key}")
            try:
                exps[key] = to_rational(value)
            except ValueError as exc:
                raise ExpressionError(f"exponent of {key}: {exc}") from None
        return sympy.Integer(1), exps, pool
    if isinstance(product, str):
        product = parse_product(product, pool)
    if not isinstance(product, sympy.Basic):
        raise ExpressionError(f"cannot read a product of powers from {product!r}")
    exps: dict = {}
    try:
        coeff = _collect(sympy.sympify(product), sympy.Integer(1), exps, names)
    except (RecursionError, MemoryError):
        raise ExpressionError("expression is too complex (nested too deeply)") from None
    if coeff == 0:
        raise ExpressionError(f"the product {_short(product)} is zero, not a product of powers")
    ordered = {v.name: exps[v.name] for v in pool if exps.get(v.name, 0) != 0}
    return coeff, ordered, pool


def exponents_of(product, variables=None) -> dict[str, sympy.Rational]:
    """Exact exponents of a product of powers, by variable name."""
    return _decompose(product, variables)[1]


def residual_dimension(product, variables=None) -> Dimension:
    """Dimension of a product of powers of ``variables``.

    Args:
        product: mapping name -> exponent, sympy expression, string, or
            :class:`~pidim.PiGroup`.
        variables: anything :func:`~pidim.as_variables` accepts (optional for a
            ``PiGroup``).

    Returns:
        The residual :class:`~pidim.Dimension`; dimensionless for a Π group.
    """
    _, exps, pool = _decompose(product, variables)
    dims = {v.name: v.dimension for v in pool}
    result = Dimension()
    for n, e in exps.items():
        result = result * dims[n] ** e
    return result


def check_dimensionless(product, variables=None) -> None:
    """Raise :class:`~pidim.DimensionError` unless ``product`` is dimensionless.

    The error message ends with the residual, e.g.
    ``not dimensionless: residual dimension [length]^-3 [time]^3``.
    """
    residual = residual_dimension(product, variables)
    if not residual.is_dimensionless:
        raise DimensionError(f"not dimensionless: residual dimension {residual}", residual)


def as_group(product, variables=None, name: str | None = None) -> PiGroup:
    """Turn a product of powers into a :class:`~pidim.PiGroup` (no check made).

    Raises:
        ExpressionError: if the product has a numeric factor other than 1.
    """
    coeff, exps, pool = _decompose(product, variables)
    if coeff != 1:
        raise ExpressionError(f"numeric factor {_short(coeff)} is not allowed in a Π group")
    if isinstance(product, PiGroup) and name is None:
        name = product.name
    return PiGroup(exps, pool, name=name)
