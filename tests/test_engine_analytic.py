"""The engine on problems with known answers.

The closed forms of a pure drift (travel time, discounted cost, an absorbing end's outside
value) are checked for every solver method in test_engine_methods.py, its gauss-seidel case the
same sweeps as ``optimal_value``'s defaults here; the two-block product problem is kept here too,
its plain sweeps (no extrapolation) differing from that file's gauss-seidel case."""

import numpy as np
import pytest

from dubins_nav.grid import Axis, Grid
from dubins_nav.mca import BlockModel, build_chain, chain_law, optimal_value

MU, S, L = 0.3, 0.5, 2.0  # drift, variance rate, interval length


def exact_exit(x):
    """1-D Brownian motion dX = MU dt + sqrt(S) dW on (0, L): exit time and P(exit at L)."""
    p = (1 - np.exp(-2 * MU * x / S)) / (1 - np.exp(-2 * MU * L / S))
    return (L * p - x) / MU, p


def brownian_chain(n, cost, right_value):
    g = Grid((Axis.span("x", 0.0, L, n),))
    term = np.zeros(n, bool)
    term[[0, -1]] = True
    tv = np.zeros(n)
    tv[-1] = right_value
    blk = BlockModel(0, 1, (np.full((1, n), MU),), (np.full((1, n), S),), cost=cost)
    return g, build_chain(g, [blk], [0.0], term, tv)


def test_brownian_exit_time_matches_closed_form_with_error_shrinking_in_h():
    errors = []
    for n in (41, 81):
        g, ch = brownian_chain(n, cost=1.0, right_value=0.0)
        res = optimal_value(ch, 1e-11, 10**6)
        assert res.stats.converged
        T, _ = exact_exit(g.axes[0].coords())
        errors.append(np.max(np.abs(res.V - T)))
    # upwind drift gives first order: halving h about halves the error
    assert errors[0] < 0.06 and errors[1] < 0.03
    assert 1.7 < errors[0] / errors[1] < 2.3


def test_brownian_exit_probability_matches_closed_form():
    errors = []
    for n in (41, 81):
        g, ch = brownian_chain(n, cost=0.0, right_value=1.0)
        res = optimal_value(ch, 1e-12, 10**6)
        _, P = exact_exit(g.axes[0].coords())
        errors.append(np.max(np.abs(res.V - P)))
    assert errors[0] < 0.01 and errors[1] < errors[0] * 0.6


def test_two_block_product_problem_equals_its_one_dimensional_factor():
    """x: the Brownian exit problem (block 1); y: a periodic axis with its own drift and noise
    (block 2) that never ends the game. The expected time per x-move is 1/Q_x whatever y does,
    so the 2-D table equals the 1-D one in every y row."""
    n, m = 41, 12
    g1, ch1 = brownian_chain(n, cost=1.0, right_value=0.0)
    T1 = optimal_value(ch1, 1e-11, 10**6).V
    g = Grid((g1.axes[0], Axis.angle("y", m)))
    term = np.zeros((n, m), bool)
    term[[0, -1], :] = True
    bx = BlockModel(0, 1, (np.full((1, n), MU),), (np.full((1, n), S),), cost=1.0)
    y = g.axes[1].coords()
    by = BlockModel(1, 2, (np.sin(y)[None, :] + 0.3,), (np.full((1, m), 0.2),))
    res = optimal_value(build_chain(g, [bx, by], [0.0], term, 0.0), 1e-11, 10**6)
    assert res.stats.converged
    assert np.max(np.abs(res.V - T1[:, None])) < 1e-7


def test_probabilities_are_nonnegative_and_sum_to_one(small_inspection_solution):
    _, grid, chain, sol = small_inspection_solution
    targets, probs, dt = chain_law(chain, sol.value.policy)
    free = ~chain.terminal.ravel()
    assert probs[free].min() >= 0.0
    assert np.max(np.abs(probs[free].sum(axis=1) - 1.0)) < 1e-12
    assert np.all(dt[free] > 0)


def test_periodic_moves_wrap_around_the_seam(small_inspection_solution):
    _, grid, chain, sol = small_inspection_solution
    targets, _, _ = chain_law(chain, sol.value.policy)
    shape = grid.shape
    cell = (5, 0, 3)  # phi at -pi: the downward phi move lands on the last phi point
    i = np.ravel_multi_index(cell, shape)
    assert targets[i, 2] == np.ravel_multi_index((5, shape[1] - 1, 3), shape)
    cell = (5, 4, shape[2] - 1)  # alpha at its last point: the upward move lands on -pi
    i = np.ravel_multi_index(cell, shape)
    assert targets[i, 5] == np.ravel_multi_index((5, 4, 0), shape)
    # the r axis reflects at R_max: the upward r move from the last row stays in the cell
    i = np.ravel_multi_index((shape[0] - 1, 4, 3), shape)
    assert targets[i, 1] == i


def test_solution_satisfies_the_bellman_equation_of_the_unfolded_chain(small_inspection_solution):
    """The kernels fold reflected moves and absorbing ends into per-block data; check the fixed
    point against the chain's law computed independently from the raw rates."""
    cfg, grid, chain, sol = small_inspection_solution
    V = sol.value.V.ravel()
    best = np.full(grid.size, np.inf)
    for u in range(len(chain.controls)):
        targets, probs, dt = chain_law(chain, np.full(grid.size, u))
        cont = np.where(targets >= 0, V[np.maximum(targets, 0)], 0.0)
        best = np.minimum(best, dt + (probs * cont).sum(axis=1))
    free = ~chain.terminal.ravel()
    assert np.max(np.abs(best[free] - V[free])) < 1e-6


def test_gauss_seidel_orders_agree(small_inspection):
    from dubins_nav.problems import inspection

    cfg, _ = small_inspection
    grid = inspection.grid(cfg)
    ch = inspection.chain(cfg, grid)
    a = optimal_value(ch, 1e-9, 10**6, V0=cfg.model.penalty, order="lexicographic")
    b = optimal_value(ch, 1e-9, 10**6, V0=cfg.model.penalty, order="zebra")
    assert a.stats.converged and b.stats.converged
    assert np.max(np.abs(a.V - b.V)) < 1e-5


def test_unconverged_solve_is_reported_as_such():
    g, ch = brownian_chain(81, cost=1.0, right_value=0.0)
    res = optimal_value(ch, 1e-12, 50)
    assert not res.stats.converged and res.stats.sweeps == 50 and res.stats.residual > 1e-12


def test_chain_refuses_a_grid_that_does_not_fit_in_memory():
    from dubins_nav.mca import GridTooLarge

    g = Grid((Axis.span("a", 0, 1, 4000), Axis.angle("b", 4000), Axis.angle("c", 4000)))
    blk = BlockModel(0, 3, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    with pytest.raises(GridTooLarge, match="GiB"):
        build_chain(g, [blk], [0.0], np.zeros(1, bool), 0.0)
