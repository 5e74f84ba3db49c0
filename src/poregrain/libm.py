"""Element-wise math with the same bits on every CPU.

NumPy dispatches its transcendental ufuncs (``np.power`` with a non-trivial exponent,
``np.exp``, ``np.log``, ``np.sin``, …) to SIMD implementations chosen at run time: on a CPU
with AVX-512 they differ from the C library's by an ulp in a few percent of the elements
(``r**3`` on grain radii differs from ``math.pow`` in 5 % of them on an AVX-512 machine, in
none on an AVX2 one). A grain mass one ulp off is enough for a chaotic packing to end
elsewhere, so with NumPy's functions the same seed would prepare a different layer on
different machines.
The functions here evaluate element by element with the C library (``math``), as NumPy does
without AVX-512; use them for arrays that enter the dynamics (masses, volumes, the layer
thickness). Setup code only: they loop in Python.
"""

from __future__ import annotations

import itertools
import math

import numpy as np


def power(x: np.ndarray, exponent: float) -> np.ndarray:
    """``x ** exponent`` element-wise through the C library's ``pow`` (float64)."""
    a = np.asarray(x, dtype=np.float64)
    values = map(math.pow, a.ravel().tolist(), itertools.repeat(float(exponent)))
    return np.fromiter(values, dtype=np.float64, count=a.size).reshape(a.shape)
