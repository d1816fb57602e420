"""Stateless numba kernels of the DEM engine.

Everything in this sub-package takes arrays, floats and integer model ids only; the Python
classes in :mod:`dem` validate inputs and derive the parameter tables passed in here.
The sub-models are registered one module per slot (:mod:`.registry`); their ids arrive as one
numba literal, so every combination of sub-models compiles its own step in which the unused
sub-models are absent (see :mod:`dem.models`).
"""

import hashlib
from pathlib import Path


def _drop_stale_cache():
    """numba keys a cached function on its own file only; a step that inlines an edited
    callee from another file would load stale machine code. The kernels therefore share one
    fingerprint of all their sources: when it changes, their cache is dropped."""
    here = Path(__file__).parent
    cache = here / "__pycache__"
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sorted(here.glob("*.py"))))
    stamp = cache / "kernels.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
            f.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:  # a read-only install: numba then cannot cache here either
        pass


_drop_stale_cache()
