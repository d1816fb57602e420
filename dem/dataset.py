"""The sweep dataset: one CSV table per powder and fidelity, one row per scene run, in SI.

``pandas.read_csv(path)`` reads it as it is; :func:`read_dataset` also checks it: every
column of :data:`SCHEMA` present, numbers finite and in range where the row needs them,
text where text is expected. A user's own table may carry a unit in a column's header
(``w_jkr [mJ/m^2]``, ``rho_s [g/cm^3]``); it is converted to SI with pint, and a unit of the
wrong dimension is refused with the column named.

Each row is a repose run (``alpha_s_deg`` and ``alpha_s_sd_deg`` set, ``rho_s`` empty) or a
bulk-density run (the other way round). ``status`` is ``ok`` for a valid measurement, the
name of a failed validity check (``column``, ``mesa``, ``feeder_blocked``, ...) with its
``status_reason``, or ``failed`` for a run that stopped with an error.
"""

import math
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .errors import DemInputError

_POS = (0.0, math.inf, True)  # > 0
_NONNEG = (0.0, math.inf, False)  # >= 0

#: column -> (SI unit or "" for dimensionless, range (low, high, low_open) or None for text,
#: required: "always" or the scene whose ok rows need it)
SCHEMA = {
    "material": ("text", None, "always"),
    "scene": ("text", None, "always"),
    "mu_s": ("", _NONNEG, "always"),
    "mu_r": ("", _NONNEG, "always"),
    "c_res": ("", (0.0, 1.0, True), "always"),
    "w_jkr": ("J/m^2", _NONNEG, "always"),
    "e_sim": ("Pa", _POS, "always"),
    "nu": ("", (-1.0, 0.5, True), "always"),
    "rho": ("kg/m^3", _POS, "always"),
    "a_ref": ("m^2", _POS, "always"),
    "d_ref": ("m", _POS, "always"),
    "scale": ("", _POS, "always"),
    "coarse_graining": ("", (1.0, math.inf, False), "always"),
    "dt_fraction": ("", _POS, "always"),
    "feed_rate": ("kg/s", _POS, "always"),
    "seed": ("int", _NONNEG, "always"),
    "fidelity": ("text", None, "always"),
    "size_ratio": ("", _POS, "always"),
    "alpha_s_deg": ("deg", (-90.0, 90.0, False), "repose"),
    "alpha_s_sd_deg": ("deg", _NONNEG, "optional"),
    "rho_s": ("kg/m^3", _POS, "bulk-density"),
    "rho_s_sd": ("kg/m^3", _NONNEG, "optional"),
    "status": ("text", None, "always"),
    "particles": ("int", _NONNEG, "always"),
    "particle_steps": ("int", _NONNEG, "always"),
    "wall_s": ("s", _NONNEG, "always"),
    "engine_version": ("text", None, "always"),
}

#: columns the sweeps add to the schema's minimum
EXTRA = (
    "status_reason",
    "e_scale",
    "cohesion",
    "rolling",
    "damping",
    "twisting",
    "backend",
    "key",
    "point",
)

COLUMNS = tuple(SCHEMA) + EXTRA

SCENES = ("repose", "bulk-density")


class DatasetError(DemInputError):
    """A dataset file is missing a column, has a wrong unit or a bad value."""


def _split_header(name):
    """``"w_jkr [mJ/m^2]"`` -> ``("w_jkr", "mJ/m^2")``; a plain name -> ``(name, None)``."""
    name = str(name).strip()
    if name.endswith("]") and "[" in name:
        base, unit = name[:-1].split("[", 1)
        return base.strip(), unit.strip()
    return name, None


def _convert_units(frame, path):
    """Rename ``name [unit]`` columns to ``name`` with their values in the schema's SI
    unit."""
    from .units import ureg

    renames = {}
    for col in frame.columns:
        base, unit = _split_header(col)
        if unit is None:
            continue
        si = SCHEMA.get(base, ("",))[0]
        if si in ("text", "int"):
            raise DatasetError(f"{path}: column {col!r}: {base} takes no unit")
        try:
            factor = ureg.Quantity(1.0, unit).to(si or "dimensionless").magnitude
        except Exception as exc:  # pint: undefined unit or wrong dimension
            raise DatasetError(
                f"{path}: column {col!r}: unit {unit!r} cannot be read as "
                f"{si or 'dimensionless'} ({type(exc).__name__})"
            ) from None
        frame[col] = frame[col] * factor
        renames[col] = base
    return frame.rename(columns=renames)


def check_dataset(frame, path="dataset"):
    """Check a dataset table; returns it with numeric columns as numbers. Raises
    :class:`DatasetError` naming the file, the column and the first bad row."""
    import pandas as pd

    missing = [c for c in SCHEMA if c not in frame.columns]
    if missing:
        raise DatasetError(
            f"{path}: missing column{'s' if len(missing) > 1 else ''} "
            f"{', '.join(missing)} (see dem.dataset.SCHEMA)"
        )
    frame = frame.copy()
    bad_scene = ~frame["scene"].isin(SCENES)
    if bad_scene.any():
        i = int(np.flatnonzero(bad_scene.to_numpy())[0])
        raise DatasetError(
            f"{path}: row {i + 2}: scene {frame['scene'].iloc[i]!r} is not one "
            f"of {', '.join(SCENES)}"
        )
    ok = frame["status"].astype(str) == "ok"
    for col, (unit, rng, need) in SCHEMA.items():
        if rng is None:
            frame[col] = frame[col].fillna("").astype(str)
            continue
        values = pd.to_numeric(frame[col], errors="coerce")
        text_bad = values.isna() & frame[col].notna() & (frame[col].astype(str).str.strip() != "")
        if need == "always":
            needed = pd.Series(True, index=frame.index)
        elif need == "optional":
            needed = pd.Series(False, index=frame.index)
        else:
            needed = ok & (frame["scene"] == need)
        v = values.to_numpy(float)
        finite = np.isfinite(v)
        lo, hi, lo_open = rng
        inside = (v > lo if lo_open else v >= lo) & (v <= hi)
        bad = text_bad.to_numpy() | (needed.to_numpy() & ~(finite & inside)) | (finite & ~inside)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            allowed = f"{'>' if lo_open else '>='} {lo:g}" + (
                "" if hi == math.inf else f" and <= {hi:g}"
            )
            raise DatasetError(
                f"{path}: row {i + 2}, column {col}: {_show(frame[col].iloc[i])} "
                f"is not a finite number {allowed}"
                + (f" [{unit}]" if unit not in ("", "int") else "")
            )
        if unit == "int":
            if np.any(finite & (v != np.round(v))):
                i = int(np.flatnonzero(finite & (v != np.round(v)))[0])
                raise DatasetError(f"{path}: row {i + 2}, column {col}: {v[i]:g} is not an integer")
            values = values.astype("int64")
        frame[col] = values
    for col in EXTRA:
        if col not in frame.columns:
            frame[col] = ""
    return frame


def _show(value):
    try:
        return f"{float(value):g}"
    except (TypeError, ValueError):
        return repr(value)


def read_dataset(path, check=True):
    """Read a sweep dataset (CSV) into a pandas DataFrame, checked by :func:`check_dataset`
    unless ``check`` is False. Units in headers are converted to SI."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: no such dataset file")
    try:
        frame = pd.read_csv(path, keep_default_na=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise DatasetError(
            f"{path}: not a readable CSV table ({' '.join(str(exc).split())[:120]})"
        ) from None
    frame = _convert_units(frame, path)
    if not check:
        for col in COLUMNS:
            if col not in frame.columns:
                frame[col] = np.nan if SCHEMA.get(col, ("text",))[0] != "text" else ""
        return frame
    return check_dataset(frame, path)


def write_dataset(frame, path):
    """Write a dataset atomically: to a temporary file beside ``path``, then renamed over
    it, so that a crash leaves the old table or the new one, never half of one. Rows are
    sorted (material, scene, fidelity, mu_r, w_jkr, seed) so the file diffs well."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = [c for c in COLUMNS if c in frame.columns] + [
        c for c in frame.columns if c not in COLUMNS
    ]
    frame = frame[cols].sort_values(
        ["material", "scene", "fidelity", "mu_r", "w_jkr", "seed", "key"], kind="stable"
    )
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="") as f:
            frame.to_csv(f, index=False, float_format="%.10g")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


@contextmanager
def locked(path):
    """Hold an exclusive lock on ``<path>.lock`` (POSIX ``flock``) for the block, so that two
    processes appending to one dataset (two sweeps, a sweep and a study) never lose each
    other's rows. Where there is no ``fcntl`` (Windows) it only runs the block."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    lock = Path(f"{path}.lock")
    lock.parent.mkdir(parents=True, exist_ok=True)
    with open(lock, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def append_row(path, row: dict) -> None:
    """Add one run's row to the dataset at ``path`` (replacing a row of the same ``key``),
    under :func:`locked` and written atomically by :func:`write_dataset`."""
    import pandas as pd

    path = Path(path)
    with locked(path):
        t = read_dataset(path, check=False) if path.exists() else None
        if t is not None and len(t):
            t = pd.concat([t[t["key"] != row["key"]], pd.DataFrame([row])], ignore_index=True)
        else:
            t = pd.DataFrame([row])
        write_dataset(t, path)


def summary(frame, target=None):
    """A readable summary of a dataset: rows per scene and status, CPU-hours (each run has
    one core), the seed spread at points run with several seeds, the range of the valid
    outputs and, given ``target`` (a :class:`dem.powders.Powder`), whether its measured
    angle of repose and bulk density lie inside that range."""
    lines = []
    counts = frame.groupby(["scene", "status"]).size()
    lines.append(
        f"{len(frame)} rows, {frame['wall_s'].sum() / 3600:.2f} CPU-hours; "
        + ", ".join(f"{s} {st}: {n}" for (s, st), n in counts.items())
    )
    ok = frame[frame["status"] == "ok"]
    for scene, col, unit in (("repose", "alpha_s_deg", "deg"), ("bulk-density", "rho_s", "kg/m^3")):
        rows = ok[ok["scene"] == scene]
        if rows.empty:
            lines.append(f"  {scene}: no valid rows")
            continue
        spread = rows.groupby(["mu_r", "w_jkr"])[col].agg(["std", "count"])
        spread = spread[spread["count"] > 1]
        sd = "no repeated point yet"
        if len(spread):
            lo, hi = spread["count"].min(), spread["count"].max()
            seeds = f"{lo}" if lo == hi else f"{lo}-{hi}"
            sd = (
                f"seed sd {spread['std'].mean():.3g} {unit} (mean over {len(spread)} points "
                f"with {seeds} valid seeds)"
            )
        text = f"  {scene}: {col} {rows[col].min():.4g} to {rows[col].max():.4g} {unit}; {sd}"
        if target is not None:
            m = target.angle_of_repose if scene == "repose" else target.bulk_density
            inside = rows[col].min() <= m.value <= rows[col].max()
            text += (
                f"; target {m.value:g} +- {m.u95:g} "
                f"{'inside' if inside else 'OUTSIDE'} the valid range"
            )
        lines.append(text)
    return "\n".join(lines)


#: the inputs that make two runs of different sizes the same design point: every input but
#: the size knobs (scale, coarse graining) and the level's name. The feed rate is compared
#: at equal Froude number (:func:`froude_feed`), since a table that is not the paper's at
#: any scale (the quick heap's) carries its rate over that way.
SAME_POINT = (
    "material",
    "scene",
    "mu_s",
    "mu_r",
    "c_res",
    "w_jkr",
    "e_sim",
    "dt_fraction",
    "froude_feed",
    "seed",
)


def froude_feed(frame):
    """The feed rate over the scene's scale-1 diameter to the power 2.5 [kg/s/m^2.5]: equal
    for two sizes of one scene fed at the same Froude number. The scale-1 diameter is
    ``size_ratio * d_ref * coarse_graining / scale``."""
    d1 = frame["size_ratio"] * frame["d_ref"] * frame["coarse_graining"] / frame["scale"]
    return frame["feed_rate"] / d1**2.5


#: inputs some tables carry (the fidelity studies' rows), matched too when present
OPTIONAL_SAME = (
    "e_scale",
    "settle_speed",
    "freeze_speed",
    "cohesion",
    "rolling",
    "damping",
    "twisting",
    "backend",
)

#: the sub-models and the engine a row without the column ran with (the scene defaults)
MODEL_DEFAULTS = dict(
    backend="dem", damping="tsuji", rolling="cdt", cohesion="jkr-thornton", twisting="none"
)


def level_bias(frame):
    """The valid runs of the same design point and seed at two fidelity levels of different
    size, side by side.

    Two rows pair when every input of :data:`SAME_POINT` (and of :data:`OPTIONAL_SAME`
    that the table has) matches (floats to 9 significant digits, the Froude-scaled feed
    rate to 4) and their ``fidelity`` and ``size_ratio`` differ; the smaller size
    ratio is the cheap side. Returns one row per pair: ``scene, mu_r, w_jkr, seed, cheap,
    fine`` (level names), ``cheap_ratio, fine_ratio``, ``cheap_value, fine_value``
    (``alpha_s_deg`` or ``rho_s``) and ``error``: cheap minus fine, in degrees for the angle
    and in % of the fine value for the density (what the cheap level gets wrong, taking the
    fine one as right).
    """
    import pandas as pd

    cols = ["scene", "mu_r", "w_jkr", "seed", "cheap", "fine", "cheap_ratio", "fine_ratio"]
    cols += ["cheap_value", "fine_value", "error"]
    ok = frame[frame["status"] == "ok"].copy()
    if ok.empty:
        return pd.DataFrame(columns=cols)
    ok["value"] = np.where(ok["scene"] == "repose", ok["alpha_s_deg"], ok["rho_s"])
    ok["froude_feed"] = froude_feed(ok).map(lambda v: f"{v:.4g}")
    for name, default in MODEL_DEFAULTS.items():  # an older row: the column empty or absent
        if name in ok.columns:
            ok[name] = ok[name].replace("", np.nan).fillna(default)
    names = [n for n in SAME_POINT + OPTIONAL_SAME if n in ok.columns]
    text = {n: ok[n].map(lambda v: f"{v:.9g}" if isinstance(v, float) else str(v)) for n in names}
    ok["_point"] = pd.DataFrame(text).agg("|".join, axis=1)
    keep = ["_point", "scene", "mu_r", "w_jkr", "seed", "fidelity", "size_ratio", "value"]
    m = ok[keep].merge(ok[["_point", "fidelity", "size_ratio", "value"]], on="_point")
    m = m[(m["fidelity_x"] != m["fidelity_y"]) & (m["size_ratio_x"] < m["size_ratio_y"])]
    err = m["value_x"] - m["value_y"]
    err = np.where(m["scene"] == "repose", err, 100.0 * err / m["value_y"])
    out = pd.DataFrame(
        dict(
            scene=m["scene"],
            mu_r=m["mu_r"],
            w_jkr=m["w_jkr"],
            seed=m["seed"],
            cheap=m["fidelity_x"],
            fine=m["fidelity_y"],
            cheap_ratio=m["size_ratio_x"],
            fine_ratio=m["size_ratio_y"],
            cheap_value=m["value_x"],
            fine_value=m["value_y"],
            error=err,
        )
    )
    return out.sort_values(["scene", "cheap", "fine", "mu_r", "w_jkr", "seed"], ignore_index=True)


def bias_table(frame) -> str:
    """:func:`level_bias` as text: each pair of runs, then per scene and pair of levels the
    mean error ± its sd over the points (empty when no point ran at two levels)."""
    b = level_bias(frame)
    if b.empty:
        return ""
    unit = {"repose": "deg", "bulk-density": "%"}
    lines = ["bias between fidelity levels at the points both ran (cheap minus fine):"]
    for r in b.itertuples():
        lines.append(
            f"  {r.scene:<13} mu_r {r.mu_r:<8.4g} w_jkr {r.w_jkr:<10.4g} seed {r.seed}: "
            f"{r.cheap} (ratio {r.cheap_ratio:.3g}) {r.cheap_value:.4g}, {r.fine} (ratio "
            f"{r.fine_ratio:.3g}) {r.fine_value:.4g}: error {r.error:+.2f} {unit[r.scene]}"
        )
    for (scene, cheap, fine), g in b.groupby(["scene", "cheap", "fine"]):
        sd = f" +- {g['error'].std():.2f} (sd over points)" if len(g) > 1 else ""
        pairs = f"{len(g)} pair{'s' if len(g) > 1 else ''}"
        lines.append(
            f"  {scene}: {cheap} against {fine}, {pairs}: mean error "
            f"{g['error'].mean():+.2f}{sd} {unit[scene]}"
        )
    return "\n".join(lines)
