"""The memory model of the 4-D solves (mca/workspace.py) and the kernels that keep the solves
free of grid-sized temporaries."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dubins_nav.config import SolverConfig
from dubins_nav.mca import aitken, krylov
from dubins_nav.mca.krylov import finite_range
from dubins_nav.mca.workspace import product_solve_bytes


def test_finite_range_is_numpys_over_the_finite_entries():
    """(min, max |.|) over the finite entries, as numpy gives them from a[isfinite(a)], across
    several blocks of the parallel sum; (inf, 0) where none is finite."""
    rng = np.random.default_rng(5)
    a = rng.normal(0.0, 1e3, 3 * krylov.BLOCK + 17)
    a[[3, 5000, 9000]] = [np.inf, -np.inf, np.nan]
    finite = a[np.isfinite(a)]
    assert finite_range(a) == (finite.min(), np.abs(finite).max())
    assert finite_range(np.array([np.inf, np.nan])) == (math.inf, 0.0)


def test_the_lean_4d_solve_holds_about_ten_bytes_a_cell_of_the_grid():
    """Value and time, no BiCGSTAB, no Aitken copies, with the coarse-to-fine start: at most 22
    bytes a cell of the grid swept (the mirror half, half the grid: 11 a cell of the grid)."""
    lean = SolverConfig(krylov=False, extrapolate=False, policy_iteration=False)
    per_cell = product_solve_bytes(10**6, 4, lean, with_time=True) / 10**6
    assert 20.0 <= per_cell <= 22.0, per_cell
    assert product_solve_bytes(10**6, 4, lean, with_time=False) < 13 * 10**6


@pytest.mark.parametrize("setting, extra", [
    ({"extrapolate": True}, aitken.COPIES * 8 + 1),            # the time solve extrapolates too
    ({"krylov": True}, krylov.VECTORS * 8),                      # the time solve's BiCGSTAB vectors
])
def test_each_setting_adds_what_it_holds(setting, extra):
    """Each solver setting adds its own arrays to the peak: the Aitken copies and last policy,
    or BiCGSTAB's vectors (krylov.VECTORS float64 a cell), in the expected-time solve."""
    lean = dict(krylov=False, extrapolate=False, policy_iteration=False, coarse_levels=0)
    base = product_solve_bytes(1000, 4, SolverConfig(**lean), with_time=True)
    more = product_solve_bytes(1000, 4, SolverConfig(**{**lean, **setting}), with_time=True)
    assert more - base == 1000 * extra
