"""A team of threads inside one parallel region: atomics, a spin barrier and a safe join
(used by :mod:`poregrain.stepping.team`).

Numba's ``prange`` starts a parallel region per loop; a multi-threaded step built from two
regions pays two start-ups and two thread hand-offs (measured ≈ 1.8 µs each here, plus the
serial code between them). A *team* kernel instead opens one region for a whole chunk of
steps — ``for b in prange(nb)`` with ``nb`` equal to the number of threads, block ``b`` one
thread — and separates the phases of a step with the spin barrier below (≈ 0.2 µs).

The barrier is built on acquire/release atomics (LLVM ``load atomic``/``store atomic``), so
the phases' plain writes are visible to every block after it; it does not rely on the
hardware's memory model. A team needs its ``nb`` blocks to run *concurrently*: if the
runtime ran them one after another (fewer threads than blocks), a barrier would wait
forever. :func:`team_join` therefore starts every team with a bounded handshake; when some
block does not arrive in time, every block returns without doing work and the caller falls
back to the two-region kernels.

``sync`` is an int64 array of ``8 * (nb + 1)`` entries, zeroed before the region starts:
entry ``8 b`` is block b's barrier generation, ``8 b + 1`` its arrival, ``8 b + 2`` its vote
(one cache line per block); entry ``8 nb`` is the abort flag, and the entries after it are
free for the kernel's results. A block that gives up at the handshake raises the flag, and
a barrier that sees it returns False, so that even a block that went on (one descheduled
for seconds at the handshake) cannot wait forever.
"""

from __future__ import annotations

import platform

from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

# spins (each a CPU pause, ≈ 23 ns here) a block waits for the others in each round of the
# handshake: ≈ 1.5 s, far beyond a thread's start-up or a scheduler time slice
JOIN_SPINS = 1 << 26

_X86 = platform.machine().lower() in ("x86_64", "amd64", "i386", "i686")


def _element_pointer(context, builder, aryty, array, index):
    ary = context.make_array(aryty)(context, builder, array)
    return cgutils.get_item_pointer(context, builder, aryty, ary, [index])


@intrinsic
def load_acquire(typingctx, arr, idx):
    """``arr[idx]`` (int64, C-contiguous 1D) read with acquire ordering."""
    sig = types.int64(arr, idx)

    def codegen(context, builder, signature, args):
        ptr = _element_pointer(context, builder, signature.args[0], args[0], args[1])
        return builder.load_atomic(ptr, "acquire", 8)

    return sig, codegen


@intrinsic
def store_release(typingctx, arr, idx, val):
    """``arr[idx] = val`` (int64) written with release ordering."""
    sig = types.void(arr, idx, val)

    def codegen(context, builder, signature, args):
        ptr = _element_pointer(context, builder, signature.args[0], args[0], args[1])
        value = context.cast(builder, args[2], signature.args[2], types.int64)
        builder.store_atomic(value, ptr, "release", 8)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def cpu_relax(typingctx):
    """A spin-wait hint (x86 ``pause``; nothing elsewhere)."""
    sig = types.void()

    def codegen(context, builder, signature, args):
        if _X86:
            fnty = ir.FunctionType(ir.VoidType(), [])
            fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.x86.sse2.pause")
            builder.call(fn, [])
        return context.get_dummy_value()

    return sig, codegen


@njit(cache=True)
def barrier(sync, b, nb, generation):
    """Block ``b`` arrives at barrier number ``generation`` (1, 2, … within a team) and waits
    until all ``nb`` blocks have arrived; False if the team was aborted."""
    store_release(sync, 8 * b, generation)
    for u in range(nb):
        while load_acquire(sync, 8 * u) < generation:
            if load_acquire(sync, 8 * nb) != 0:
                return False
            cpu_relax()
    return True


@njit(inline="always")
def _give_up(sync, nb):
    store_release(sync, 8 * nb, 1)
    return False


@njit(cache=True)
def team_join(sync, b, nb):
    """Handshake at the start of a team; True when all ``nb`` blocks run concurrently.

    Two rounds: arrive (bounded wait for all), then vote on what each block saw (bounded
    wait for all votes). A block goes on only if every block voted "all arrived", so either
    every block goes on or none does."""
    store_release(sync, 8 * b + 1, 1)
    ok = True
    for u in range(nb):
        spins = 0
        while load_acquire(sync, 8 * u + 1) < 1:
            cpu_relax()
            spins += 1
            if spins > JOIN_SPINS:
                ok = False
                break
        if not ok:
            break
    store_release(sync, 8 * b + 2, 2 if ok else 1)
    for u in range(nb):
        spins = 0
        vote = load_acquire(sync, 8 * u + 2)
        while vote == 0:
            cpu_relax()
            spins += 1
            if spins > JOIN_SPINS:
                return _give_up(sync, nb)
            vote = load_acquire(sync, 8 * u + 2)
        if vote != 2:
            return _give_up(sync, nb)
    return True
