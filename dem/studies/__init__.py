"""Studies of the engine itself (issue 10): stability on stiff and extreme cases
(:mod:`~dem.studies.stability`) and error against run time (:mod:`~dem.studies.fidelity`,
:mod:`~dem.studies.report`). ``dem study stability`` and ``dem study fidelity`` run them.
"""
