"""Small exact linear algebra on lists of ``Fraction`` (fast for ~7x30 matrices)."""

from __future__ import annotations

from fractions import Fraction


def to_fraction_rows(rows) -> list[list[Fraction]]:
    """Copy a matrix (iterable of rows of rationals) into lists of Fraction."""
    return [
        [Fraction(int(x.p), int(x.q)) if hasattr(x, "p") else Fraction(x) for x in row]
        for row in rows
    ]


def rref(rows: list[list[Fraction]]) -> tuple[list[list[Fraction]], list[int]]:
    """Reduced row echelon form: (nonzero rows, pivot columns)."""
    m = [list(r) for r in rows]
    if not m:
        return [], []
    ncols = len(m[0])
    pivots: list[int] = []
    r = 0
    for c in range(ncols):
        pivot = next((i for i in range(r, len(m)) if m[i][c] != 0), None)
        if pivot is None:
            continue
        m[r], m[pivot] = m[pivot], m[r]
        inv = 1 / m[r][c]
        m[r] = [x * inv for x in m[r]]
        for i in range(len(m)):
            if i != r and m[i][c] != 0:
                f = m[i][c]
                m[i] = [a - f * b for a, b in zip(m[i], m[r])]
        pivots.append(c)
        r += 1
        if r == len(m):
            break
    return m[:r], pivots


def rank(rows: list[list[Fraction]]) -> int:
    """Exact rank."""
    return len(rref(rows)[1])


def columns(rows: list[list[Fraction]], idx) -> list[list[Fraction]]:
    """Sub-matrix of the given columns."""
    return [[row[j] for j in idx] for row in rows]


def solve(a: list[list[Fraction]], b: list[list[Fraction]]):
    """Solve ``a @ x = b`` exactly; ``a`` is m x k with full column rank.

    Returns ``x`` (k x p) or ``None`` when some column of ``b`` is not in the
    column space of ``a``.
    """
    k = len(a[0]) if a else 0
    p = len(b[0]) if b else 0
    aug = [list(ra) + list(rb) for ra, rb in zip(a, b)]
    red, piv = rref(aug)
    if any(c >= k for c in piv) or len(piv) < k:
        return None
    return [red[i][k : k + p] for i in range(k)]
