"""The input record of a scene run and its key: what makes two runs the same run.

Every run folder holds ``inputs.json``, the full record of the inputs (the powder's solid,
PSD and coefficients, every scene setting, the contact model). A folder is resumed only when
the record of the new run equals the stored one; otherwise the run is refused with the list
of the inputs that differ. The key, a short hash of the record, names the default run folder
and keys the rows of a sweep (:mod:`dem.sweep`), so that the same inputs always land in the
same place and different inputs never do.

Settings that change only what is written, not the result (checkpoint interval, VTK
interval), are left out of the record.
"""

import hashlib
import json
import math
from dataclasses import asdict, fields
from pathlib import Path

from .. import __version__
from ..errors import DemInputError

#: format tag of ``inputs.json``
INPUTS_FORMAT = "dem-inputs-1"

#: config fields that change what is written but not the result
OUTPUT_ONLY = ("checkpoint_every", "vtk_every")

#: the settings of freezing, recorded only when it is on (``freeze_speed`` not None), so
#: that a run without freezing keeps the key it had before freezing existed
FREEZE_SETTINGS = (
    "freeze_speed",
    "freeze_steps",
    "wake_force",
    "freeze_force",
    "wake_speed",
    "freeze_every",
)

#: length of the hexadecimal key
KEY_LENGTH = 12


def _canonical(value):
    """A JSON-stable form of a value: floats by ``repr`` so that 0.1 and 0.1000000001 differ
    and 1 and 1.0 are the same number."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        v = float(value)
        return repr(v) if math.isfinite(v) else str(v)
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in sorted(value.items())}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    if hasattr(value, "__dataclass_fields__"):
        return _canonical(asdict(value))
    if hasattr(value, "tolist"):
        return _canonical(value.tolist())
    raise TypeError(f"cannot record an input of type {type(value).__name__}")


def input_record(scene_name, config):
    """The full input record of a run of ``scene_name`` with ``config`` (a scene config):
    a flat dict of canonical values (every float as its ``repr``)."""
    from .config import recorded

    rec = {"scene": scene_name, "powder": _canonical(config.powder)}
    skip = ("powder",) + OUTPUT_ONLY
    if getattr(config, "freeze_speed", None) is None:
        skip += FREEZE_SETTINGS
    for f in fields(config):
        if f.name not in skip and recorded(config, f):
            rec[f.name] = _canonical(getattr(config, f.name))
    rec["contact_model"] = _canonical(config.contact_model().to_dict())
    return rec


def input_key(record):
    """Short SHA-256 hash [hex] of an input record."""
    text = json.dumps(record, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:KEY_LENGTH]


def _flatten(d, prefix=""):
    out = {}
    for k, v in d.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, name + "."))
        else:
            out[name] = v
    return out


def differences(old, new):
    """The names of the inputs that differ between two records, with both values."""
    a, b = _flatten(old), _flatten(new)
    return [(k, a.get(k), b.get(k)) for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]


def _pretty(v, other):
    """``v`` short (``%g``), or in full where the short forms of ``v`` and ``other`` agree."""
    try:
        short, short_other = f"{float(v):g}", f"{float(other):g}"
    except (TypeError, ValueError):
        return repr(v)
    return short if short != short_other else repr(float(v))


def claim_folder(out, record, fresh):
    """Make ``out`` the folder of the run with ``record``; returns True when an earlier run
    with the same inputs may be resumed from it.

    Refuses, with one line naming the differing inputs, a folder that holds another run's
    inputs, or a run whose inputs are unknown (a checkpoint or result without
    ``inputs.json``). ``fresh`` starts over: the folder's checkpoint, result and record are
    replaced. ``out`` must be a directory or not exist yet; its parent must be writable.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise DemInputError(f"--out {out}: is a file, not a folder; name a folder")
    path = out / "inputs.json"
    if not fresh and out.is_dir():
        if path.exists():
            try:
                stored = json.loads(path.read_text())["inputs"]
            except (OSError, ValueError, KeyError, TypeError) as exc:
                raise DemInputError(
                    f"{path}: unreadable input record ({exc}); use --fresh to "
                    "start this folder again, or another --out"
                ) from None
            diff = differences(stored, record)
            if diff:
                shown = ", ".join(f"{k} {_pretty(a, b)} -> {_pretty(b, a)}" for k, a, b in diff[:6])
                more = f" and {len(diff) - 6} more" if len(diff) > 6 else ""
                raise DemInputError(
                    f"{out} holds a run with other inputs ({shown}{more}); use --fresh to "
                    "replace it, or another --out"
                )
            return True
        if (out / "checkpoint.npz").exists() or (out / "result.json").exists():
            raise DemInputError(
                f"{out} holds a run with no input record (inputs.json), so "
                "it cannot be resumed safely; use --fresh, or another --out"
            )
    try:
        out.mkdir(parents=True, exist_ok=True)
        if fresh:
            for name in ("checkpoint.npz", "result.json"):
                (out / name).unlink(missing_ok=True)
        from .storage import write_json_atomic

        write_json_atomic(
            path,
            {
                "format": INPUTS_FORMAT,
                "key": input_key(record),
                "engine": f"dem {__version__}",
                "inputs": record,
            },
        )
    except OSError as exc:
        raise DemInputError(
            f"--out {out}: cannot write there ({exc.strerror or exc}); name a writable folder"
        ) from None
    return False
