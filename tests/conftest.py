"""Test configuration.

The DEM tests run the generic (run-time branching) step, compiled once for every contact
model, instead of one specialised step per combination: the physics code is the same source,
and this keeps numba compilation in the default suite to one step. ``test_dem_engine`` checks
the specialised step separately (compiled-out sub-models, identical results).
"""

import dem.simulation

dem.simulation.SPECIALISE = False
