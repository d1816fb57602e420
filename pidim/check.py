"""Dimension check of user-given products of powers.

A product is given as a mapping name -> exponent, a sympy expression whose
symbols are variable names, a string such as
``"E**(-5/2)*w*rho*(A*rho)**(-1/2)*rho_s"`` (``^`` is accepted for ``**``;
``sqrt`` and the constant ``pi`` are allowed), or a :class:`~pidim.PiGroup`.
"""

from __future__ import annotations

import io
import tokenize
from collections.abc import Mapping

import sympy
from sympy.parsing.sympy_parser import convert_xor, parse_expr, standard_transformations

from .errors import DimensionError, ExpressionError
from .groups import PiGroup
from .units import Dimension, to_rational
from .variables import as_variables

__all__ = ["parse_product", "exponents_of", "residual_dimension", "check_dimensionless", "as_group"]

_ALLOWED_FUNCTIONS = {"sqrt": sympy.sqrt, "pi": sympy.pi}


def _identifiers(text: str) -> list[str]:
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(text).readline))
    except (tokenize.TokenError, SyntaxError, IndentationError) as exc:
        raise ExpressionError(f"malformed expression {text!r}: {exc}") from None
    return [t.string for t in tokens if t.type == tokenize.NAME]


def parse_product(text: str, variables) -> sympy.Expr:
    """Parse a string into a sympy expression of the variables' symbols.

    Raises:
        ExpressionError: on an unknown symbol (named in the message) or
            malformed text.
    """
    pool = {v.name: v.symbol for v in as_variables(variables)}
    unknown = [n for n in dict.fromkeys(_identifiers(text))
               if n not in pool and n not in _ALLOWED_FUNCTIONS]
    if unknown:
        raise ExpressionError(f"unknown symbol(s) in expression: {', '.join(unknown)}")
    try:
        return parse_expr(text, local_dict={**_ALLOWED_FUNCTIONS, **pool},
                          transformations=standard_transformations + (convert_xor,))
    except Exception as exc:  # sympy raises many kinds
        raise ExpressionError(f"malformed expression {text!r}: {exc}") from None


def _collect(expr, scale, out, names):
    """Accumulate exponents of ``expr ** scale`` into ``out``; return the numeric factor."""
    if expr.is_Symbol:
        if expr.name not in names:
            raise ExpressionError(f"unknown symbol in expression: {expr.name}")
        out[expr.name] = out.get(expr.name, 0) + scale
        return sympy.Integer(1)
    if expr.is_number:
        return expr ** scale
    if expr.is_Mul:
        coeff = sympy.Integer(1)
        for arg in expr.args:
            coeff *= _collect(arg, scale, out, names)
        return coeff
    if expr.is_Pow:
        base, exp = expr.as_base_exp()
        if not exp.is_number:
            raise ExpressionError(f"exponent {exp} in {expr} is not a number")
        return _collect(base, scale * to_rational(exp), out, names)
    raise ExpressionError(f"not a product of powers: {expr}")


def _decompose(product, variables):
    """(numeric coefficient, exponents dict, variables tuple)."""
    if isinstance(product, PiGroup):
        pool = as_variables(variables) if variables is not None else tuple(product.variables.values())
        return sympy.Integer(1), product.exponents, pool
    pool = as_variables(variables)
    names = {v.name for v in pool}
    if isinstance(product, Mapping):
        exps = {}
        for key, value in product.items():
            key = getattr(key, "name", key)
            if key not in names:
                raise ExpressionError(f"unknown symbol in product: {key}")
            exps[key] = to_rational(value)
        return sympy.Integer(1), exps, pool
    if isinstance(product, str):
        product = parse_product(product, pool)
    if not isinstance(product, sympy.Basic):
        raise ExpressionError(f"cannot read a product of powers from {product!r}")
    exps: dict = {}
    coeff = _collect(sympy.sympify(product), sympy.Integer(1), exps, names)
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
        raise ExpressionError(f"numeric factor {coeff} is not allowed in a Π group")
    if isinstance(product, PiGroup) and name is None:
        name = product.name
    return PiGroup(exps, pool, name=name)
