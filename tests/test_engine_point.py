"""``solver.method: point``: the specialised point Gauss-Seidel kernel (mca/point.py) against its
slow references: the line kernel's point pass (the same sums, bit for bit) and the reference
engine's kernel (mca/gauss_seidel.py, to rounding); and the method's solves against the reference's."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from dubins_nav.mca import gauss_seidel, point, relax
from dubins_nav.mca.operator import Operator
from dubins_nav.mca.solve import optimal_value
from dubins_nav.problems import inspection

from test_engine_methods import (_assert_same_passes, _inspection_chain, _small_product_chain,  # noqa: F401
                                 inspection_small)  # (a fixture)


@pytest.mark.parametrize("half", [False, True])
def test_point_kernel_gives_the_line_kernels_point_pass_bit_for_bit(inspection_small, half):
    # point.sweep against relax.sweep_stencil's point pass (exact False) along the last axis, in
    # the serial order and in wavefront tiles on 1 and 2 threads: controls chosen and held, forward,
    # backward and forward again, the mirror ends in play on the half grid
    g, chain = _inspection_chain(*inspection_small, half)
    op = Operator.of(chain)
    W, C, INV, shape, periodic = op.data
    rng = np.random.default_rng(11)
    V0 = np.where(op.terminal, chain.terminal_value.ravel(), rng.uniform(0, 50, g.size))
    serial = relax.schedule(shape, 2, "serial")
    before = numba.get_num_threads()
    try:
        for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(threads)
            tiles = relax.schedule(shape, 2, "wavefront", threads)
            _assert_same_passes(
                rng, V0, len(chain.controls),
                lambda V, p, improve, exact, forward: relax.sweep_stencil(
                    V, p, improve, op.terminal, W, C, INV, shape, periodic, op.mirror, 2, *serial, forward, exact),
                lambda V, p, improve, exact, forward: point.sweep(
                    V, p, improve, op.terminal, W, C, INV, shape, periodic, op.mirror, *tiles, forward),
                exacts=(False,))
    finally:
        numba.set_num_threads(before)


def test_point_kernel_gives_the_reference_kernels_sweep_to_rounding(inspection_small):
    # the same point Gauss-Seidel sweep as mca/gauss_seidel.py, which folds the rates at every cell:
    # values within 1e-13 relative (its weights are grouped differently) and the same controls,
    # from random values, both directions, controls chosen and held
    cfg, g = inspection_small
    chain = inspection.chain(cfg, g)
    op = Operator.of(chain)
    rng = np.random.default_rng(12)
    V0 = np.where(op.terminal, chain.terminal_value.ravel(), rng.uniform(0, 50, g.size))
    for improve in (True, False):
        V1, V2 = V0.copy(), V0.copy()
        p1 = rng.integers(0, len(chain.controls), g.size).astype(np.int8)
        p2 = p1.copy()
        for forward in (True, False):
            d1 = gauss_seidel.sweep(V1, p1, improve, *chain.kernel_args, forward)
            d2 = op.point(V2, p2, improve, forward)
            assert np.max(np.abs(V1 - V2)) <= 1e-13 * np.max(np.abs(V1))
            assert np.array_equal(p1, p2)
            assert d2 == pytest.approx(d1, rel=1e-9)


@pytest.mark.slow
def test_point_method_takes_the_reference_methods_sweeps_to_the_same_table(inspection_small):
    # value iteration by the point kernel and by the reference kernel, both lexicographic on 1
    # thread: the same number of sweeps, values within 1e-9 (tol 1e-8) and the same controls but
    # at near-ties; the mirror half by the point kernel within the tolerance of the whole grid
    cfg, g = inspection_small
    chain = inspection.chain(cfg, g)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        ref = optimal_value(chain, 1e-8, 20_000, V0=cfg.model.penalty, method="gauss-seidel")
        fast = optimal_value(chain, 1e-8, 20_000, V0=cfg.model.penalty, method="point")
    finally:
        numba.set_num_threads(before)
    assert ref.stats.converged and fast.stats.converged
    assert abs(fast.stats.sweeps - ref.stats.sweeps) <= 1
    assert np.max(np.abs(fast.V - ref.V)) < 1e-9
    assert np.mean(fast.policy != ref.policy) < 1e-3
    h, half_chain = _inspection_chain(cfg, g, True)
    half = optimal_value(half_chain, 1e-8, 20_000, V0=cfg.model.penalty, method="point")
    mirror = inspection.mirror(cfg, g)
    assert half.stats.converged
    assert np.max(np.abs(mirror.unfold(half.V, g) - ref.V.reshape(g.shape))) < 1e-7


def test_point_method_on_a_product_chain_reaches_the_reference_value():
    # 4-D chains sweep the product form's point pass: the fixed point of plain Gauss-Seidel
    chain = _small_product_chain("navigation")
    ref = optimal_value(chain, 1e-10, 50_000, method="gauss-seidel")
    fast = optimal_value(chain, 1e-10, 50_000, method="point")
    assert ref.stats.converged and fast.stats.converged
    assert np.max(np.abs(fast.V - ref.V)) < 1e-8
