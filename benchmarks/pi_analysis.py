"""Benchmark: Π analysis of 30 variables over the 7 SI base dimensions.

Units are random but seeded (integer exponents in [-2, 2] over kg, m, s, K, A,
mol, cd).  Times the dimensional matrix and its rank, ``pi_groups`` (default and
a given repeating set), the enumeration of repeating sets (capped: the full
count for 30 variables of rank 7 is combinatorial, up to C(30, 7) = 2 035 800
candidates) and the evaluation of all groups on 100 000 rows.  Prints the
figures; the last line is a JSON object with the timings (seconds).

Run: ``.venv/bin/python benchmarks/pi_analysis.py [--cap 2000] [--seed 0]``
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import pidim

SI = ("kg", "m", "s", "K", "A", "mol", "cd")


def random_variables(n: int, seed: int) -> list[pidim.Variable]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        vec = rng.integers(-2, 3, len(SI))
        unit = "*".join(f"{u}**{int(e)}" for u, e in zip(SI, vec) if e) or "dimensionless"
        out.append(pidim.Variable(f"v{i:02d}", unit))
    return out


def timed(fn, repeat: int = 3):
    best, result = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=30)
    p.add_argument("--cap", type=int, default=2000, help="max repeating sets to enumerate")
    p.add_argument("--rows", type=int, default=100_000)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)

    variables = random_variables(args.n, args.seed)
    t_matrix, rank = timed(lambda: pidim.dimensional_matrix(variables).rank)
    t_groups, groups = timed(lambda: pidim.pi_groups(variables))
    t_sets, sets = timed(lambda: pidim.repeating_sets(variables, limit=args.cap), repeat=1)
    rep = sets[-1]
    t_given, _ = timed(lambda: pidim.pi_groups(variables, rep))
    assert len(groups) == args.n - rank and all(g.is_dimensionless for g in groups)

    rng = np.random.default_rng(args.seed + 1)
    data = {v.name: rng.uniform(0.5, 2.0, args.rows) for v in variables}
    t_eval, _ = timed(lambda: [g.evaluate(data) for g in groups])

    figures = {
        "n_variables": args.n,
        "rank": rank,
        "n_groups": len(groups),
        "matrix_rank_s": round(t_matrix, 6),
        "pi_groups_default_s": round(t_groups, 6),
        "pi_groups_given_repeating_s": round(t_given, 6),
        "repeating_sets_found": len(sets),
        "repeating_sets_cap": args.cap,
        "repeating_sets_s": round(t_sets, 6),
        "evaluate_all_groups_rows": args.rows,
        "evaluate_all_groups_s": round(t_eval, 6),
    }
    print(f"{args.n} variables over 7 dimensions, rank {rank}, {len(groups)} groups")
    print(f"dimensional matrix + rank : {t_matrix:.4f} s")
    print(f"pi_groups (default rule)  : {t_groups:.4f} s")
    print(f"pi_groups (given set)     : {t_given:.4f} s")
    print(f"repeating sets (cap {args.cap}): {len(sets)} found in {t_sets:.3f} s")
    print(f"evaluate {len(groups)} groups on {args.rows} rows: {t_eval:.4f} s")
    print(json.dumps(figures))
    return figures


if __name__ == "__main__":
    main()
