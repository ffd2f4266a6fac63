"""Angles mapped into [-pi, pi) (radians): one formula for numpy arrays and the compiled loops.

``(a + pi) mod 2 pi - pi`` with the floor modulo (numpy's ``%`` on arrays, Python's on floats in
numba), so a compiled loop and the numpy code wrap an angle to the same bits.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi


def _wrap(a):
    return (a + math.pi) % TWO_PI - math.pi


wrap_scalar = njit(cache=True, inline="always")(_wrap)
wrap_scalar.__doc__ = "One angle (float, rad) into [-pi, pi), compiled (numba)."


def wrap(angle):
    """Angles (array-like, rad) mapped into [-pi, pi)."""
    return _wrap(np.asarray(angle, dtype=float))
