"""The scenes by name, and their smoke-test sizes."""

from .bulk_density import BulkDensity, BulkDensityConfig
from .repose import Repose, ReposeConfig

#: scene name -> (scene class, config class); ``dem run <name>`` and ``dem sweep --scene``
SCENES = {"repose": (Repose, ReposeConfig), "bulk-density": (BulkDensity, BulkDensityConfig)}

#: smoke-test sizes (``dem run <scene> --quick``, the ``quick`` sweep fidelity and the
#: tests): radii x 2 (w_jkr x 4); a 1.4 mm table (~20 particles wide) under an orifice of
#: 0.35 mm (the paper's ratio to the table) 2.4 mm up, fed at 5 mg/s; a cup of 0.3 x the
#: paper's size fed 2.5 x faster than the default. These values key the shipped ``quick``
#: datasets: changing one changes those runs' keys.
QUICK = {
    "repose": dict(
        table_diameter=1.4e-3,
        orifice_diameter=0.35e-3,
        orifice_height=2.4e-3,
        coarse_graining=2.0,
        feed_rate=5e-6,
        growth_window=0.005,
        max_time=0.8,
        chunk=500,
        settle_speed=0.01,
    ),
    "bulk-density": dict(
        scale=0.3, coarse_graining=2.0, feed_rate=5e-4, max_time=0.3, chunk=500, settle_speed=0.01
    ),
}
