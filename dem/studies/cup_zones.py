"""Where two cups differ: the solid of finished bulk-density runs split by zone.

``python -m dem.studies.cup_zones RUN [RUN ...] [--minus RUN ...] [--band 1.5]`` reads each
run folder's final ``checkpoint.npz`` (the state after the strike-off) and prints, per run,
the solid fraction of each zone of the cup (:func:`dem.scenes.measure.cup_zones`: a band of
``--band`` median diameters along the side wall, along the floor and below the rim, and the
bulk). With ``--minus``, the runs are taken in pairs (the i-th of each list, e.g. one seed
on two engines) and each pair's difference of solid volume is split by zone, in % of the
second run's total: whether a difference of ρs sits at the walls or in the bulk.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ..errors import DemInputError
from ..scenes.measure import cup_zones

ZONES = ("wall", "floor", "top", "bulk")


def run_zones(run: str | Path, band: float = 1.5) -> dict:
    """The zones of one finished cup run (its folder): ``{zone: (solid, zone volume)}`` in
    m^3, with ``band`` in median particle diameters, and the particle count under ``n``."""
    path = Path(run) / "checkpoint.npz"
    if not path.exists():
        raise DemInputError(f"{run}: no checkpoint.npz (not a run folder, or not run yet)")
    inputs = Path(run) / "inputs.json"
    scene = json.loads(inputs.read_text())["inputs"]["scene"] if inputs.exists() else None
    if scene != "bulk-density":
        raise DemInputError(f"{run}: a {scene or 'unknown'} run, not a bulk-density one")
    z = np.load(path)
    config = json.loads(str(z["config"]))
    if config.get("extra", {}).get("state", {}).get("phase") != "done":
        raise DemInputError(f"{run}: the run has not finished (its phase is not 'done')")
    cup = next(w for w in config["walls"] if w["type"] == "Cylinder")
    x, r = z["p_x"], z["p_r"]
    bottom = cup["centre"][2]
    out = cup_zones(
        x, r, cup["centre"], cup["radius"], bottom, bottom + cup["height"], band * 2 * np.median(r)
    )
    out["n"] = len(r)
    return out


def difference(za: dict, zb: dict) -> list[float]:
    """Run a minus run b, zone by zone (:data:`ZONES`), in % of b's total solid."""
    total = sum(zb[k][0] for k in ZONES)
    return [100.0 * (za[k][0] - zb[k][0]) / total for k in ZONES]


def _table(zones: dict) -> list[str]:
    lines = ["| run | particles | " + " | ".join(f"{k} fraction" for k in ZONES) + " |"]
    lines.append("|---" * (2 + len(ZONES)) + "|")
    for run, zs in zones.items():
        cells = " | ".join(f"{zs[k][0] / zs[k][1]:.4f}" for k in ZONES)
        lines.append(f"| {Path(run).name} | {zs['n']} | {cells} |")
    return lines


def _pairs(zones: dict, runs, minus) -> list[str]:
    lines = ["| pair | total [%] | " + " | ".join(f"{k} [%]" for k in ZONES) + " |"]
    lines.append("|---" * (2 + len(ZONES)) + "|")
    diffs = [difference(zones[a], zones[b]) for a, b in zip(runs, minus)]
    for (a, b), d in zip(zip(runs, minus), diffs):
        cells = " | ".join(f"{v:+.3f}" for v in d)
        lines.append(f"| {Path(a).name} − {Path(b).name} | {sum(d):+.3f} | {cells} |")
    if len(diffs) > 1:
        m = np.mean(diffs, axis=0)
        cells = " | ".join(f"{v:+.3f}" for v in m)
        lines.append(f"| mean | {m.sum():+.3f} | {cells} |")
    return lines


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m dem.studies.cup_zones", description=__doc__)
    p.add_argument("runs", nargs="+", help="finished bulk-density run folders")
    p.add_argument("--minus", nargs="+", default=None, help="the runs to subtract, in pairs")
    p.add_argument("--band", type=float, default=1.5, help="zone width in median diameters")
    a = p.parse_args(argv)
    if a.minus is not None and len(a.minus) != len(a.runs):
        raise SystemExit(f"--minus: {len(a.minus)} runs for {len(a.runs)}; give one per run")
    if not a.band > 0:
        raise SystemExit(f"--band {a.band}: must be > 0 (median diameters)")
    try:
        zones = {run: run_zones(run, a.band) for run in a.runs + (a.minus or [])}
        lines = _table(zones)
        if a.minus:
            lines += [""] + _pairs(zones, a.runs, a.minus)
    except DemInputError as exc:
        raise SystemExit(f"error: {exc}") from None
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
