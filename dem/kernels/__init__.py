"""Stateless numba kernels of the DEM engine.

Everything in this sub-package takes arrays, floats and integer model ids only; the Python
classes in :mod:`dem` validate inputs and derive the parameter tables passed in here.
Model ids are passed as numba literals, so every combination of sub-models compiles its own
step in which the unused sub-models are absent (see :mod:`dem.models`).
"""
