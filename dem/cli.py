"""The ``dem`` command line: run the virtual experiments, inspect models and time steps.

``dem run repose --material AlSi10Mg --mu-r 0.05 --w-jkr 1e-3`` runs the angle-of-repose
experiment, ``dem run bulk-density ...`` the bulk-density one; ``--quick`` shrinks either to a
smoke scene. A run writes into its output folder and resumes from its checkpoint when started
again with the same folder.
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


def _run(args):
    import json
    from pathlib import Path

    from .scenes import QUICK, SCENES
    from .scenes.common import powder_spec

    scene_cls, config_cls = SCENES[args.scene]
    opts = dict(mu_r=args.mu_r, w_jkr=args.w_jkr, e_scale=args.e_scale,
                dt_fraction=args.dt_fraction, scale=args.scale,
                coarse_graining=args.coarse_graining, seed=args.seed,
                settle_speed=args.settle_speed, max_time=args.max_time,
                checkpoint_every=args.checkpoint_every, vtk_every=args.vtk_every,
                cohesion=args.cohesion)
    if args.quick:
        opts.update(QUICK[args.scene])
    opts.update(_settings(config_cls, args.set))
    config = config_cls(powder=powder_spec(args.material), **opts)
    scene = scene_cls(config)
    out = Path(args.out or f"runs/{args.scene}-{args.material}-mur{args.mu_r:g}-w{args.w_jkr:g}"
                           f"-s{config.scale:g}-k{config.coarse_graining:g}-seed{args.seed}")
    record = scene.run(out, resume=not args.fresh, progress=not args.no_progress)
    res = record["result"]
    print(f"{args.scene}: {args.material}, mu_r = {args.mu_r:g}, w_jkr = {args.w_jkr:g} J/m^2, "
          f"scale {config.scale:g}, k {config.coarse_graining:g}")
    for key, value in res.items():
        if isinstance(value, float):
            print(f"  {key:<28} {value:.6g}")
        elif not isinstance(value, (list, dict)):
            print(f"  {key:<28} {value}")
    print(f"  {'particles (inserted/left)':<28} {record['particles_inserted']}/"
          f"{record['particles_left']}")
    print(f"  {'steps, simulated time':<28} {record['steps']}, {record['simulated_time_s']:.4g} s")
    rate = record["particle_steps"] / max(record["wall_time_s"], 1e-9)
    print(f"  {'wall time':<28} {record['wall_time_s']:.1f} s "
          f"({record['particle_steps']:.3g} particle-steps, {rate:.3g} per s)")
    print(f"  record: {out / 'result.json'}")
    if args.json:
        print(json.dumps(record))
    return 0


def _settings(config_cls, items):
    """``--set name=value`` pairs as config fields, each converted like its default."""
    from dataclasses import fields

    known = {f.name: f for f in fields(config_cls) if f.name != "powder"}
    out = {}
    for item in items or ():
        name, sep, text = item.partition("=")
        name = name.strip().replace("-", "_")
        if not sep or name not in known:
            raise DemInputError(f"--set {item!r}: expected name=value with name one of "
                                f"{sorted(known)}")
        default = getattr(config_cls, name, None)
        kind = type(default) if default is not None else float
        try:
            out[name] = kind(text)
        except ValueError:
            raise DemInputError(f"--set {name}: {text!r} is not a {kind.__name__}") from None
    return out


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
    r = sub.add_parser("run", help="run a virtual experiment")
    r.add_argument("scene", choices=["repose", "bulk-density"])
    r.add_argument("--material", default="AlSi10Mg", help="powder from datasets/powders")
    r.add_argument("--mu-r", type=float, default=0.05, help="rolling friction [-]")
    r.add_argument("--w-jkr", type=float, default=1e-3, help="JKR surface energy [J/m^2]")
    r.add_argument("--e-scale", type=float, default=1e-3, help="E_sim / E_real")
    r.add_argument("--dt-fraction", type=float, default=0.4, help="f = T_sim / T_r")
    r.add_argument("--scale", type=float, default=1.0, help="scene scale factor")
    r.add_argument("--coarse-graining", type=float, default=1.0, help="k: radii x k")
    r.add_argument("--settle-speed", type=float, default=5e-3, help="[m/s]")
    r.add_argument("--max-time", type=float, default=2.0, help="simulated time cap [s]")
    r.add_argument("--checkpoint-every", type=float, default=300.0, help="wall seconds")
    r.add_argument("--vtk-every", type=float, default=None, help="simulated seconds")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--cohesion", default="jkr-thornton",
                   choices=["jkr-thornton", "jkr", "jkr-overlap", "none"],
                   help="load of the sliding/rolling limits of a JKR contact: |F_n + 2F_c| "
                        "(Thornton, as LAMMPS; default), the net force (eq. 16 as printed) "
                        "or the Hertz force of the overlap")
    r.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="any other scene setting, e.g. --set table_diameter=3e-3")
    r.add_argument("--out", default=None, help="output folder (default under runs/)")
    r.add_argument("--quick", action="store_true", help="small smoke scene")
    r.add_argument("--fresh", action="store_true", help="ignore an existing checkpoint")
    r.add_argument("--no-progress", action="store_true")
    r.add_argument("--json", action="store_true", help="also print the record as JSON")
    r.set_defaults(func=_run)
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
