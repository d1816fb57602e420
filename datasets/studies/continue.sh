#!/usr/bin/env bash
# The fidelity studies of issue 10, in the order they are worth running. Every command
# resumes: rerun this script to continue where it stopped. From the repository root:
#   nohup nice -n 10 bash datasets/studies/continue.sh > datasets/studies/continue.log 2>&1 &
set -u
PY=${PY:-python}
study() { NUMBA_NUM_THREADS=1 PYTHONPATH=${PYTHONPATH:-.} "$PY" -m dem.cli study fidelity --material AlSi10Mg --no-progress "$@"; }
# near AlSi10Mg's targets (rho_s 1.33 g/cm^3 at scale 0.4): time step and E scale
study --scene bulk-density --mu-r 0.15 --w-jkr 2.5e-4 --knob dt_fraction --knob e_scale --seeds 3
# nearly cohesionless
study --scene bulk-density --mu-r 0.15 --w-jkr 0 --knob dt_fraction --knob e_scale --seeds 3
# the heap at the same two points
study --scene repose --mu-r 0.15 --w-jkr 2.5e-4 --knob dt_fraction --knob e_scale --seeds 3
study --scene repose --mu-r 0.15 --w-jkr 0 --knob dt_fraction --knob e_scale --seeds 3
# size and coarse graining of the cup (the reference at k = 1 and full size is expensive)
study --scene bulk-density --mu-r 0.15 --w-jkr 2.5e-4 --knob scale --knob coarse_graining --seeds 3
