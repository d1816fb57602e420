"""Tests of dem.packing.deposit (sequential ballistic deposition).

Its speed is measured by ``benchmarks/packing.py``, not asserted here: a wall-clock bound
fails on a loaded machine for reasons that have nothing to do with the code.
"""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from dem import DemInputError, LogNormalPSD
from dem.packing import deposit

PSD = LogNormalPSD(33.95e-6, 1.23, 20e-6, 60e-6)


def _min_rel_gap(pos, r):
    """min over pairs within reach of (|x_i - x_j| - r_i - r_j) / (r_i + r_j)."""
    tree = cKDTree(pos)
    pairs = tree.query_pairs(2.0 * r.max() * 1.01, output_type="ndarray")
    s = r[pairs[:, 0]] + r[pairs[:, 1]]
    d = np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
    return float(np.min((d - s) / s)), len(pairs)


@pytest.fixture(scope="module")
def bed():
    rng = np.random.default_rng(7)
    r = 0.5 * PSD.sample(3000, rng)
    width = 0.55e-3
    pos = deposit(r, width, np.random.default_rng(11))
    return pos, r, width


def test_no_overlap_and_contacts_close(bed):
    pos, r, _ = bed
    gap, npairs = _min_rel_gap(pos, r)
    assert npairs > 0
    assert gap >= -1e-12
    # spheres stop at the 1 nm gap: the closest pair is nearly touching
    assert gap < 1e-3


def test_inside_box_and_on_floor(bed):
    pos, r, width = bed
    assert pos.shape == (r.size, 3) and np.all(np.isfinite(pos))
    for d in (0, 1):
        assert np.all(pos[:, d] - r >= 0.0) and np.all(pos[:, d] + r <= width)
    assert np.all(pos[:, 2] >= r)
    on_floor = np.isclose(pos[:, 2], r, rtol=0, atol=1e-15)
    # a bottom layer rests on the floor, and the bed is several layers deep
    assert on_floor.sum() > 0.3 * (width / (2 * r.mean())) ** 2
    assert np.max(pos[:, 2] + r) > 4 * 2 * r.mean()


def test_every_sphere_supported(bed):
    """Each sphere rests on the floor or on a sphere at the gap (it fell until it touched)."""
    pos, r, _ = bed
    tree = cKDTree(pos)
    pairs = tree.query_pairs(2.0 * r.max() + 2e-9, output_type="ndarray")
    d = np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
    touching = pairs[np.abs(d - (r[pairs[:, 0]] + r[pairs[:, 1]] + 1e-9)) < 1e-12]
    supported = np.isclose(pos[:, 2], r, rtol=0, atol=1e-15)
    supported[touching.ravel()] = True
    assert supported.all()


def test_deterministic_and_rectangular():
    r = 0.5 * PSD.sample(500, np.random.default_rng(1))
    a = deposit(r, 0.3e-3, 5, depth=0.2e-3)
    b = deposit(r, 0.3e-3, np.random.default_rng(5), depth=0.2e-3)
    c = deposit(r, 0.3e-3, 6, depth=0.2e-3)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.all(a[:, 1] + r <= 0.2e-3) and np.all(a[:, 0] + r <= 0.3e-3)
    assert _min_rel_gap(a, r)[0] >= -1e-12


def test_bad_input():
    with pytest.raises(DemInputError):
        deposit([1e-5, -1e-5], 1e-3, 0)
    with pytest.raises(DemInputError):
        deposit([1e-3], 1e-3, 0)  # wider than the box
    assert deposit([], 1e-3, 0).shape == (0, 3)
