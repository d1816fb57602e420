"""Cell list + Verlet pair list with a skin, for polydisperse spheres.

The pair list is a half list in CSR form: the pairs of particle i (all with j > i) occupy
``row[i]:row[i+1]`` of ``pj``, sorted by j. A pair is listed when the gap between the two
surfaces is below ``reach`` (the skin plus any attraction range). A reverse index (``rev_row``,
``rev``) lists, for each particle j, the pairs where it is the second member, in pair order,
so that forces can be gathered per particle in a fixed order (deterministic for any number of
threads). Contact history is carried over from the old list by pair identity (i, j).
"""

import numpy as np
from numba import njit, prange

from .ids import PARALLEL


@njit(cache=True)
def _cell_coords(x, lo, inv_cell, dims):
    n = x.shape[0]
    cc = np.empty((n, 3), dtype=np.int64)
    for i in range(n):
        for d in range(3):
            c = int(np.floor((x[i, d] - lo[d]) * inv_cell))
            cc[i, d] = min(max(c, 0), dims[d] - 1)
    return cc


@njit(cache=True)
def _bin(cc, dims):
    """Counting sort of particles into cells: (cell_start, cell_items)."""
    n = cc.shape[0]
    ncell = dims[0] * dims[1] * dims[2]
    start = np.zeros(ncell + 1, dtype=np.int64)
    lin = np.empty(n, dtype=np.int64)
    for i in range(n):
        lin[i] = (cc[i, 0] * dims[1] + cc[i, 1]) * dims[2] + cc[i, 2]
        start[lin[i] + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    items = np.empty(n, dtype=np.int64)
    for i in range(n):
        items[fill[lin[i]]] = i
        fill[lin[i]] += 1
    return start, items


@njit(cache=True)
def _scan(i, x, r, reach, cc, dims, start, items, out, base):
    """Count (out is None-like: base < 0) or write the partners j > i of particle i."""
    cnt = 0
    xi = x[i, 0]
    yi = x[i, 1]
    zi = x[i, 2]
    for a in range(max(cc[i, 0] - 1, 0), min(cc[i, 0] + 2, dims[0])):
        for b in range(max(cc[i, 1] - 1, 0), min(cc[i, 1] + 2, dims[1])):
            for c in range(max(cc[i, 2] - 1, 0), min(cc[i, 2] + 2, dims[2])):
                cell = (a * dims[1] + b) * dims[2] + c
                for q in range(start[cell], start[cell + 1]):
                    j = items[q]
                    if j <= i:
                        continue
                    dx = x[j, 0] - xi
                    dy = x[j, 1] - yi
                    dz = x[j, 2] - zi
                    lim = r[i] + r[j] + reach
                    if dx * dx + dy * dy + dz * dz < lim * lim:
                        if base >= 0:
                            out[base + cnt] = j
                        cnt += 1
    return cnt


@njit(cache=True, parallel=PARALLEL)
def build_pairs(x, r, reach, lo, cell, dims):
    """Half Verlet list: (row, pj). ``cell`` [m] must be >= 2 max(r) + reach."""
    n = x.shape[0]
    cc = _cell_coords(x, lo, 1.0 / cell, dims)
    start, items = _bin(cc, dims)
    counts = np.zeros(n, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int64)
    for i in prange(n):
        counts[i] = _scan(i, x, r, reach, cc, dims, start, items, dummy, -1)
    row = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        row[i + 1] = row[i] + counts[i]
    pj = np.empty(row[n], dtype=np.int64)
    for i in prange(n):
        _scan(i, x, r, reach, cc, dims, start, items, pj, row[i])
        # insertion sort of the (short) row by j
        for p in range(row[i] + 1, row[i + 1]):
            v = pj[p]
            q = p - 1
            while q >= row[i] and pj[q] > v:
                pj[q + 1] = pj[q]
                q -= 1
            pj[q + 1] = v
    return row, pj


@njit(cache=True)
def reverse_index(row, pj, n):
    """For each particle j the pairs (i, j) in which it is the second member, in pair order."""
    rev_row = np.zeros(n + 1, dtype=np.int64)
    for p in range(pj.shape[0]):
        rev_row[pj[p] + 1] += 1
    for j in range(n):
        rev_row[j + 1] += rev_row[j]
    fill = rev_row[:-1].copy()
    rev = np.empty(pj.shape[0], dtype=np.int64)
    for p in range(pj.shape[0]):
        rev[fill[pj[p]]] = p
        fill[pj[p]] += 1
    return rev_row, rev


@njit(cache=True, inline="always")
def find_in_row(pj, lo, hi, j):
    """The index of ``j`` in the sorted slice ``pj[lo:hi]`` of a pair row (binary search),
    or -1 when it is not there."""
    end = hi
    while lo < hi:
        mid = (lo + hi) // 2
        if pj[mid] < j:
            lo = mid + 1
        else:
            hi = mid
    return lo if lo < end and pj[lo] == j else -1


@njit(cache=True)
def kept_pairs(row, pj, new_index):
    """The number of pairs whose two particles both survive (new_index >= 0)."""
    keep = 0
    for i in range(row.shape[0] - 1):
        if new_index[i] >= 0:
            for p in range(row[i], row[i + 1]):
                if new_index[pj[p]] >= 0:
                    keep += 1
    return keep


@njit(cache=True, parallel=PARALLEL)
def carry_history(old_row, old_pj, old_hist, old_active, row, pj, hist, active):
    """Copy each surviving pair's history and contact flag from the old list to the new one."""
    n = row.shape[0] - 1
    n_old = old_row.shape[0] - 1
    for i in prange(min(n, n_old)):
        lo0 = old_row[i]
        hi0 = old_row[i + 1]
        for p in range(row[i], row[i + 1]):
            k = find_in_row(old_pj, lo0, hi0, pj[p])
            if k >= 0:
                active[p] = old_active[k]
                for c in range(hist.shape[1]):
                    hist[p, c] = old_hist[k, c]


@njit(cache=True)
def remap_pairs(row, pj, hist, active, new_index):
    """Drop the pairs of deleted particles (new_index < 0) and renumber the rest, keeping the
    history. ``new_index`` must be increasing over surviving particles (order is kept)."""
    n_old = row.shape[0] - 1
    n_new = 0
    for i in range(n_old):
        if new_index[i] >= 0:
            n_new += 1
    keep = kept_pairs(row, pj, new_index)
    nrow = np.zeros(n_new + 1, dtype=np.int64)
    npj = np.empty(keep, dtype=np.int64)
    nhist = np.zeros((keep, hist.shape[1]))
    nact = np.zeros(keep, dtype=np.uint8)
    q = 0
    for i in range(n_old):
        ni = new_index[i]
        if ni < 0:
            continue
        for p in range(row[i], row[i + 1]):
            nj = new_index[pj[p]]
            if nj >= 0:
                npj[q] = nj
                nact[q] = active[p]
                for c in range(hist.shape[1]):
                    nhist[q, c] = hist[p, c]
                q += 1
        nrow[ni + 1] = q
    return nrow, npj, nhist, nact


@njit(cache=True)
def remap_values(row, pj, vals, new_index):
    """The rows of ``vals`` (per-pair values) of the pairs :func:`remap_pairs` keeps, in its
    order."""
    n_old = row.shape[0] - 1
    keep = kept_pairs(row, pj, new_index)
    out = np.zeros((keep, vals.shape[1]))
    q = 0
    for i in range(n_old):
        if new_index[i] < 0:
            continue
        for p in range(row[i], row[i + 1]):
            if new_index[pj[p]] >= 0:
                for c in range(vals.shape[1]):
                    out[q, c] = vals[p, c]
                q += 1
    return out
