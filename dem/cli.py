"""The ``dem`` command line: inspect the engine's models and time steps.

The virtual experiments (``dem run repose|bulk-density``) are added with the scenes.
"""

import argparse
import sys

from . import __version__
from .errors import DemInputError
from .materials import Material
from .models import REGISTRY, SLOTS
from .timestep import rayleigh_time, time_step


def _models(_args):
    print(f"{'slot':<12} models (kernel id, history columns)")
    for slot in SLOTS:
        items = [f"{k} ({i}, {h})" for (s, k), (i, h) in REGISTRY.items() if s == slot]
        print(f"{slot:<12} " + ", ".join(items))
    return 0


def _timestep(args):
    mat = Material("material", args.youngs_modulus * args.e_scale, args.poisson_ratio,
                   args.density)
    tr = rayleigh_time(args.r_min, mat)
    dt = time_step(args.dt_fraction, args.r_min, mat, force=args.force)
    print(f"E_sim = {mat.youngs_modulus:.4g} Pa, r_min = {args.r_min:.4g} m")
    print(f"Rayleigh time T_r = {tr:.4e} s (eq. 22)")
    print(f"time step f T_r = {args.dt_fraction} x T_r = {dt:.4e} s")
    return 0


def build_parser():
    p = argparse.ArgumentParser(prog="dem", description="numba DEM engine for spheres")
    p.add_argument("--version", action="version", version=f"dem {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("models", help="list the contact sub-models per slot").set_defaults(
        func=_models)
    t = sub.add_parser("timestep", help="Rayleigh time and the time step f T_r")
    t.add_argument("--youngs-modulus", type=float, default=75e9, help="E_real [Pa]")
    t.add_argument("--e-scale", type=float, default=1e-3, help="E_sim / E_real")
    t.add_argument("--poisson-ratio", type=float, default=0.33)
    t.add_argument("--density", type=float, default=2670.0, help="[kg/m^3]")
    t.add_argument("--r-min", type=float, default=10e-6, help="smallest radius [m]")
    t.add_argument("--dt-fraction", type=float, default=0.4, help="f = T_sim/T_r")
    t.add_argument("--force", action="store_true", help="allow f > 1")
    t.set_defaults(func=_timestep)
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except DemInputError as exc:
        print(f"dem: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
