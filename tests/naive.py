"""Slow, obviously correct reference implementations that the kernels are tested against."""

import numpy as np


def brute_force_pairs(x, r, reach):
    """All pairs (i, j), i < j, whose surfaces are closer than ``reach`` [m]: O(N^2)."""
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=-1)
    lim = r[:, None] + r[None, :] + reach
    i, j = np.nonzero(np.triu(d < lim, k=1))
    return sorted(zip(i.tolist(), j.tolist()))


def revolved_surface_points(centre, axis, s0, r0, s1, r1, n_seg=400, n_phi=720):
    """Points sampled densely on a revolved segment (s0, r0)-(s1, r1) about ``axis``."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    e1 = np.cross(axis, [1.0, 0.0, 0.0])
    if np.linalg.norm(e1) < 1e-6:
        e1 = np.cross(axis, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    t = np.linspace(0.0, 1.0, n_seg)[:, None]
    phi = np.linspace(0.0, 2 * np.pi, n_phi, endpoint=False)[None, :]
    s = s0 + t * (s1 - s0)
    rad = r0 + t * (r1 - r0)
    pts = (
        np.asarray(centre, float)[None, None, :]
        + s[..., None] * axis
        + rad[..., None] * (np.cos(phi)[..., None] * e1 + np.sin(phi)[..., None] * e2)
    )
    return pts.reshape(-1, 3)
