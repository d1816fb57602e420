"""The ``dem`` command line: run the virtual experiments, inspect models and time steps.

``dem run repose --material AlSi10Mg --mu-r 0.05 --w-jkr 1e-3`` runs the angle-of-repose
experiment, ``dem run bulk-density ...`` the bulk-density one; ``--quick`` shrinks either to a
smoke scene. A run writes into its output folder and resumes from its checkpoint when started
again with the same folder.
"""

import argparse
import math
import sys

from . import __version__
from .errors import DemInputError
from .materials import Material
from .models import REGISTRY, SLOTS, keywords
from .timestep import rayleigh_time, time_step


def _models(_args):
    print(f"{'slot':<12} models (kernel id, history columns)")
    for slot in SLOTS:
        items = [f"{k} ({r.id}, {r.history})" for (s, k), r in REGISTRY.items() if s == slot]
        print(f"{slot:<12} " + ", ".join(items))
    return 0


def _timestep(args):
    from .powders import powder

    pw = powder(args.material)  # the shipped tables; the flags below override
    values = dict(
        youngs_modulus=pw.material.youngs_modulus,
        poisson_ratio=pw.material.poisson_ratio,
        density=pw.material.density,
        r_min=pw.psd.d_min / 2,
    )
    values.update({k: getattr(args, k) for k in values if getattr(args, k) is not None})
    mat = Material(
        args.material,
        values["youngs_modulus"] * args.e_scale,
        values["poisson_ratio"],
        values["density"],
    )
    args.r_min = values["r_min"]
    tr = rayleigh_time(args.r_min, mat)
    dt = time_step(args.dt_fraction, args.r_min, mat, force=args.force)
    print(f"E_sim = {mat.youngs_modulus:.4g} Pa, r_min = {args.r_min:.4g} m")
    print(f"Rayleigh time T_r = {tr:.4e} s (eq. 22)")
    print(f"time step f T_r = {args.dt_fraction} x T_r = {dt:.4e} s")
    return 0


def _finite(kind):
    """An argparse type: a finite number of ``kind`` (``inf`` and ``nan`` are refused)."""

    def convert(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a {kind.__name__}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r} is not finite")
        return value

    convert.__name__ = kind.__name__
    return convert


def scene_options(scene: str, quick: bool = False, given: dict | None = None, settings=()) -> dict:
    """The config fields of a run: the config's defaults, then the ``QUICK`` sizes when
    ``quick``, then what the user gave (flags in ``given``, ``--set`` items in
    ``settings``), which always win. A field given twice is refused."""
    from .scenes import QUICK, SCENES
    from .scenes.config import flag_of

    config_cls = SCENES[scene][1]
    opts = dict(QUICK[scene]) if quick else {}
    given = {k: v for k, v in (given or {}).items() if v is not None}
    extra = _settings(config_cls, settings)
    both = sorted(set(given) & set(extra))
    if both:
        flag = flag_of(config_cls.__dataclass_fields__[both[0]])
        raise DemInputError(f"--set {both[0]}: also given as {flag}; give it once")
    opts.update(given)
    opts.update(extra)
    return opts


def _run(args):
    import json
    from pathlib import Path

    from .scenes import SCENES
    from .scenes.config import settings_of
    from .scenes.powder import powder_spec

    scene_cls, config_cls = SCENES[args.scene]
    given = {f.name: getattr(args, f.name, None) for f in settings_of(config_cls)}
    opts = scene_options(args.scene, args.quick, given, args.set)
    config = config_cls(powder=powder_spec(args.material), **opts)
    scene = scene_cls(config)
    out = Path(args.out or f"runs/{args.scene}-{args.material}-{scene.key()}")
    c = scene.config
    print(
        f"{args.scene}: {args.material}, mu_r = {c.mu_r:g}, w_jkr = {c.w_jkr:g} J/m^2, "
        f"scale {c.scale:g}, k {c.coarse_graining:g}, seed {c.seed}, key {scene.key()}"
    )
    print(f"  folder: {out}", flush=True)
    if c.backend != "dem":
        ranks = f" on {c.ranks} MPI ranks" if c.ranks > 1 else ""
        print(f"  backend: {c.backend}{ranks} (the dynamics between chunks; the scene is ours)")
    record = scene.run(out, resume=not args.fresh, progress=not args.no_progress)
    if record.get("backend_info", {}).get("version"):
        print(f"  {record['backend']} version: {record['backend_info']['version']}")
    res = record["result"]
    status = record.get("status", "ok")
    if status != "ok":
        print(
            f"  STATUS {status}: {record.get('status_reason', '')} (the number below is "
            "not a valid measurement)"
        )
    for key, value in res.items():
        if key in ("status", "status_reason"):
            continue
        if isinstance(value, float):
            print(
                f"  {key:<28} {value:.6g}"
                + (f"   [{status}]" if status != "ok" and key in _MAIN_RESULTS else "")
            )
        elif not isinstance(value, (list, dict)):
            print(f"  {key:<28} {value}")
    print(
        f"  {'particles (inserted/left)':<28} {record['particles_inserted']}/"
        f"{record['particles_left']}"
    )
    print(f"  {'steps, simulated time':<28} {record['steps']}, {record['simulated_time_s']:.4g} s")
    rate = record["particle_steps"] / max(record["wall_time_s"], 1e-9)
    print(
        f"  {'wall time':<28} {record['wall_time_s']:.1f} s "
        f"({record['particle_steps']:.3g} particle-steps, {rate:.3g} per s)"
    )
    print(f"  record: {out / 'result.json'}")
    if args.json:
        print(json.dumps(record))
    return 0


_MAIN_RESULTS = ("angle_of_repose_deg", "bulk_density_kg_m3", "bulk_density_g_cm3")


def _settings(config_cls, items) -> dict:
    """``--set name=value`` pairs as config fields, each converted to its field's type."""
    from .scenes.config import field_kind, settings_of

    known = {f.name: f for f in settings_of(config_cls)}
    out = {}
    for item in items or ():
        name, sep, text = item.partition("=")
        name = name.strip().replace("-", "_")
        if not sep or name not in known:
            raise DemInputError(
                f"--set {item!r}: expected name=value with name one of {sorted(known)}"
            )
        if name in out:
            raise DemInputError(f"--set {name}: given twice")
        kind = field_kind(known[name])
        try:
            value = kind(text.strip())
        except ValueError:
            raise DemInputError(f"--set {name}: {text!r} is not a {kind.__name__}") from None
        if kind is float and not math.isfinite(value):
            raise DemInputError(f"--set {name}: {text!r} is not finite")
        out[name] = value
    return out


def _shown(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _flag_help(f, quick: dict) -> str:
    """A config field's flag help: text [unit] (default: ...; --quick: ...)."""
    from .scenes.config import field_help

    if f.default is None:
        default = f.metadata.get("none") or "none"
    else:
        default = _shown(f.default)
    text = f"{field_help(f)} (default: {default}"
    if f.name in quick:
        text += f"; --quick: {_shown(quick[f.name])}"
    text += ")"
    slot = f.metadata.get("slot")
    if slot in SLOTS:
        # the registry's line on each choice
        text += ". " + "; ".join(f"{k}: {REGISTRY[(slot, k)].doc}" for k in keywords(slot))
    return text.replace("%", "%%")


def _add_scene_parser(scenes, name, scene_cls, config_cls, quick):
    """``dem run <name>``: one flag per config field, from the fields' metadata."""
    from .scenes.config import field_kind, flag_of, settings_of
    from .scenes.powder import DEFAULT_POWDER

    doc = (scene_cls.__doc__ or name).strip().splitlines()[0]
    shown = ", ".join(f"{k}={_shown(v)}" for k, v in quick.items())
    p = scenes.add_parser(
        name,
        help=doc,
        description=f"{doc} Every flag below is a field of {config_cls.__name__} (its "
        "default is the paper's value). A run writes into its folder (default: "
        f"runs/{name}-<material>-<key>, the key a hash of every input) and "
        "resumes from it when started again with the same inputs; a folder "
        "holding other inputs is refused.",
        epilog=f"--quick sets these defaults (explicit flags win): {shown}",
    )
    p.add_argument(
        "--material",
        default=DEFAULT_POWDER,
        help="powder from datasets/powders (default: %(default)s)",
    )
    for f in settings_of(config_cls):
        flag = flag_of(f)
        slot = f.metadata.get("slot")
        choices = keywords(slot) if slot is not None else f.metadata.get("choices")
        if choices is not None:
            p.add_argument(
                flag, dest=f.name, default=None, choices=list(choices), help=_flag_help(f, quick)
            )
        else:
            kind = field_kind(f)
            p.add_argument(
                flag,
                dest=f.name,
                type=_finite(kind) if kind in (int, float) else kind,
                default=None,
                metavar=kind.__name__.upper(),
                help=_flag_help(f, quick),
            )
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="a setting by its field name, e.g. --set table_diameter=3e-3 (the "
        "same as its flag; give each once)",
    )
    p.add_argument("--out", default=None, help="output folder")
    p.add_argument(
        "--quick",
        action="store_true",
        help="small smoke scene (sizes in the epilog); explicit flags win",
    )
    p.add_argument(
        "--fresh",
        action="store_true",
        help="start over, replacing the folder's checkpoint and result",
    )
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--json", action="store_true", help="also print the record as JSON")
    p.set_defaults(func=_run, scene=name)
    return p


def _run_parser(sub):
    from .scenes import QUICK, SCENES

    r = sub.add_parser(
        "run",
        help="run a virtual experiment",
        description="Run a virtual experiment: " + ", ".join(SCENES) + ". `dem run SCENE "
        "--help` lists its settings, each a flag with the paper's default.",
    )
    scenes = r.add_subparsers(dest="scene", required=True, metavar="scene")
    for name, (scene_cls, config_cls) in SCENES.items():
        _add_scene_parser(scenes, name, scene_cls, config_cls, QUICK.get(name, {}))
    return r


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line (``dem: error: ...``) instead of usage + message."""

    def error(self, message):
        raise _UsageError(message)


def build_parser():
    from .scenes.powder import DEFAULT_POWDER

    p = _Parser(
        prog="dem",
        description="numba DEM engine for spheres",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"dem {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("models", help="list the contact sub-models per slot").set_defaults(func=_models)
    t = sub.add_parser("timestep", help="Rayleigh time and the time step f T_r")
    t.add_argument(
        "--material",
        default=DEFAULT_POWDER,
        help="take E_real, nu, density and r_min (= c_low / 2) from this powder "
        "of datasets/powders (default: %(default)s); the flags below override",
    )
    t.add_argument(
        "--youngs-modulus",
        type=_finite(float),
        default=None,
        help="E_real [Pa] (default: the powder's)",
    )
    t.add_argument(
        "--e-scale", type=_finite(float), default=1e-3, help="E_sim / E_real (default: %(default)g)"
    )
    t.add_argument(
        "--poisson-ratio", type=_finite(float), default=None, help="nu (default: the powder's)"
    )
    t.add_argument(
        "--density",
        type=_finite(float),
        default=None,
        help="solid density [kg/m^3] (default: the powder's)",
    )
    t.add_argument(
        "--r-min",
        type=_finite(float),
        default=None,
        help="smallest radius [m] (default: the powder's c_low / 2)",
    )
    t.add_argument(
        "--dt-fraction",
        type=_finite(float),
        default=0.4,
        help="f = T_sim/T_r (default: %(default)g)",
    )
    t.add_argument("--force", action="store_true", help="allow f > 1")
    t.set_defaults(func=_timestep)
    _run_parser(sub)
    from .sweep_cli import add_dataset_parser, add_sweep_parser

    add_sweep_parser(sub)
    add_dataset_parser(sub)
    from .studies.cli import add_study_parser

    add_study_parser(sub)
    return p


def main(argv=None):
    """Run the ``dem`` command; returns the exit status. Every failure is one line on stderr:
    2 for bad input, 3 for an unstable run, 4 when an external engine (LAMMPS, its MPI
    launcher) is missing or failed, 130/143 for SIGINT/SIGTERM (checkpoint written)."""
    from .errors import BackendError, InstabilityError
    from .scenes.signals import Interrupted

    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except _UsageError as exc:
        print(f"dem: error: {exc}", file=sys.stderr)
        return 2
    except DemInputError as exc:
        print(f"dem: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except InstabilityError as exc:
        print(f"dem: unstable: {_one_line(exc)}", file=sys.stderr)
        return 3
    except BackendError as exc:
        print(f"dem: backend: {_one_line(exc)}", file=sys.stderr)
        return 4
    except Interrupted as exc:
        print(f"dem: interrupted: {_one_line(exc)}", file=sys.stderr)
        return 143 if exc.signal == "SIGTERM" else 130
    except KeyboardInterrupt:
        print("dem: aborted (no checkpoint beyond the last one)", file=sys.stderr)
        return 130


def _one_line(exc):
    return " ".join(str(exc).split())


if __name__ == "__main__":
    sys.exit(main())
