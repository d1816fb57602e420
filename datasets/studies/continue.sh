#!/usr/bin/env bash
# The fidelity studies of issue 10 still to run, in the order they are worth running. Every
# command resumes (a rerun skips the rows in its CSV): rerun this script to continue.
# From the repository root:
#   nohup nice -n 10 bash datasets/studies/continue.sh > datasets/studies/continue.log 2>&1 &
# What has run is in docs/fidelity.md and datasets/studies/README.md.
set -u
PY=${PY:-python}
study() { NUMBA_NUM_THREADS=1 PYTHONPATH=${PYTHONPATH:-.} "$PY" -m dem.cli study fidelity --material AlSi10Mg --no-progress "$@"; }
# the cup's feed rate and settling speed (cheap; partly run on 21 Dec)
study --scene bulk-density --mu-r 0.15 --w-jkr 2.5e-4 --knob feed_rate --knob settle_speed --seeds 3
# the heap: a third seed, and more seeds at s = 1e-2, at the near-target point
study --scene repose --mu-r 0.15 --w-jkr 2.5e-4 --knob dt_fraction --knob e_scale \
    --ladder dt_fraction=0.2,0.4,0.7,1 --ladder e_scale=0.0003,0.001,0.003,0.01 --seeds 3
# (the cohesionless heap is left out: the quick table gives a mesa at w = 0; it needs a
# wider table first, e.g. --set table_diameter=... on both the study and its reference)
# the collapse at size ratio 30: the half-size k = 1 cup beside the full-size k = 2 one
study --scene bulk-density --mu-r 0.15 --w-jkr 2.5e-4 --knob scale --ladder scale=0.5 --set coarse_graining=1 --seeds 1
# the cohesionless cup's size trend (is the quick cup's 11 % the same without cohesion?)
study --scene bulk-density --mu-r 0.15 --w-jkr 0 --knob scale --knob coarse_graining \
    --ladder scale=0.2,0.3,0.4,0.5 --ladder coarse_graining=1.5,2,3 --seeds 3
