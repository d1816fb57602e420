"""Pure measurements of a final state: the heap's angle of repose and the cup's bulk density.

Angle of repose (automatic, replacing the paper's hand-drawn tangents):

1. take the particles resting on the table (centre above the table plane, within its radius);
2. split them into ``sectors`` azimuthal sectors about the table axis (both sides of every
   section through the apex are covered);
3. in each sector, bin the radial distance between ``fit_from`` and ``fit_to`` of the table
   radius into ``bins`` bins and take the outer envelope: the highest top point z + r of the
   particles in each bin;
4. fit a straight line z(rho) to the envelope points of each sector by least squares; the
   sector's angle is atan(-slope);
5. report the mean and the standard deviation over the sectors (and the count used).

Bulk density: the mass of the solid below the rim plane and inside the cup, the part of each
sphere cut by the rim plane counted as a spherical cap, divided by the cup's volume.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike


def heap_profile(
    x: ArrayLike,
    r: ArrayLike,
    centre: Sequence[float],
    table_radius: float,
    table_z: float,
    sectors: int = 8,
    bins: int = 12,
    fit_from: float = 0.2,
    fit_to: float = 0.8,
) -> dict:
    """Envelope points and per-sector line fits of a heap.

    Parameters are in metres; ``centre`` is the (x, y) of the table axis. Returns a dict with
    ``angles_deg`` (per sector, NaN where too few bins had particles), ``mean_deg``,
    ``std_deg``, ``sectors_used``, and the envelope arrays ``rho``, ``z``, ``sector`` for
    plotting (heights above the table).
    """
    x = np.asarray(x, float)
    r = np.asarray(r, float)
    dx = x[:, 0] - centre[0]
    dy = x[:, 1] - centre[1]
    rho = np.hypot(dx, dy)
    top = x[:, 2] + r - table_z
    on = (rho <= table_radius) & (x[:, 2] > table_z)
    phi = np.mod(np.arctan2(dy, dx), 2 * np.pi)
    sec = np.minimum((phi / (2 * np.pi) * sectors).astype(int), sectors - 1)
    edges = np.linspace(fit_from * table_radius, fit_to * table_radius, bins + 1)
    env_rho, env_z, env_sec, angles, r2 = [], [], [], [], []
    for s in range(sectors):
        sel = on & (sec == s)
        pts_r, pts_z = [], []
        for b in range(bins):
            inb = sel & (rho >= edges[b]) & (rho < edges[b + 1])
            if inb.any():
                k = np.argmax(np.where(inb, top, -np.inf))
                pts_r.append(rho[k])
                pts_z.append(top[k])
        env_rho += pts_r
        env_z += pts_z
        env_sec += [s] * len(pts_r)
        if len(pts_r) >= max(3, bins // 2):
            coef = np.polyfit(pts_r, pts_z, 1)
            angles.append(math.degrees(math.atan(-coef[0])))
            resid = np.asarray(pts_z) - np.polyval(coef, pts_r)
            total = float(np.sum((np.asarray(pts_z) - np.mean(pts_z)) ** 2))
            r2.append(1.0 - float(np.sum(resid**2)) / total if total > 0 else 0.0)
        else:
            angles.append(float("nan"))
            r2.append(float("nan"))
    a = np.array(angles)
    good = a[np.isfinite(a)]
    return dict(
        angles_deg=a.tolist(),
        mean_deg=float(good.mean()) if good.size else float("nan"),
        std_deg=float(good.std(ddof=1)) if good.size > 1 else float("nan"),
        sectors_used=int(good.size),
        particles_on_table=int(on.sum()),
        r2=r2,
        top=float(top[on].max()) if on.any() else 0.0,
        rho=np.array(env_rho),
        z=np.array(env_z),
        sector=np.array(env_sec),
        fit_from=fit_from,
        fit_to=fit_to,
    )


#: the checks a heap must pass to be reported as an angle of repose (:func:`heap_status`)
HEAP_CHECKS = dict(min_angle_deg=10.0, max_sector_sd_deg=15.0, min_r2=0.5)


def heap_status(
    profile: dict,
    orifice_z: float,
    table_z: float = 0.0,
    reached_orifice: bool = False,
    min_angle_deg: float = HEAP_CHECKS["min_angle_deg"],
    max_sector_sd_deg: float = HEAP_CHECKS["max_sector_sd_deg"],
    min_r2: float = HEAP_CHECKS["min_r2"],
) -> tuple[str, str]:
    """Whether a measured heap is a heap, as ``(status, reason)``.

    In this order:

    * ``column``: the powder reaches the orifice (``reached_orifice``: resting particles at
      its height over the table, or the feed stopped because the heap reached it), or the
      heap's top (``profile["top"]``, above ``table_z``) stands at or above it;
    * ``no_heap``: fewer than half of the sectors have enough envelope points for a fit;
    * ``mesa``: the mean angle is below ``min_angle_deg``: a flat top over the fitted
      radii, no flank;
    * ``irregular``: the sectors disagree (standard deviation above ``max_sector_sd_deg``)
      or the envelope is not a straight flank (median R^2 of the per-sector lines below
      ``min_r2``);
    * ``ok`` otherwise (reason empty).
    """
    top = profile.get("top", 0.0)
    if reached_orifice or top >= orifice_z - table_z:
        return "column", (
            f"the powder reaches the orifice (top {top * 1e3:.3g} mm, orifice "
            f"{(orifice_z - table_z) * 1e3:.3g} mm above the table): a column, "
            "not a heap"
        )
    n = len(profile["angles_deg"])
    if profile["sectors_used"] < max(1, n // 2):
        return "no_heap", f"only {profile['sectors_used']} of {n} sectors have a flank to fit"
    if not profile["mean_deg"] >= min_angle_deg:
        return "mesa", (
            f"mean angle {profile['mean_deg']:.1f} deg < {min_angle_deg:g} deg: a "
            "flat top over the fitted radii, no flank"
        )
    sd = profile["std_deg"]
    if sd == sd and sd > max_sector_sd_deg:
        return "irregular", (f"the sectors disagree: sd {sd:.1f} deg > {max_sector_sd_deg:g} deg")
    r2 = np.asarray(profile.get("r2", []), float)
    r2 = r2[np.isfinite(r2)]
    if r2.size and float(np.median(r2)) < min_r2:
        return "irregular", (
            f"the envelope is no straight flank: median R^2 of the sector "
            f"lines {float(np.median(r2)):.3f} < {min_r2:g}"
        )
    return "ok", ""


#: the pour's stop reason when the pile over the cup has grown into the feeder
FEEDER_BLOCKED = "pile reached the feeder"


def cup_status(feed_stop_reason: str | None, struck_off: int) -> tuple[str, str]:
    """Whether a bulk-density cup was filled as the method needs, as ``(status, reason)``:
    ``feeder_blocked`` when the pile grew into the feeder (the cup may hold a cohesive
    tower rather than a poured bed), ``not_full`` when nothing stood above the rim to
    strike off (it never overflowed), ``ok`` otherwise."""
    if feed_stop_reason == FEEDER_BLOCKED:
        return "feeder_blocked", "the pile over the cup grew into the feeder"
    if struck_off <= 0:
        return "not_full", "nothing stood above the rim: the cup never overflowed"
    return "ok", ""


def plot_heap_profile(
    path: str | Path,
    x: ArrayLike,
    r: ArrayLike,
    centre: Sequence[float],
    table_radius: float,
    table_z: float,
    profile: dict,
) -> None:
    """Save a PNG of the heap: all particles' tops (rho, z), the envelope per sector and the
    fitted lines, so a person can judge the automatic angle."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.asarray(x, float)
    rho = np.hypot(x[:, 0] - centre[0], x[:, 1] - centre[1])
    top = x[:, 2] + np.asarray(r) - table_z
    on = (rho <= table_radius) & (x[:, 2] > table_z)
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    ax.scatter(rho[on] * 1e3, top[on] * 1e3, s=2, c="0.75", label="particle tops")
    cmap = plt.get_cmap("tab10")
    grid = np.linspace(profile["fit_from"], profile["fit_to"], 2) * table_radius
    for s, ang in enumerate(profile["angles_deg"]):
        m = profile["sector"] == s
        if not m.any():
            continue
        ax.plot(profile["rho"][m] * 1e3, profile["z"][m] * 1e3, "o", ms=3, color=cmap(s % 10))
        if np.isfinite(ang):
            c = np.polyfit(profile["rho"][m], profile["z"][m], 1)
            ax.plot(grid * 1e3, np.polyval(c, grid) * 1e3, "-", lw=1, color=cmap(s % 10))
    ax.axvspan(
        profile["fit_from"] * table_radius * 1e3,
        profile["fit_to"] * table_radius * 1e3,
        color="0.9",
        zorder=-1,
        label="fitted range",
    )
    ax.set_xlabel("distance from the table axis [mm]")
    ax.set_ylabel("height above the table [mm]")
    ax.set_title(
        f"angle of repose {profile['mean_deg']:.1f}° ± {profile['std_deg']:.1f}° "
        f"({profile['sectors_used']} sectors)"
    )
    ax.set_xlim(0, table_radius * 1e3 * 1.05)
    ax.set_ylim(0, max(float(top[on].max()) if on.any() else 0.0, 0.5 * table_radius) * 1.1e3)
    ax.set_aspect("equal", adjustable="box")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def volume_below(z_centre: ArrayLike, r: ArrayLike, z_plane: float) -> np.ndarray:
    """Volume [m^3] of each sphere below the plane z = z_plane (spherical caps where cut)."""
    z_centre = np.asarray(z_centre, float)
    r = np.asarray(r, float)
    h = np.clip(z_plane - (z_centre - r), 0.0, 2.0 * r)  # height of the part below the plane
    return np.pi * h * h * (3.0 * r - h) / 3.0


def _solid_in_cup(x, r, centre, cup_radius, bottom_z, rim_z):
    """Each sphere's volume [m^3] below the rim plane if its centre lies inside the cup (else
    0), with the centres' offsets dx, dy from the axis and the inside mask."""
    dx = x[:, 0] - centre[0]
    dy = x[:, 1] - centre[1]
    inside = (np.hypot(dx, dy) < cup_radius) & (x[:, 2] > bottom_z)
    return volume_below(x[:, 2], r, rim_z) * inside, dx, dy, inside


def cup_density(
    x: ArrayLike,
    r: ArrayLike,
    density: ArrayLike,
    centre: Sequence[float],
    cup_radius: float,
    bottom_z: float,
    rim_z: float,
    quadrants: bool = True,
) -> dict:
    """Bulk density [kg/m^3] of the spheres in a cup: solid mass below the rim plane of the
    particles whose centres lie inside the cup, over the cup volume pi R^2 H.

    ``density`` is the solid density per particle [kg/m^3] (array or scalar). Returns a dict
    with ``bulk_density``, ``solid_fraction``, the four quadrant values and their standard
    deviation as the spread."""
    x = np.asarray(x, float)
    r = np.asarray(r, float)
    dens = np.broadcast_to(np.asarray(density, float), r.shape)
    vol, dx, dy, inside = _solid_in_cup(x, r, centre, cup_radius, bottom_z, rim_z)
    cup = math.pi * cup_radius**2 * (rim_z - bottom_z)
    mass = float(np.sum(vol * dens))
    out = dict(
        bulk_density=mass / cup, solid_mass=mass, cup_volume=cup, particles_in_cup=int(inside.sum())
    )
    out["solid_fraction"] = float(np.sum(vol)) / cup
    if quadrants:
        q = (dx >= 0).astype(int) * 2 + (dy >= 0).astype(int)
        vals = [float(np.sum((vol * dens)[q == k])) / (cup / 4) for k in range(4)]
        out["quadrants"] = vals
        out["spread"] = float(np.std(vals, ddof=1))
    return out


def cup_zones(
    x: ArrayLike,
    r: ArrayLike,
    centre: Sequence[float],
    cup_radius: float,
    bottom_z: float,
    rim_z: float,
    band: float,
) -> dict:
    """Where a cup's solid lies: the solid volume [m^3] below the rim plane of the particles
    whose centres lie inside the cup (as :func:`cup_density` counts it), split by where each
    centre is. ``wall``: within ``band`` [m] of the side wall; ``floor``: within ``band`` of
    the floor and not in ``wall``; ``top``: within ``band`` below the rim and in neither;
    ``bulk``: the rest. Returns ``{zone: (solid volume, zone volume)}``; the solid volumes
    sum to the cup's, so a difference between two cups splits into the zones' differences."""
    if not band > 0.0:
        raise ValueError(f"band = {band!r}: must be > 0 (m)")
    x = np.asarray(x, float)
    vol, dx, dy, _ = _solid_in_cup(x, np.asarray(r, float), centre, cup_radius, bottom_z, rim_z)
    rho = np.hypot(dx, dy)
    z = x[:, 2]
    height = rim_z - bottom_z
    inner = max(cup_radius - band, 0.0)
    wall = rho >= inner
    floor = ~wall & (z < bottom_z + band)
    top = ~wall & ~floor & (z >= rim_z - band)
    bulk = ~(wall | floor | top)
    core = math.pi * inner**2
    slab = min(band, height)
    zone_volume = dict(
        wall=math.pi * (cup_radius**2 - inner**2) * height,
        floor=core * slab,
        top=core * min(band, max(height - slab, 0.0)),
    )
    zone_volume["bulk"] = math.pi * cup_radius**2 * height - sum(zone_volume.values())
    masks = dict(wall=wall, floor=floor, top=top, bulk=bulk)
    return {k: (float(np.sum(vol[m])), zone_volume[k]) for k, m in masks.items()}
