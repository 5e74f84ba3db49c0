"""Execution objects: how a chunk of steps runs (style rule 13). `Serial` runs the serial
driver; `Threads` owns the thread blocks — their force accumulators, the work split, the
barrier words, the fluid's per-block deposit copies — and runs the team driver when Numba
has a thread per block, the two-region driver otherwise, and falls back to the two-region
driver for good (with a warning) when a team's handshake fails. Both hand the driver the same
named arrays, so the physics is written once (:mod:`poregrain.grains.engine`,
:mod:`poregrain.fluid.step`).
"""

from __future__ import annotations

import warnings

import numba
import numpy as np

from poregrain.fluid.layout import IP_NX, IP_NY
from poregrain.grains import engine
from poregrain.grains.parameters import I_N_FREE

from .arrays import TeamArrays
from .regions import advance_regions
from .serial import advance_serial
from .team import advance_team, deposit_size


class Serial:
    """One core: :func:`poregrain.stepping.serial.advance_serial`."""

    name = "serial"
    use_team = False

    def split(self, pairs, n_free: int) -> None:
        """Nothing to split (called after each neighbour rebuild)."""

    def advance(self, n_steps, dt, g, p, rp, ip, wall, info, fl, fluid_on, pairs) -> int:
        return advance_serial(n_steps, dt, g, p, rp, ip, wall, info, fl, fluid_on)


class Threads:
    """Several threads: one block of pairs (and of free grains) per Numba thread.

    Pairs are split into one contiguous block per thread; each block adds its forces into its
    own accumulator (no shared writes; a fixed order, so results depend on the number of
    blocks but not on timing). Block b of a team integrates the free grains its pair block
    starts from (grains are sorted by height, pairs by i), so their data stay in its cache.

    Args:
        n: number of grains (free and wall).
        blocks: thread blocks (default: Numba's thread count at construction).
    """

    name = "threads"
    #: With a fluid, block 0 of the team also solves the grid while the others compute
    #: contacts, so on the steps that solve it takes fewer pairs: (nb − 1)/nb of this many per
    #: grid node (measured best at substeps = 1 among 0–5: ≈ 4 % faster than an even split);
    #: on the other steps of a sub-stepped run the pairs are split evenly; free grains always
    #: are.
    SOLVE_PAIRS_PER_NODE = 2.0

    def __init__(self, n: int, blocks: int | None = None) -> None:
        nb = max(1, int(blocks or numba.get_num_threads()))
        self.acc = np.zeros((nb, n, 3))
        self.bounds = np.zeros(nb + 1, dtype=np.int64)
        self.gbounds = np.zeros(nb + 1, dtype=np.int64)
        self.touch = np.zeros((nb, 2), dtype=np.int64)
        self.sync = np.zeros(8 * (nb + 1), dtype=np.int64)
        self.slots = np.zeros((nb, 8))
        self.d2buf = np.zeros(n)
        self._no_deposits = np.zeros((1, 1))
        self._deposits = None
        self._fluid_key = None
        self._fluid_split = None
        #: run the one-region team driver when there is a thread per block
        self.use_team = nb > 1

    @property
    def blocks(self) -> int:
        return self.acc.shape[0]

    def split(self, pairs, n_free: int) -> None:
        """The even pair split and the team's free-grain ranges, after a neighbour rebuild."""
        nb = self.blocks
        self.bounds = np.linspace(0, pairs.m, nb + 1).astype(np.int64)
        starts = pairs.pair_i[self.bounds[1:-1]] if pairs.m else np.zeros(nb - 1, np.int64)
        tb = np.concatenate(([0], np.minimum(starts, n_free), [n_free]))
        self.gbounds = np.maximum.accumulate(tb).astype(np.int64)
        touched_ranges(pairs.pair_i, pairs.pair_j, self.bounds, n_free, self.touch)

    def team_ready(self) -> bool:
        """True when the team driver can run: enabled, and Numba has at least as many threads
        as there are blocks (otherwise the two-region driver runs, which gives the same
        result with any number of threads)."""
        return self.use_team and numba.get_num_threads() >= self.blocks

    def _fluid_arrays(self, pairs, n_free: int, nx: int, ny: int) -> TeamArrays:
        """The coupled team's split: pair ranges and the grains each pair block reaches, for
        the steps that solve the grid (block 0 lighter) and for the others (an even split),
        and the free-grain ranges: a fixed function of the pair list and the grid, so runs
        stay deterministic (at substeps = 1 every step solves)."""
        nb = self.blocks
        if self._deposits is None or self._deposits.shape[0] != nb:
            self._deposits = np.zeros((nb, deposit_size(nx, ny)))
        key = (pairs.builds, pairs.m)
        if self._fluid_key != key:
            solve = self.SOLVE_PAIRS_PER_NODE * nx * ny
            out = []
            for reduce in (solve, 0.0):
                m = pairs.m
                first = max(m / nb - reduce * (nb - 1) / nb, 0.25 * m / nb)
                cuts = np.concatenate(([0.0], first + (m - first) * np.arange(nb) / max(nb - 1, 1)))
                bounds = np.round(cuts).astype(np.int64)
                bounds[-1] = m
                touch = np.zeros((nb, 2), dtype=np.int64)
                touched_ranges(pairs.pair_i, pairs.pair_j, bounds, n_free, touch)
                out += [bounds, touch]
            grains = np.linspace(0, n_free, nb + 1).round().astype(np.int64)
            self._fluid_split = (out[0], grains, out[1], out[2], out[3])
            self._fluid_key = key
        b, gb, tc, be, te = self._fluid_split
        return TeamArrays(self.acc, b, gb, tc, be, te, self.sync, self.slots, self._deposits,
                          self.d2buf)  # fmt: skip

    def arrays(self, pairs, n_free: int, fl, fluid_on: bool) -> TeamArrays:
        if fluid_on:
            return self._fluid_arrays(pairs, n_free, int(fl.fip[IP_NX]), int(fl.fip[IP_NY]))
        return TeamArrays(self.acc, self.bounds, self.gbounds, self.touch, self.bounds,
                          self.touch, self.sync, self.slots, self._no_deposits,
                          self.d2buf)  # fmt: skip

    def advance(self, n_steps, dt, g, p, rp, ip, wall, info, fl, fluid_on, pairs) -> int:
        if self.team_ready():
            t = self.arrays(pairs, int(ip[I_N_FREE]), fl, fluid_on)
            k = advance_team(n_steps, dt, g, p, rp, ip, wall, info, fl, fluid_on, t)
            if info[0] == engine.TEAM_FAIL:
                self.team_failed()
            return k
        t = self.arrays(pairs, int(ip[I_N_FREE]), fl, False)
        return advance_regions(n_steps, dt, g, p, rp, ip, wall, info, fl, fluid_on, t)

    def team_failed(self) -> None:
        """The team's blocks did not run concurrently although there were enough threads
        (the handshake timed out): use the two-region driver from now on (same results as
        the team without a fluid, round-off differences with one; slower)."""
        self.use_team = False
        warnings.warn(
            f"poregrain: the {self.blocks} thread blocks of the one-region "
            "kernel did not run concurrently (the threads did not start within the "
            "handshake's time); using the two-region parallel kernels instead",
            RuntimeWarning,
            stacklevel=4,
        )


@numba.njit(cache=True)
def touched_ranges(pair_i, pair_j, bounds, n_free, out):
    """``out[b] = (lo, hi)``: the free grains ``lo:hi`` that pair block b can add force to
    (pairs have i < j; j beyond the free grains is a wall grain). Outside its range a
    block's accumulator is never written, so the team neither zeroes nor reads it."""
    for b in range(bounds.shape[0] - 1):
        lo = n_free
        hi = 0
        for p in range(bounds[b], bounds[b + 1]):
            i = pair_i[p]
            j = pair_j[p]
            lo = min(lo, i)
            hi = max(hi, i + 1)
            if j < n_free:
                hi = max(hi, j + 1)
        if hi < lo:
            lo = 0
            hi = 0
        out[b, 0] = lo
        out[b, 1] = hi
