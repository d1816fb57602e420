"""The stability matrix (issue 10): every stiff and extreme case on a small dedicated set-up,
each either completing with sensible output or stopped by a guard that names the knob.

``dem study stability`` runs :data:`CASES` and writes ``datasets/studies/stability.csv``.
A case's row holds its outcome (``ok``, ``stopped`` by a guard, ``refused`` at input, or
``suspect`` when it completed but a sanity check failed: a silent wrong number), the guard's
cause, knob and message, the energy account [J] (:class:`~dem.studies.probes.EnergyLog`), the
largest overlap / smaller radius, the bed's solid fraction and the wall time [s].
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from ..errors import DemInputError, InstabilityError
from .beds import BedSpec, bed, drop_particle
from .probes import EnergyLog, max_overlap_ratio, spin_noise

#: simulated time [s] a bed case runs (a deposited bed of 200 particles settles in it)
SETTLE = 3e-3


@dataclass(frozen=True)
class Case:
    """One case: a set-up, what is done with it and for how long.

    ``kind``: ``bed`` (settle a deposited bed), ``drop`` (settle, then drop a particle at
    ``speed`` [m/s] into it), ``chatter`` (settle, then measure the spin noise over
    ``sim_time``); ``sim_time`` [s] of the measured part; ``force_dt`` passes f > 1;
    ``every``: steps between two overlap measurements (1 for an impact: its peak lasts a
    few steps); ``fast``: in the quick test set."""

    name: str
    group: str
    spec: BedSpec = field(default_factory=BedSpec)
    kind: str = "bed"
    sim_time: float = SETTLE
    speed: float = 0.0
    force_dt: bool = False
    fast: bool = False
    every: int = 500


def _cases() -> list[Case]:
    b = BedSpec()
    c = [Case("reference", "reference", b, fast=True)]
    c.append(Case("E_sim=E_real", "stiffness", replace(b, e_scale=1.0)))
    for f in (0.9, 1.0):
        c.append(Case(f"f={f:g}", "time step", replace(b, dt_fraction=f), fast=f == 1.0))
    c.append(Case("f=1.5", "time step", replace(b, dt_fraction=1.5), fast=True))
    c.append(Case("f=1.5 forced", "time step", replace(b, dt_fraction=1.5), force_dt=True))
    f3 = replace(b, dt_fraction=3.0, w_jkr=0.0)  # w = 0: the energy guard is on
    c.append(Case("f=3 forced, w=0", "time step", f3, force_dt=True, fast=True))
    for cr in (0.01, 0.05, 0.99, 1.0):
        c.append(Case(f"c_res={cr:g}", "restitution", replace(b, c_res=cr), fast=cr == 0.01))
    for w in (0.0, 1e-5, 2e-2, 1e-1):
        c.append(Case(f"w_jkr={w:g}", "cohesion", replace(b, w_jkr=w), fast=w == 0.1))
    cons = replace(b, mu_s=0.0, mu_r=0.0, c_res=1.0, w_jkr=0.0)
    c.append(Case("conservative", "cohesion", cons, sim_time=1e-3, fast=True))
    c.append(Case("mu_r=mu_s", "friction", replace(b, mu_r=0.2)))
    c.append(Case("mu_r>mu_s", "friction", replace(b, mu_r=0.5)))
    c.append(Case("mu_s=0", "friction", replace(b, mu_s=0.0)))
    c.append(Case("PSD 10:1", "size", replace(b, d_range=(6e-6, 60e-6))))
    tiny = replace(b, d_range=(4.5e-6, 5.5e-6), width=0.05e-3)
    c.append(Case("d=5 um", "size", tiny, sim_time=1.5e-3))
    for v in (0.5, 3.0, 20.0):
        c.append(Case(f"drop {v:g} m/s", "impact", b, "drop", 5e-4, v, fast=v == 20.0, every=1))
    # 1500 particles 3 wide: ~10 mm of powder on the floor (a quick heap is ~1 mm high),
    # deposited on the floor at rest, frictionless side walls (the floor carries it all)
    col = replace(b, n=1500, width=0.1e-3, wall_mu_s=0.0, pour_speed=0.0, lift=False)
    c.append(Case("tall column", "load", col, sim_time=30e-3))
    for model in ("cdt", "epsd"):
        c.append(Case(f"chatter {model}", "chatter", replace(b, rolling=model), "chatter", 1e-3))
    return c


#: every case of the matrix, in table order
CASES = _cases()


def case(name: str) -> Case:
    """The case named ``name`` (see :data:`CASES`)."""
    for c in CASES:
        if c.name == name:
            return c
    raise DemInputError(f"stability case {name!r} is unknown; known: {[c.name for c in CASES]}")


def _run_for(sim, sim_time: float, log: EnergyLog | None, every: int = 500) -> float:
    """Advance ``sim_time`` [s], measuring the overlap every ``every`` steps and the energy
    every 500; returns the largest overlap ratio measured."""
    steps = int(math.ceil(sim_time / sim.dt))
    worst = max_overlap_ratio(sim)
    done = 0
    while done < steps:
        n = min(every, steps - done)
        sim.run(n, chunk=n)
        done += n
        worst = max(worst, max_overlap_ratio(sim))
        if log is not None and (done % 500 < every or done == steps):
            log.sample(sim)
    return worst


def _solid_fraction(sim) -> float:
    """Solid volume / (footprint x height of the top surface), the bed's packing."""
    p = sim.particles
    if p.n == 0:
        return float("nan")
    width = float(sim.walls[2].point[0])
    top = float(np.quantile(p.x[:, 2] + p.r, 0.95))
    return float(np.sum(4 / 3 * np.pi * p.r**3) / (width * width * top))


def run_case(c: Case, specialise: bool | None = None) -> dict:
    """Run one case; returns its table row (never raises for a guard or a refused input)."""
    t0 = time.perf_counter()
    row = dict(case=c.name, group=c.group, kind=c.kind, sim_time_s=c.sim_time, speed_m_s=c.speed)
    row.update({k: v for k, v in asdict(c.spec).items() if k != "d_range"})
    row["d_range_m"] = "" if c.spec.d_range is None else "{:g}-{:g}".format(*c.spec.d_range)
    row.update(outcome="", guard="", knob="", message="", steps=0, dt_s=float("nan"))
    sim = None
    try:
        sim = bed(c.spec, specialise=specialise, force_dt=c.force_dt)
        row["dt_s"] = sim.dt
        row.update(_drive(sim, c))
        row["outcome"] = "ok"
    except InstabilityError as exc:
        row.update(outcome="stopped", guard=exc.cause, knob=exc.knob, message=_line(exc))
        found = re.match(r"overlap ([0-9.e+-]+) of the smaller radius", str(exc))
        if found:  # the guard's own measurement, at the step it fired
            row["max_overlap_ratio"] = float(found.group(1))
    except DemInputError as exc:
        row.update(outcome="refused", guard="input", message=_line(exc))
    if sim is not None:
        row.update(steps=sim.steps, particles=sim.particles.n, removed=sim.removed)
        row.setdefault("max_overlap_ratio", max_overlap_ratio(sim))
    row["wall_s"] = time.perf_counter() - t0
    if row["outcome"] == "ok":
        _judge(row, c)
    return row


def _drive(sim, c: Case) -> dict:
    """The measured part of a case; returns its diagnostics."""
    out = {}
    if c.kind in ("drop", "chatter"):
        _run_for(sim, SETTLE, None)
    if c.kind == "drop":
        drop_particle(sim, c.speed)
    log = EnergyLog(sim)
    if c.kind == "chatter":
        out.update(spin_noise(sim, int(math.ceil(c.sim_time / sim.dt))))
        log.sample(sim)
        out["max_overlap_ratio"] = max_overlap_ratio(sim)
    else:
        out["max_overlap_ratio"] = _run_for(sim, c.sim_time, log, c.every)
    out.update(log.account())
    out["end_overlap_ratio"] = max_overlap_ratio(sim)
    out["solid_fraction"] = _solid_fraction(sim)
    out["speed95_end_m_s"] = _speed95(sim)
    return out


def _speed95(sim) -> float:
    """The 95th percentile of the particle speeds [m/s] (a few rebounding particles of the
    pour, still in flight, do not count)."""
    v = sim.particles.v
    return float(np.quantile(np.sqrt((v**2).sum(axis=1)), 0.95)) if len(v) else 0.0


#: a completed case is suspect when its energy grew by more than this fraction of the work
#: in (cohesionless cases), or its settled bed's solid fraction lies outside the range of its
#: kind: random loose to beyond random close packing without cohesion; cohesive fines may
#: build open structures far looser than random loose packing
GROWTH_TOL = 0.05
SOLID_FRACTION = {False: (0.35, 0.74), True: (0.05, 0.74)}

#: a case has settled when its kinetic energy is below 5 % of the work in and 95 % of its
#: particles are slower than this [m/s]
SETTLED = 0.01


def _judge(row: dict, c: Case) -> None:
    """Sanity checks of a completed case; a failure makes it ``suspect`` with the reason."""
    why = []
    if row.get("removed", 0):
        why.append(f"{row['removed']} particle(s) left the box")
    if c.spec.w_jkr == 0 and row["energy_residual"] > GROWTH_TOL:
        why.append(f"energy grew by {row['energy_residual']:.3g} of the work in")
    settled = row["speed95_end_m_s"] < SETTLED and (
        c.kind == "chatter" or row["kinetic_end_J"] <= 0.05 * row["work_in_J"]
    )
    lo, hi = SOLID_FRACTION[c.spec.w_jkr > 0]
    if settled and not lo <= row["solid_fraction"] <= hi:
        why.append(f"solid fraction {row['solid_fraction']:.3g} outside {lo}-{hi}")
    if why:
        row.update(outcome="suspect", message="; ".join(why))
    elif not settled:
        row["message"] = (
            f"not settled: 95 % speed {row['speed95_end_m_s']:.2g} m/s, kinetic "
            f"{row['kinetic_end_J'] / row['work_in_J']:.2g} of the work in"
        )


def merge_rows(old: list[dict], new: list[dict]) -> list[dict]:
    """``old`` rows with those of the cases in ``new`` replaced (or added), in the order of
    :data:`CASES`."""
    by = {r["case"]: r for r in old}
    by.update({r["case"]: r for r in new})
    order = {c.name: i for i, c in enumerate(CASES)}
    return sorted(by.values(), key=lambda r: order.get(r["case"], len(order)))


def write_rows(rows: list[dict], path) -> None:
    """Write the rows as CSV, atomically (a temporary file renamed over ``path``)."""
    import os
    import tempfile
    from pathlib import Path

    import pandas as pd

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="") as f:
            pd.DataFrame(rows).to_csv(f, index=False, float_format="%.6g")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _line(exc) -> str:
    return " ".join(str(exc).split())


def run_matrix(names=None, specialise: bool | None = None, progress=print) -> list[dict]:
    """Run the cases named in ``names`` (default: all) in table order; returns the rows."""
    chosen = CASES if not names else [case(n) for n in names]
    rows = []
    for c in chosen:
        row = run_case(c, specialise)
        rows.append(row)
        if progress:
            progress(summary_line(row))
    return rows


def summary_line(row: dict) -> str:
    """One line per case: outcome, guard, max overlap, energy residual, wall time."""
    guard = f"{row['guard']}/{row['knob']}" if row["guard"] else "-"
    ov = row.get("max_overlap_ratio", float("nan"))
    res = row.get("energy_residual", float("nan"))
    return (
        f"{row['case']:<16} {row['outcome']:<8} {guard:<22} overlap {ov:8.3g}  "
        f"residual {res:8.3g}  {row['wall_s']:6.1f} s  {row['message'][:90]}"
    )


def markdown(rows: list[dict]) -> str:
    """The matrix as a Markdown table (energies in nJ, overlap / smaller radius)."""
    head = (
        "| case | outcome | guard / knob | max overlap | work in [nJ] | dissipated [nJ] "
        "| kinetic end [nJ] | energy residual | solid fraction | wall [s] | message |"
    )
    lines = [head, "|" + "---|" * 11]
    for r in rows:
        guard = f"{r['guard']} / {r['knob']}" if r.get("guard") else "—"

        def nj(key, r=r):
            return _num(_float(r.get(key)) * 1e9, ".4g")

        lines.append(
            f"| {r['case']} | {r['outcome']} | {guard} | {_num(r.get('max_overlap_ratio'))} "
            f"| {nj('work_in_J')} | {nj('dissipated_J')} | {nj('kinetic_end_J')} "
            f"| {_num(r.get('energy_residual'), '.2g')} | {_num(r.get('solid_fraction'))} "
            f"| {r['wall_s']:.1f} | {str(r.get('message') or '')[:160]} |"
        )
    return "\n".join(lines)


def _num(x, fmt=".3g") -> str:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return "—"
    return f"{x:{fmt}}" if math.isfinite(x) else "—"


def _float(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")
