"""Verlet pair lists from a cell list, periodic in x, with contact history carried over.

Pairs ``(i, j)``, ``i < j``, closer than ``R_i + R_j + skin`` are listed; wall–wall pairs are
never listed. Buffers have fixed capacity: a build that would overflow reports the count it
needed and the Python side reallocates (style rule 6). Pairs are sorted by the key
``i·N + j`` so that the tangential springs of surviving contacts are carried to the new list
by a merge.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .parameters import N_PCONST


@njit(cache=True)
def build_pairs(pos, radius, n_free, length, skin, pair_i, pair_j):
    """Fill ``pair_i``/``pair_j`` with candidate pairs; return the number found.

    If the number exceeds the capacity ``len(pair_i)``, only the first ones are stored and
    the full count is returned so the caller can reallocate and retry.
    """
    n = pos.shape[0]
    rmax = 0.0
    ymin = 1e300
    ymax = -1e300
    for i in range(n):
        if radius[i] > rmax:
            rmax = radius[i]
        if pos[i, 1] < ymin:
            ymin = pos[i, 1]
        if pos[i, 1] > ymax:
            ymax = pos[i, 1]
    cell = 2.0 * rmax + skin
    ncx = max(1, int(length / cell))
    ncy = max(1, int((ymax - ymin) / cell) + 1)
    cwx = length / ncx
    ncell = ncx * ncy
    head = np.full(ncell, -1, dtype=np.int64)
    nxt = np.empty(n, dtype=np.int64)
    cx = np.empty(n, dtype=np.int64)
    cy = np.empty(n, dtype=np.int64)
    for i in range(n):
        ix = int(pos[i, 0] / cwx)
        if ix >= ncx:
            ix = ncx - 1
        elif ix < 0:
            ix = 0
        iy = int((pos[i, 1] - ymin) / cell)
        if iy >= ncy:
            iy = ncy - 1
        cx[i] = ix
        cy[i] = iy
        c = iy * ncx + ix
        nxt[i] = head[c]
        head[c] = i
    half = 0.5 * length
    cap = pair_i.shape[0]
    count = 0
    # distinct neighbour columns (fewer than three columns: avoid visiting one twice)
    ncol = 3 if ncx >= 3 else ncx
    cols = np.empty(3, dtype=np.int64)
    for i in range(n):
        wall_i = i >= n_free
        for k in range(ncol):
            if ncx >= 3:
                cols[k] = (cx[i] + k - 1 + ncx) % ncx
            else:
                cols[k] = k
        for dyc in range(-1, 2):
            jy = cy[i] + dyc
            if jy < 0 or jy >= ncy:
                continue
            for k in range(ncol):
                j = head[jy * ncx + cols[k]]
                while j >= 0:
                    if j > i and not (wall_i and j >= n_free):
                        dx = pos[j, 0] - pos[i, 0]
                        if dx > half:
                            dx -= length
                        elif dx < -half:
                            dx += length
                        dy = pos[j, 1] - pos[i, 1]
                        cut = radius[i] + radius[j] + skin
                        if dx * dx + dy * dy < cut * cut:
                            if count < cap:
                                pair_i[count] = i
                                pair_j[count] = j
                            count += 1
                    j = nxt[j]
    return count


@njit(cache=True)
def sort_and_carry(pair_i, pair_j, m, n, old_keys, old_spring, m_old, new_keys, new_spring):
    """Sort the first ``m`` pairs by key ``i·N + j`` in place and carry springs by merging.

    ``old_keys[:m_old]`` must be sorted (they are: this function wrote them).
    """
    keys = np.empty(m, dtype=np.int64)
    for p in range(m):
        keys[p] = pair_i[p] * n + pair_j[p]
    order = np.argsort(keys)
    si = pair_i[:m].copy()
    sj = pair_j[:m].copy()
    q = 0
    for p in range(m):
        o = order[p]
        pair_i[p] = si[o]
        pair_j[p] = sj[o]
        k = keys[o]
        new_keys[p] = k
        while q < m_old and old_keys[q] < k:
            q += 1
        if q < m_old and old_keys[q] == k:
            new_spring[p] = old_spring[q]
        else:
            new_spring[p] = 0.0


class PairList:
    """Verlet pair list with per-contact tangential springs Δs [m] and overflow handling.

    Args:
        n: number of grains (walls included).
        skin: Verlet skin [m]; the list is rebuilt when any grain has moved more than
            ``skin/2`` since the last build.
        capacity: initial pair capacity (grows by 1.5× on overflow, carrying history).
    """

    def __init__(self, n: int, skin: float, capacity: int | None = None) -> None:
        self.n = n
        self.skin = float(skin)
        cap = capacity or max(64, 6 * n)
        self._alloc(cap)
        self.m = 0
        self.builds = 0

    def _alloc(self, cap: int) -> None:
        self.capacity = cap
        self.pair_i = np.zeros(cap, dtype=np.int64)
        self.pair_j = np.zeros(cap, dtype=np.int64)
        self.keys = np.zeros(cap, dtype=np.int64)
        self.spring = np.zeros(cap, dtype=np.float64)
        self.pconst = np.zeros((cap, N_PCONST), dtype=np.float64)

    def rebuild(self, pos: np.ndarray, radius: np.ndarray, n_free: int, length: float) -> None:
        """Rebuild from positions, carrying Δs of surviving pairs."""
        old_keys = self.keys[: self.m].copy()
        old_spring = self.spring[: self.m].copy()
        while True:
            m = build_pairs(pos, radius, n_free, length, self.skin, self.pair_i, self.pair_j)
            if m <= self.capacity:
                break
            self._alloc(int(1.5 * m) + 16)
        sort_and_carry(
            self.pair_i,
            self.pair_j,
            m,
            self.n,
            old_keys,
            old_spring,
            old_keys.shape[0],
            self.keys,
            self.spring,
        )
        self.m = m
        self.builds += 1

    def get_state(self) -> dict:
        return {
            "pair_i": self.pair_i[: self.m].copy(),
            "pair_j": self.pair_j[: self.m].copy(),
            "pair_spring": self.spring[: self.m].copy(),
            "pair_skin": self.skin,
        }

    def set_state(self, state: dict) -> None:
        m = int(state["pair_i"].shape[0])
        if m > self.capacity:
            self._alloc(int(1.5 * m) + 16)
        self.pair_i[:m] = state["pair_i"]
        self.pair_j[:m] = state["pair_j"]
        self.spring[:m] = state["pair_spring"]
        self.keys[:m] = self.pair_i[:m] * self.n + self.pair_j[:m]
        self.m = m


def verlet_skin(mean_radius: float, fraction: float = 0.1) -> float:
    """Default skin: a fraction of the mean radius [m]."""
    return fraction * mean_radius * 2.0 if math.isfinite(mean_radius) else 0.0
