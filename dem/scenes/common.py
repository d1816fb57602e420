"""Old import path of what the scenes share, kept so that ``from dem.scenes.common import
...`` goes on working; each name now lives in a module of its own (see :mod:`dem.scenes`)."""

from .config import SceneConfig
from .feeder import Feeder
from .powder import PowderSpec, alsi10mg, powder_spec
from .progress import compile_notice
from .scene import Scene
from .signals import Interrupted, StopSignals
from .storage import load_checkpoint, read_result, write_json_atomic

__all__ = [
    "Feeder",
    "Interrupted",
    "PowderSpec",
    "Scene",
    "SceneConfig",
    "StopSignals",
    "alsi10mg",
    "compile_notice",
    "load_checkpoint",
    "powder_spec",
    "read_result",
    "write_json_atomic",
]
