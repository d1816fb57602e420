#!/usr/bin/env bash
# What is still to run for the fidelity study (issue 10) and the higher-fidelity datasets
# (issue 9) and the modelling differences (issue 12), in two lanes, one per core, each in
# the order its runs are worth running.
# Every command resumes (a rerun skips the rows in its CSV, and a stopped run restarts
# from its checkpoint on the machine that ran it): rerun this script to continue.
# From the repository root, one lane per core (c and d are further lanes, for issue 12):
#   nohup nice -n 10 bash datasets/studies/continue.sh a > continue-a.log 2>&1 &
#   nohup nice -n 10 bash datasets/studies/continue.sh b > continue-b.log 2>&1 &
# What has run is in docs/fidelity.md, datasets/studies/README.md and datasets/README.md.
set -u
PY=${PY:-python}
export NUMBA_NUM_THREADS=1 PYTHONPATH=${PYTHONPATH:-.}
study() { "$PY" -m dem.cli study fidelity --material AlSi10Mg --no-progress "$@"; }
data() { "$PY" datasets/regenerate.py "$@" --workers 1; }
models() { "$PY" -m dem.cli study models --material AlSi10Mg --no-progress "$@"; }
heap=(--scene repose --mu-r 0.15 --w-jkr 2.5e-4)
cup=(--scene bulk-density --mu-r 0.15 --w-jkr 2.5e-4)
case "${1:-a}" in
a)
    # the heap's third seed on the time-step and E-scale ladders
    study "${heap[@]}" --knob dt_fraction --knob e_scale \
        --ladder dt_fraction=0.2,0.4,0.7,1 --ladder e_scale=0.0003,0.001,0.003,0.01 --seeds 3
    # the cohesionless heap on a wider table (the quick table gives a mesa at w = 0)
    study --scene repose --mu-r 0.15 --w-jkr 0 --knob scale --ladder scale=1.43 --seeds 1
    # AlSi10Mg at half size: the cups first (about 1 h each on a niced core; the two-level
    # cup of the calibration needs them), then the heaps
    data alsi10mg-half --scene bulk-density
    data alsi10mg-half
    # the collapse at size ratio 30: the half-size k = 1 cup beside the full-size k = 2 one
    study "${cup[@]}" --knob scale --ladder scale=0.5 --set coarse_graining=1 --seeds 1
    # issue 12: the quick heap under each modelling difference and on LAMMPS, near the
    # targets (the cohesionless heap is a mesa on the quick table)
    models --scene repose --point 0.15,2.5e-4
    # the paper's cup itself (scale 1, k = 1; ~2.6e10 particle-steps, several sessions, it
    # resumes from its checkpoint): the size trend's extrapolation from 1/30 to 1/60 measured
    study "${cup[@]}" --knob scale --ladder scale=1 --set coarse_graining=1 --seeds 1
    ;;
b)
    # the heap's size: table scale and coarse graining at the near-target point
    study "${heap[@]}" --knob scale --knob coarse_graining \
        --ladder scale=0.7,1.43 --ladder coarse_graining=1.5,3 --seeds 2
    # the quick heaps at the half design's points (the bias between the levels)
    data alsi10mg-quick-overlap --scene repose
    # issue 12: the quick cup under each modelling difference and on LAMMPS, three seeds
    # (docs/lammps.md); Table 5's mid point later, its like-for-like cups do not settle
    # within the quick cup's 0.3 s
    models --scene bulk-density --point 0.15,0 --point 0.15,2.5e-4
    # Al2O3's half cups (its heaps form none at quick)
    data al2o3-half --scene bulk-density
    # Al2O3's quick heaps over the whole design (the first five formed no heap: does any
    # corner of the design form one?)
    data al2o3-quick --scene repose
    # issue 12 at half size, the like-for-like pair with the twist resisted by the same
    # spring in both engines (without twisting the half cup does not settle: free twists,
    # docs/lammps.md) at one seed (about an hour ours, 1.5 h on LAMMPS), then the rest of
    # the quick cups, then the half cups' other seeds and Marshall's spring
    models --scene bulk-density --base half --point 0.15,2.5e-4 \
        --variant twisting-lammps-spring --variant lammps-twisting --seeds 1
    models --scene bulk-density
    models --scene bulk-density --base half --point 0.15,2.5e-4 \
        --variant twisting-lammps-spring --variant lammps-twisting --variant twisting
    # the half pair without twisting, for the table's record: they stop as free-twist
    # stalls (their checkpoints of 24 Dec 2026 stood at t = 0.043 and 0.028 s)
    models --scene bulk-density --base half --point 0.15,2.5e-4 --variant reference \
        --variant lammps --seeds 1
    # the cohesionless cup's size trend (is the quick cup's 11 % the same without cohesion?)
    study --scene bulk-density --mu-r 0.15 --w-jkr 0 --knob scale --knob coarse_graining \
        --ladder scale=0.2,0.3,0.4,0.5 --ladder coarse_graining=1.5,2,3 --seeds 3
    # the third seed of the heap's size rungs
    study "${heap[@]}" --knob scale --knob coarse_graining \
        --ladder scale=0.7,1.43 --ladder coarse_graining=1.5,3 --seeds 3
    # the heap at the weakest cohesion that still stands in a cone on the quick table (w = 0
    # is a mesa there and on a 1.43x wider one; the quick dataset's heaps at w 6e-5 to
    # 1.2e-4 are cones of 21-36 deg)
    study --scene repose --mu-r 0.15 --w-jkr 1e-4 --knob dt_fraction --knob e_scale \
        --ladder dt_fraction=0.2,0.4,0.7,1 --ladder e_scale=0.0003,0.001,0.003,0.01 --seeds 3
    ;;
c)
    # issue 12: the quick heap on both engines, first at Table 5's mid values (where the
    # quick heaps grow columns: cheap runs, and the opening question), then near
    # the targets; the like-for-like pair and our defaults first, each difference after.
    # First the twist: under EPSD nothing resists a spin about a contact's normal, and
    # the like-for-like heaps did not settle (docs/lammps.md, "The twist")
    models --scene repose --point 0.07,2e-3 --variant twisting --variant lammps-twisting
    models --scene repose --point 0.15,2.5e-4 --variant twisting --variant lammps-twisting \
        --variant ours-default --seeds 1
    # the cup at Table 5's mid values with the twist resisted (its like-for-like cups
    # crept past the quick cup's 0.3 s), one seed, then the three seeds of both
    models --scene bulk-density --point 0.07,2e-3 --variant twisting --variant lammps-twisting \
        --seeds 1
    models --scene repose --point 0.15,2.5e-4 --variant twisting --variant lammps-twisting \
        --variant ours-default --variant reference --variant lammps
    models --scene bulk-density --point 0.07,2e-3 --variant twisting --variant lammps-twisting
    models --scene repose --point 0.07,2e-3
    models --scene repose --point 0.15,2.5e-4
    # the twist spring alone (ours with LAMMPS's spring, 24 Dec 2026: done at both points)
    models --scene bulk-density --point 0.07,2e-3 --point 0.15,2.5e-4 \
        --variant twisting-lammps-spring
    # seeds 3-5 of the quick cups where three seeds read too much (24 Dec 2026: done)
    models --scene bulk-density --point 0.07,2e-3 --point 0.15,2.5e-4 --variant reference \
        --variant lammps --variant twisting --variant lammps-twisting \
        --variant twisting-lammps-spring --seeds 6
    # LAMMPS's rolling in our engine (sds-lammps-spring): the half cup's engine gap with
    # the same deck in both engines (24 Dec 2026: seeds 0-2 run), and the quick heap
    models --scene bulk-density --base half --point 0.15,2.5e-4 --variant sds-lammps-spring
    models --scene repose --point 0.15,2.5e-4 --variant sds-lammps-spring
    # the heap at half size near the targets, the like-for-like pair with the twist on the
    # same spring in both engines, as in the half cup (24 Dec 2026: LAMMPS seeds 0-2 run,
    # 1.6-2.2 h a heap on one rank beside other runs)
    models --scene repose --base half --point 0.15,2.5e-4 --variant lammps-twisting
    ;;
d)
    # ours beside lane c's LAMMPS half heaps (70-95 min a heap under EPSD, 45-85 min
    # under sds; a session lasts 3 h, so start one at a session's beginning: a killed run
    # resumes from its checkpoint only where the run folder was kept), then our default
    # at half size (30-32 min a heap; 24 Dec 2026: seeds 0-2 of all three run)
    models --scene repose --base half --point 0.15,2.5e-4 --variant twisting-lammps-spring \
        --variant sds-lammps-spring
    models --scene repose --base half --point 0.15,2.5e-4 --variant ours-default
    # and our default half cup there (about 37 min a cup; 24 Dec 2026: seeds 0-2 run)
    models --scene bulk-density --base half --point 0.15,2.5e-4 --variant ours-default
    ;;
*)
    echo "usage: continue.sh a|b|c|d" >&2
    exit 2
    ;;
esac
