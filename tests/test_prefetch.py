"""The prefetch hint (mca/prefetch.py): it changes no value, even out of range, and compiles to the
machine's prefetch instruction."""

from __future__ import annotations

import platform

import numpy as np
import pytest
from numba import njit

from dubins_nav.mca.prefetch import prefetch


@njit
def _sum_with_hints(a, W, ahead):
    s = 0.0
    for i in range(a.shape[0]):
        prefetch(a, i + ahead)           # past the end for the last ``ahead`` cells
        prefetch(W, 18 * i)              # a 3-D array by its flat index
        s += a[i] * W.ravel()[18 * i % W.size]
    return s


@njit
def _sum_plain(a, W):
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * W.ravel()[18 * i % W.size]
    return s


def test_prefetch_changes_no_value_even_beyond_the_array():
    rng = np.random.default_rng(3)
    a = rng.uniform(size=1000)
    W = rng.uniform(size=(1000, 3, 6))
    ref = _sum_plain(a, W)
    for ahead in (0, 16, 10_000):
        assert _sum_with_hints(a, W, ahead) == ref     # bit for bit


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="x86-64 instruction name")
def test_prefetch_compiles_to_the_prefetch_instruction():
    a = np.zeros(64)
    _sum_with_hints(a, np.zeros((64, 3, 6)), 8)
    asm = next(iter(_sum_with_hints.inspect_asm().values()))
    assert asm.count("prefetcht0") >= 2


def test_prefetch_refuses_what_it_cannot_address():
    @njit
    def hint_strided(a):
        prefetch(a[::2], 0)

    with pytest.raises(Exception, match="prefetch"):
        hint_strided(np.zeros(8))
