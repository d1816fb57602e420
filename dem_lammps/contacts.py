"""The geometric contact count both engines' results are compared by."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def count_contacts(positions: npt.ArrayLike, radii: npt.ArrayLike, tol: float = 0.0) -> int:
    """Number of particle-particle pairs with ``|x_i - x_j| < r_i + r_j + tol``
    (walls excluded); contacts per particle are ``2 * count / N``."""
    from scipy.spatial import cKDTree  # noqa: PLC0415

    pos = np.asarray(positions, dtype=float)
    r = np.asarray(radii, dtype=float)
    tree = cKDTree(pos)
    pairs = tree.query_pairs(2.0 * r.max() + tol, output_type="ndarray")
    if len(pairs) == 0:
        return 0
    d = np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
    return int(np.count_nonzero(d < r[pairs[:, 0]] + r[pairs[:, 1]] + tol))
