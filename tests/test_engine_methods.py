"""Every solver method on problems with known answers, against each other, and honest stopping.

The reference is plain Gauss-Seidel (``solver.method: gauss-seidel``, the engine the project
started from); ``point`` the same point sweeps by the kernel of mca/point.py; ``line`` solves each
line of the periodic axes exactly per sweep (mca/relax.py). The line method evaluates a fixed policy by
BiCGSTAB over its sweep pairs first (``solver.krylov``, mca/krylov.py) and solves for the value by
policy iteration with those evaluations (``solver.policy_iteration``); ``line+vi`` by plain value
iteration, its evaluations still BiCGSTAB's; ``line+sweeps`` by plain line sweeps alone.
"""

from __future__ import annotations

import dataclasses

import numba
import numpy as np
import pytest

from dubins_nav import config
from dubins_nav.config import SolverConfig
from dubins_nav.grid import Axis, Grid
from dubins_nav.mca import BlockModel, End, build_chain
from dubins_nav.mca.stopping import error_estimate
from dubins_nav.mca.relax import solve_line, solve_lines
from dubins_nav.pipeline import _solve, solve_min_time
from dubins_nav.progress import SweepProgress
from dubins_nav.problems import inspection, tailchase

from conftest import ROOT, SMALL_INSPECTION
from test_engine_analytic import MU, S, L, exact_exit

METHODS = ["gauss-seidel", "point", "line"]


def solve(chain_for, grid, method, tol, improve=True, V0=None, policy=None, max_sweeps=10**6,
          stop="residual", time=False):
    """A solve through the pipeline's dispatch, as ``dubins-nav solve`` runs it."""
    method, _, extra = method.partition("+")
    # the reference and the extras without modified policy iteration, as measured; no extra: the
    # default engine; "+vi": plain value iteration (the evaluations still by BiCGSTAB); "+sweeps":
    # evaluations by plain line sweeps alone (solver.krylov off)
    cfg = SolverConfig(method=method, stop=stop, tol=tol, max_sweeps=max_sweeps, krylov=extra != "sweeps",
                       policy_iteration=not extra,
                       policy_sweeps=0 if method == "gauss-seidel" or extra else SolverConfig().policy_sweeps)
    return _solve(chain_for, grid, cfg, improve, V0, policy, tol, None, time=time)


def brownian(n, cost, right_value):
    def chain_for(g):
        m = g.axes[0].n
        term = np.zeros(m, bool)
        term[[0, -1]] = True
        tv = np.zeros(m)
        tv[-1] = right_value
        blk = BlockModel(0, 1, (np.full((1, m), MU),), (np.full((1, m), S),), cost=cost)
        return build_chain(g, [blk], [0.0], term, tv)
    return chain_for, Grid((Axis.span("x", 0.0, L, n),))


# ---------------------------------------------------------------- the analytic suite, every method

@pytest.mark.parametrize("method", METHODS)
def test_exit_time_and_probability_match_closed_form(method):
    chain_for, g = brownian(81, 1.0, 0.0)
    T = solve(chain_for, g, method, 1e-11)
    chain_for, g = brownian(81, 0.0, 1.0)
    P = solve(chain_for, g, method, 1e-12)
    T_exact, P_exact = exact_exit(g.axes[0].coords())
    assert T.stats.converged and P.stats.converged
    assert np.max(np.abs(T.V - T_exact)) < 0.03   # first order in h (test_engine_analytic)
    assert np.max(np.abs(P.V - P_exact)) < 0.006


# a fixed policy's evaluation (the expected-time tables): the Krylov phase of the line method and
# the plain sweeps of every method
EVAL_METHODS = ["gauss-seidel", "point", "line", "line+sweeps"]


@pytest.mark.parametrize("method", EVAL_METHODS)
def test_fixed_policy_exit_time_and_probability_match_closed_form(method):
    zero = np.zeros(81, np.int8)
    chain_for, g = brownian(81, 1.0, 0.0)
    T = solve(chain_for, g, method, 1e-11, improve=False, V0=0.0, policy=zero, stop="error")
    chain_for, g = brownian(81, 0.0, 1.0)
    P = solve(chain_for, g, method, 1e-12, improve=False, V0=0.0, policy=zero, stop="error")
    T_exact, P_exact = exact_exit(g.axes[0].coords())
    assert T.stats.converged and P.stats.converged
    assert np.max(np.abs(T.V - T_exact)) < 0.03   # first order in h, as above
    assert np.max(np.abs(P.V - P_exact)) < 0.006
    if method == "line":
        assert "krylov" in T.stats.method and T.stats.cycles > 0


@pytest.mark.parametrize("method", METHODS)
def test_pure_drift_travel_time_is_exact(method):
    b = 0.7

    def chain_for(g):
        n = g.axes[0].n
        term = np.zeros(n, bool)
        term[0] = True
        return build_chain(g, [BlockModel(0, 1, (np.full((1, n), -b),), (0.0,), cost=1.0)], [0.0], term, 0.0)
    g = Grid((Axis.span("x", 0.0, 1.0, 51),))
    res = solve(chain_for, g, method, 1e-12)
    assert np.max(np.abs(res.V - g.axes[0].coords() / b)) < 1e-9


@pytest.mark.parametrize("method", METHODS)
def test_discount_gives_the_closed_form_of_a_pure_drift(method):
    b, beta = 1.0, 0.5

    def chain_for(g):
        n = g.axes[0].n
        term = np.zeros(n, bool)
        term[0] = True
        blk = BlockModel(0, 1, (np.full((1, n), -b),), (0.0,), cost=1.0)
        return build_chain(g, [blk], [0.0], term, 0.0, beta=beta)
    g = Grid((Axis.span("x", 0.0, 1.0, 201),))
    res = solve(chain_for, g, method, 1e-12)
    x = g.axes[0].coords()
    assert res.stats.converged
    assert np.max(np.abs(res.V - (1 - np.exp(-beta * x / b)) / beta)) < 2e-3


@pytest.mark.parametrize("method", METHODS)
def test_absorbing_end_uses_outside_value(method):
    b = 2.0

    def chain_for(g):
        n = g.axes[0].n
        blk = BlockModel(0, 1, (np.full((1, n), b),), (0.0,), cost=1.0)
        return build_chain(g, [blk], [0.0], np.zeros(n, bool), 0.0, ends={0: (End(), End("absorb", 5.0))})
    g = Grid((Axis.span("x", 0.0, 1.0, 21),))
    res = solve(chain_for, g, method, 1e-12)
    h = g.axes[0].step
    assert np.max(np.abs(res.V - (5.0 + (1.0 - g.axes[0].coords() + h) / b))) < 1e-9


@pytest.mark.parametrize("method", ["gauss-seidel", "line"])
def test_two_block_product_problem_equals_its_one_dimensional_factor(method):
    """x: the Brownian exit problem; y: a periodic axis with its own drift and noise that never
    ends the game, in a block of its own: the 2-D table equals the 1-D one in every y row."""
    n, m = 41, 12
    chain_for1, g1 = brownian(n, 1.0, 0.0)
    T1 = solve(chain_for1, g1, "gauss-seidel", 1e-11).V
    g = Grid((g1.axes[0], Axis.angle("y", m)))
    term = np.zeros((n, m), bool)
    term[[0, -1], :] = True
    bx = BlockModel(0, 1, (np.full((1, n), MU),), (np.full((1, n), S),), cost=1.0)
    y = g.axes[1].coords()
    by = BlockModel(1, 2, (np.sin(y)[None, :] + 0.3,), (np.full((1, m), 0.2),))
    res = solve(lambda gg: build_chain(gg, [bx, by], [0.0], term, 0.0), g, method, 1e-11)
    assert res.stats.converged
    assert np.max(np.abs(res.V - T1[:, None])) < 1e-7


def four_d_chain(g, beta=0.0):
    """A 4-D product chain (blocks (x1, y1) | (x2, y2)): Brownian exit on x1 at both ends, the
    other axes periodic with drift and noise that never end the game, controls that only move
    the angles. Its exit time in x1 is the 1-D one in every other coordinate."""
    n0, n1, n2, n3 = g.shape
    y1, y3 = g.axes[1].coords(), g.axes[3].coords()
    u = np.array([-0.5, 0.5])
    b0 = BlockModel(0, 2, (np.full((2, n0, n1), MU), np.broadcast_to(u[:, None, None] + np.sin(y1), (2, n0, n1))),
                    (np.full((2, n0, n1), S), 0.1), cost=1.0)
    b1 = BlockModel(2, 4, (np.broadcast_to(0.2 + 0 * y3, (2, n2, n3)),
                           np.broadcast_to(-u[:, None, None] + np.cos(y3), (2, n2, n3))), (0.05, 0.3))
    term = np.zeros(g.shape, bool)
    term[[0, -1]] = True
    return build_chain(g, [b0, b1], u, term, 0.0, beta=beta)


@pytest.mark.parametrize("method", METHODS)
def test_four_dimensional_product_chain_reduces_to_its_exit_factor(method):
    n = 21
    chain_for1, g1 = brownian(n, 1.0, 0.0)
    T1 = solve(chain_for1, g1, "gauss-seidel", 1e-11).V
    g = Grid((g1.axes[0], Axis.angle("y1", 8), Axis.angle("x2", 8), Axis.angle("y2", 16)))
    res = solve(four_d_chain, g, method, 1e-10)
    assert res.stats.converged
    assert np.max(np.abs(res.V - T1[:, None, None, None])) < 1e-7


# ---------------------------------------------------------------- methods agree on real problems

@pytest.fixture(scope="module")
def inspection_small():
    cfg, _ = config.load(ROOT / "configs/ch9_inspection.yaml", SMALL_INSPECTION)
    return cfg, inspection.grid(cfg)


_REFERENCES: dict = {}


def reference(key, make):
    """``make()`` once per test session for ``key``: the reference solves that several
    parametrised cases compare with (read only; every case still solves its own method)."""
    if key not in _REFERENCES:
        _REFERENCES[key] = make()
    return _REFERENCES[key]


@pytest.mark.parametrize("method", ["line", "line+vi", "line+sweeps"])
def test_methods_give_gauss_seidels_inspection_tables(inspection_small, method):
    cfg, g = inspection_small
    M = cfg.model.penalty

    def chain_for(gg):
        return inspection.chain(cfg, gg)

    def references():
        ref = solve(chain_for, g, "gauss-seidel", 1e-10, V0=M)
        return ref, solve(chain_for, g, "gauss-seidel", 1e-10, improve=False, V0=0.0, policy=ref.policy, time=True)
    ref, Tref = reference("gauss-seidel inspection tables", references)
    res = solve(chain_for, g, method, 1e-9, V0=M)
    assert res.stats.converged
    assert np.max(np.abs(res.V - ref.V)) < 1e-6 * M
    # controls agree except at near-ties (cells where another control is within 1e-6 of the best)
    assert np.mean(res.policy != ref.policy) < 0.005
    T = solve(chain_for, g, method, 1e-9, improve=False, V0=0.0, policy=ref.policy, time=True)
    assert np.max(np.abs(T.V - Tref.V)) < 1e-6


def test_line_method_solves_chapter_4_noise_that_point_gauss_seidel_cannot():
    """sigma = 10 (chapter 4): the alpha diffusion rate dwarfs the rest, so point sweeps stall;
    the line method converges, and its table satisfies the Bellman equation."""
    cfg, _ = config.load(ROOT / "configs/ch4_tailchase.yaml",
                         ["grid.r.points=16", "grid.phi.step=30*deg", "grid.alpha.step=30*deg",
                          "model.avoidance=none"])
    g = tailchase.grid(cfg)

    def chain_for(gg):
        return tailchase.role_chain(cfg, gg, "red")
    M = cfg.model.penalty
    point = solve(chain_for, g, "gauss-seidel", 1e-6, V0=M, max_sweeps=2000)
    line = solve(chain_for, g, "line", 1e-6, V0=M, max_sweeps=2000)
    assert not point.stats.converged
    assert line.stats.converged and line.stats.sweeps < 500
    ch = chain_for(g)
    check = solve(lambda gg: ch, g, "gauss-seidel", 1e-300, V0=line.V, max_sweeps=1)
    assert check.stats.residual < 1e-5  # one more exact Bellman sweep moves no value by more


# ---------------------------------------------------------------- honest stopping

def small_redrole():
    cfg, _ = config.load(ROOT / "configs/ch7_tailchase.yaml",
                         ["grid.r.points=30", "grid.phi.step=15*deg", "grid.alpha.step=15*deg",
                          "model.avoidance=none"])
    return cfg, tailchase.grid(cfg), lambda gg: tailchase.role_chain(cfg, gg, "red")


SLOW = pytest.mark.slow


def _slow(method, problem):
    return pytest.param(method, problem, marks=SLOW)


@pytest.mark.parametrize("method, problem", [
    ("gauss-seidel", "fast-mixing inspection"), ("line", "fast-mixing inspection"),
    _slow("gauss-seidel", "slow-mixing red role"), _slow("line", "slow-mixing red role"),
    ("line+sweeps", "fast-mixing inspection"), _slow("line+sweeps", "slow-mixing red role"),
    ("line+vi", "fast-mixing inspection"), _slow("line+vi", "slow-mixing red role")])
def test_error_estimate_is_not_below_the_actual_error(method, problem, inspection_small):
    """Stop on the estimate at tol and compare with a solve converged 1e4 x tighter (one per
    problem, shared by the methods' cases)."""
    if problem.startswith("fast"):
        cfg, g = inspection_small
        chain_for = lambda gg: inspection.chain(cfg, gg)  # noqa: E731
    else:
        cfg, g, chain_for = small_redrole()
    M, tol = cfg.model.penalty, 1e-4

    def references():
        ref = solve(chain_for, g, "line", tol * 1e-4, V0=M, stop="error")
        return ref, solve(chain_for, g, "line", tol * 1e-4, improve=False, V0=0.0, policy=ref.policy, time=True,
                          stop="error")
    ref, Tref = reference(("error-estimate references", problem), references)
    res = solve(chain_for, g, method, tol, V0=M, stop="error")
    actual = np.max(np.abs(res.V - ref.V))
    assert res.stats.converged and res.stats.stop == "error"
    assert actual <= res.stats.error_estimate <= tol
    T = solve(chain_for, g, method, tol, improve=False, V0=0.0, policy=ref.policy, time=True, stop="error")
    assert np.max(np.abs(T.V - Tref.V)) <= T.stats.error_estimate <= tol


def test_error_estimate_waits_for_a_steady_contraction():
    assert error_estimate([1.0, 0.5]) == np.inf           # too few steps to know the rate
    # rho = 0.5: the plain estimate 0.125 * 0.5 / 0.5, times the safety factor 2
    assert error_estimate([1.0, 0.5, 0.25, 0.125]) == pytest.approx(0.25)
    assert error_estimate([1.0, 0.9, 1.2, 1.1]) == np.inf   # not contracting
    assert error_estimate([3.0, 2.0, 1.0, 0.0]) == 0.0


def test_error_estimate_assumes_a_rising_rate_rises_on():
    """Ratios 0.6, 0.667, 0.75 over the window (fast modes dying, a slower one showing): the rate
    is taken as 0.75 + (0.75 - 0.6) = 0.9, not 0.75 (the estimate 2.7, not 0.9)."""
    h = [1.0, 0.5, 0.3, 0.2, 0.15]
    assert error_estimate(h) == pytest.approx(2 * 0.15 * 0.9 / 0.1)
    # rising past 1 over the next window: no estimate yet
    assert error_estimate([1.0, 0.4, 0.2, 0.16, 0.152]) == np.inf


def test_error_estimate_counts_the_stronger_sweep_of_a_pair():
    """Forward sweeps that cut the change by 0.6 and backward ones by 1/12 (a pair by 0.05): after
    a backward sweep the changes to come sum to delta (0.6 + 0.05) / (1 - 0.05), more than
    delta rho / (1 - rho) with rho = sqrt(0.05) says; after a forward sweep the next one is the
    weaker and the plain rate stands."""
    h = [1.0]
    for _ in range(10):
        h.append(h[-1] * (0.6 if len(h) % 2 else 0.05 / 0.6))
    rho = 0.05 ** 0.5
    assert error_estimate(h, lag=2, window=4) == pytest.approx(2 * h[-1] * 0.65 / 0.95)
    assert error_estimate(h[:-1], lag=2, window=4) == pytest.approx(2 * h[-2] * rho / (1 - rho))
    # steps that contract alike: the same as one step's rate
    even = [0.5 ** k for k in range(12)]
    assert error_estimate(even, lag=2, window=4) == pytest.approx(error_estimate(even, lag=1, window=4))


@pytest.mark.parametrize("settings", [[], ["solver.policy_iteration=false"], ["solver.krylov=false"]])
def test_obstacle_tables_estimate_is_not_below_exact_policy_iterations_error(settings):
    """Chapter 5's hazard table (no running cost, absorbing beyond R_max) on 41 x 36 cells, solved
    as ``dubins-nav solve obstacle`` solves it, against Howard's policy iteration with sparse
    direct evaluations from the table's policy (tests/conftest.py, no sweep in it): the value
    and the time within their stored estimates, these within tol. Its forward sweeps cut the
    error tenfold and its backward ones 2.3-fold: with the rate of a sweep alone the value's
    estimate was 6.6e-7 against an error of 7.9e-7 (value iteration, tol 1e-6)."""
    from conftest import exact_tables
    from dubins_nav.problems import obstacle

    cfg, _ = config.load(ROOT / "configs/ch5_obstacle.yaml",
                         ["grid.r.points=41", "grid.phi.step=10*deg", *settings])
    g = obstacle.grid(cfg)
    sol = solve_min_time(lambda gg: obstacle.chain(cfg, gg), g, cfg.solver, cfg.model.penalty,
                         SweepProgress(quiet=True))
    chain = obstacle.chain(cfg, g)
    V, T, _ = exact_tables(chain, sol.value.policy)
    tol = cfg.solver.tol
    assert np.max(np.abs(sol.value.V.ravel() - V)) <= sol.value.stats.error_estimate < tol
    assert np.max(np.abs(sol.time.V.ravel() - T)) <= sol.time.stats.error_estimate < tol


def test_plain_sweeps_that_reach_rounding_before_a_rate_stop_at_once():
    """A 16 x 12 waypoint table (chapter 5, BiCGSTAB and policy iteration off) changes by 35.6,
    26.4 and 0.43, then by rounding noise (7.1e-15) alone: no rate is ever read above the floor.
    It must stop once the stop's window has only seen noise, assuming the slowest plain rate (it
    ran to max_sweeps before), within its estimate of the exact values."""
    from conftest import exact_tables
    from dubins_nav.mca.solve import RATE_SWEEPS
    from dubins_nav.problems import waypoint

    cfg, _ = config.load(ROOT / "configs/ch5_waypoint.yaml",
                         ["grid.r.points=16", "grid.phi.step=30*deg", "solver.krylov=false",
                          "solver.policy_iteration=false", "solver.coarse_levels=0", "solver.max_sweeps=2000"])
    g = waypoint.grid(cfg)
    sol = solve_min_time(lambda gg: waypoint.chain(cfg, gg), g, cfg.solver, waypoint.upper_time(cfg),
                         SweepProgress(quiet=True))
    chain = waypoint.chain(cfg, g)
    V, T, _ = exact_tables(chain, sol.value.policy)
    for res, exact in ((sol.value, V), (sol.time, T)):
        assert res.stats.converged and res.stats.sweeps <= RATE_SWEEPS + 1
        assert np.max(np.abs(res.V.ravel() - exact)) <= res.stats.error_estimate < cfg.solver.tol


@pytest.mark.slow
def test_cells_that_cannot_reach_the_target_are_reported_unconverged():
    """An undiscounted problem with a closed region (a periodic axis the chain can never leave
    on the rows it cannot exit from) has no finite expected time there: every method must say
    that it did not converge instead of returning a table."""
    n, m = 12, 8
    g = Grid((Axis.span("x", 0.0, 1.0, n), Axis.angle("y", m)))
    x = g.axes[0].coords()

    def chain_for(gg):
        drift_x = np.where(x < 0.5, -1.0, 0.0)[None, :, None] * np.ones((1, n, m))
        blk = BlockModel(0, 2, (drift_x, np.full((1, n, m), 0.5)), (0.0, 0.1), cost=1.0)
        term = np.zeros((n, m), bool)
        term[0] = True
        return build_chain(gg, [blk], [0.0], term, 0.0)
    for method in ("gauss-seidel", "line", "line+vi"):
        res = solve(chain_for, g, method, 1e-8, max_sweeps=3000, stop="error")
        assert not res.stats.converged
    # the same for a fixed policy's evaluation, Krylov phase first (its singular system)
    for method in ("line", "line+sweeps"):
        res = solve(chain_for, g, method, 1e-8, improve=False, policy=np.zeros((n, m), np.int8),
                    max_sweeps=3000, stop="error")
        assert not res.stats.converged


# ---------------------------------------------------------------- kernels

def test_cyclic_line_solve_matches_a_dense_solve():
    rng = np.random.default_rng(3)
    n = 9
    am, ap = rng.uniform(0, 0.45, n), rng.uniform(0, 0.45, n)
    rhs = rng.normal(size=n)
    x = np.zeros(n)
    assert solve_line(am, ap, rhs, x, True, np.zeros(n), np.zeros(n), np.zeros(n))
    A = np.eye(n)
    for j in range(n):
        A[j, (j - 1) % n] -= am[j]
        A[j, (j + 1) % n] -= ap[j]
    assert np.max(np.abs(A @ x - rhs)) < 1e-12
    # a closed loop with no way out is singular and refused
    assert not solve_line(np.full(n, 0.5), np.full(n, 0.5), rhs, x, True, np.zeros(n), np.zeros(n),
                          np.zeros(n))


@pytest.mark.parametrize("periodic", [True, False])
def test_interleaved_line_solves_match_the_one_line_reference(periodic):
    rng = np.random.default_rng(5)
    n, nb = 11, 5
    am, ap = rng.uniform(0, 0.45, (n, nb)), rng.uniform(0, 0.45, (n, nb))
    am[:, 3] = ap[:, 3] = 0.5             # line 3: a closed loop with no way out
    rhs = rng.normal(size=(n, nb))
    x, ok = np.zeros((n, nb)), np.zeros(nb, dtype=bool)
    solve_lines(am, ap, rhs, x, periodic, np.zeros((n, nb)), np.zeros((n, nb)), ok)
    for b in range(nb):
        xb = np.zeros(n)
        ref = solve_line(am[:, b].copy(), ap[:, b].copy(), rhs[:, b].copy(), xb, periodic, np.zeros(n),
                         np.zeros(n), np.zeros(n))
        assert ok[b] == ref
        if ref:
            assert np.max(np.abs(x[:, b] - xb)) < 1e-12 * max(1.0, np.abs(xb).max())
    assert ok[3] == (not periodic)        # singular only when the loop closes


def _product_line_sweep_naive(V, policy, terminal, data, forward):
    """One serial Gauss-Seidel sweep of the product form with lines along axis 3, written out in
    Python: each line's system under each cell's control in ``policy`` built from the block rates
    and solved densely, from the latest values of the cells off the line."""
    R0, A0, R1, A1, beta, shape, periodic = data
    n0, n1, n2, n3 = (int(n) for n in shape)
    V = V.reshape(n0, n1, n2, n3)
    policy, terminal = policy.reshape(V.shape), terminal.reshape(V.shape)

    def at(j, a):  # the neighbour index along axis a of size n: wrapped, or the cell itself
        n = int(shape[a])
        return (j % n) if periodic[a] else min(max(j, 0), n - 1)

    lines = [(j0, j1, j2) for j0 in range(n0) for j1 in range(n1) for j2 in range(n2)]
    for j0, j1, j2 in (lines if forward else lines[::-1]):
        k0 = j0 * n1 + j1
        A, rhs = np.eye(n3), np.zeros(n3)
        for j3 in range(n3):
            if terminal[j0, j1, j2, j3]:
                rhs[j3] = V[j0, j1, j2, j3]
                continue
            u, k1 = policy[j0, j1, j2, j3], j2 * n3 + j3
            q = A0[u, 0, k0] + A1[u, 0, k1]
            g = np.exp(-beta / q) if beta > 0 else 1.0
            den = q - g * (A0[u, 1, k0] + A1[u, 1, k1])
            off = (A0[u, 2, k0] + A1[u, 2, k1]
                   + R0[u, 0, k0] * V[at(j0 - 1, 0), j1, j2, j3] + R0[u, 1, k0] * V[at(j0 + 1, 0), j1, j2, j3]
                   + R0[u, 2, k0] * V[j0, at(j1 - 1, 1), j2, j3] + R0[u, 3, k0] * V[j0, at(j1 + 1, 1), j2, j3]
                   + R1[u, 0, k1] * V[j0, j1, at(j2 - 1, 2), j3] + R1[u, 1, k1] * V[j0, j1, at(j2 + 1, 2), j3])
            rhs[j3] = (A0[u, 3, k0] + A1[u, 3, k1] + g * off) / den
            A[j3, at(j3 - 1, 3)] -= g * R1[u, 2, k1] / den
            A[j3, at(j3 + 1, 3)] -= g * R1[u, 3, k1] / den
        V[j0, j1, j2] = np.linalg.solve(A, rhs)
    return V.ravel()


def _small_product_chain(problem):
    """A few-hundred-cell 4-D chain: chapter 11's time chain (undiscounted) or chapter 10's
    shadow table (discounted, beta = 0.1 /s; on so coarse a grid some cells' beta/q is above the
    1/8 where ``relax._discount`` leaves its series for libm, so both branches run)."""
    if problem == "navigation":
        from dubins_nav.problems import navigation
        cfg, _ = config.load(ROOT / "configs/demo/navigation.yaml",
                             ["grid.r_w.points=6", "grid.r_o.points=7", "grid.phi_w.step=45*deg",
                              "grid.phi_o.step=40*deg"])
        return navigation.chain(cfg, navigation.grid(cfg)).time_chain()
    from dubins_nav.problems import tracking
    cfg, _ = config.load(ROOT / "configs/demo/tracking.yaml",
                         ["grid.r_T.points=6", "grid.phi_T.points=8", "grid.r_o.points=5",
                          "grid.phi_o.points=10"])
    return tracking.chain(cfg, tracking.grid(cfg))


@pytest.mark.parametrize("problem", ["navigation", "tracking"])
def test_one_policy_product_line_sweeps_solve_each_line_exactly_in_order(problem):
    # the 4-D kernel's fixed-policy path (relax._policy_line: each line's system built from the
    # cells' own controls, no point pass) against the written-out reference, forward and back
    from dubins_nav.mca.operator import Operator

    chain = _small_product_chain(problem)
    op = Operator.of(chain)
    R0, A0, R1, A1, beta = op.data[:5]
    q = (A0[:, 0, :, None] + A1[:, 0, None, :]).ravel()
    if problem == "tracking":
        assert beta > 0 and (q < 8 * beta).any() and (q >= 8 * beta).any()
    rng = np.random.default_rng(11)
    n = chain.grid.size
    policy = rng.integers(0, len(chain.controls), n).astype(np.int8)
    V = np.where(op.terminal, chain.terminal_value.ravel(), rng.uniform(0.0, 20.0, n))
    ref = V.copy()
    for forward in (True, False, True):
        change = op.sweep(V, policy, False, forward, True, False)
        before = ref.copy()
        ref = _product_line_sweep_naive(ref, policy, op.terminal, op.data, forward)
        assert np.max(np.abs(V - ref)) < 1e-12 * np.abs(ref).max()
        assert change == pytest.approx(np.max(np.abs(ref - before)), rel=1e-9)


def test_discount_of_a_step_is_exp_to_an_ulp():
    # relax._discount: the Taylor series where beta/q <= 1/8, libm beyond; its line form the same
    from numba import njit
    from dubins_nav.mca.relax import _discount, _discount_line

    @njit
    def scalar(beta, Q):
        return np.array([_discount(beta, q) for q in Q])

    @njit
    def line(beta, Q):
        G = np.empty_like(Q)
        _discount_line(Q, G, beta, Q.shape[0])
        return G

    beta = 0.1
    Q = np.concatenate([beta / np.logspace(-14, np.log10(0.125), 4001), beta / np.linspace(0.125, 40.0, 500)])
    exact = np.exp(-beta / Q)
    assert np.max(np.abs(scalar(beta, Q) / exact - 1)) <= 2.3e-16
    assert np.array_equal(line(beta, Q), scalar(beta, Q))
    assert np.all(scalar(0.0, Q) == 1.0)


def _fixed_line_sweep_naive(V, policy, terminal, W, C, shape, periodic, mirror, axis, forward):
    """The written-out reference of a fixed-policy stencil sweep along ``axis`` (fixed.py): lines in
    lexicographic order of the other two axes (reversed backward), each solved densely from the
    latest values of the cells off it; a move beyond a mirror end of axis 1 goes to the image
    cell (the next index inside, the last axis negated) and on lines along axis 1 is off the line."""
    shape = tuple(int(n) for n in shape)
    V = V.reshape(shape).copy()
    other = [a for a in range(3) if a != axis]
    lines = [(s, c) for s in range(shape[other[0]]) for c in range(shape[other[1]])]
    n = shape[axis]
    for s, c in (lines if forward else lines[::-1]):
        A, rhs = np.eye(n), np.zeros(n)
        for k in range(n):
            j = [0, 0, 0]
            j[axis], j[other[0]], j[other[1]] = k, s, c
            i = np.ravel_multi_index(tuple(j), shape)
            if terminal[i]:
                rhs[k] = V[tuple(j)]
                continue
            u = policy[i]
            rhs[k] = C[i, u]
            for b in range(3):
                for side in (0, 1):
                    w = W[i, u, 2 * b + side]
                    if w == 0.0:
                        continue
                    nj, off = list(j), False
                    nj[b] += 1 if side else -1
                    if b == 1 and not 0 <= nj[1] < shape[1] and mirror[side]:
                        nj[1] = 1 if side == 0 else shape[1] - 2
                        nj[2] = (-nj[2]) % shape[2]
                        off = axis == 1
                    elif periodic[b]:
                        nj[b] %= shape[b]
                    else:
                        nj[b] = min(max(nj[b], 0), shape[b] - 1)
                    if not off and all(nj[a] == j[a] for a in other):
                        A[k, nj[axis]] -= w
                    else:
                        rhs[k] += w * V[tuple(nj)]
        idx = [slice(None)] * 3
        idx[other[0]], idx[other[1]] = s, c
        V[tuple(idx)] = np.linalg.solve(A, rhs)
    return V.ravel()


def _inspection_chain(cfg, g, half: bool):
    """The small inspection grid and chain, or with ``half`` its mirror half and marked chain."""
    if not half:
        return g, inspection.chain(cfg, g)
    mirror = inspection.mirror(cfg, g)
    h = mirror.half(g)
    return h, mirror.mark(inspection.chain(cfg, h))


@pytest.mark.parametrize("half", [False, True])
def test_fixed_policy_stencil_sweeps_solve_each_line_exactly_in_order(inspection_small, half):
    # the fixed-policy kernel (fixed.py: lines eliminated once, tiles of the wavefront schedule)
    # against the written-out reference, both line axes, forward and back, whole grid and mirror half
    from dubins_nav.mca.operator import Operator

    g, chain = _inspection_chain(*inspection_small, half)
    full = Operator.of(chain)
    W, C, _, shape, periodic = full.data
    rng = np.random.default_rng(2)
    policy = rng.integers(0, len(chain.controls), g.size).astype(np.int8)
    one = Operator.of(chain, policy)
    assert one.form == "fixed" and one.line_axes == (2, 1)
    V = np.where(one.terminal, chain.terminal_value.ravel(), rng.uniform(0, 50, g.size))
    ref = V.copy()
    for forward in (True, False, True):
        for axis in one.line_axes:
            change = one.sweep(V, None, False, forward, True, False, axis)
            before = ref.copy()
            ref = _fixed_line_sweep_naive(ref, policy, one.terminal, W, C, shape, periodic, one.mirror,
                                          axis, forward)
            assert np.max(np.abs(V - ref)) < 1e-12 * np.abs(ref).max()
            assert change == pytest.approx(np.max(np.abs(ref - before)), rel=1e-9)


def _discounted_two_block_chain(controls, seed: int):
    """A 7 x 5 x 6 chain of two blocks ((x, y) | a) with random drifts and costs, absorbing ends
    of nonzero outside value, reflecting ends, two terminal cells and a discount of 0.2."""
    g = Grid((Axis.span("x", 0.0, 1.0, 7), Axis.span("y", -1.0, 1.0, 5), Axis.angle("a", 6)))
    rng = np.random.default_rng(seed)
    nu = len(controls)
    blocks = [BlockModel(0, 2, (rng.normal(size=(nu, 7, 5)), rng.normal(size=(nu, 7, 5))),
                         (0.3, 0.2), cost=rng.uniform(0.5, 1.0, (nu, 7, 5))),
              BlockModel(2, 3, (rng.normal(size=(nu, 6)),), (0.1,), cost=0.25)]
    terminal = np.zeros(g.shape, bool)
    terminal[3, 2, :2] = True
    return build_chain(g, blocks, list(controls), terminal, 2.0,
                       ends={0: (End("absorb", 5.0), End("reflect")), 1: (End("reflect"), End("absorb", -3.0))},
                       beta=0.2)


def _fold_ends_naive(chain):
    """``Chain.kernel_args``' rates and blocks by numpy, axis by axis and end by end: the
    reference of chain._fold_ends."""
    from dubins_nav.mca.chain import MIRROR, REFLECT

    k_max, n_u = chain.rates.shape[:2]
    pad = 4 - len(chain.grid.axes)
    rates, blocks = np.zeros((k_max, n_u, 4, 2)), np.zeros((k_max, n_u, 2, 4))
    for b in range(len(chain.block_div)):
        blocks[:, :, b, 3] = chain.cost[:, :, b]
    for a, ax in enumerate(chain.grid.axes):
        b = chain.block_of_axis[a]
        lam = chain.rates[:, :, a, :].copy()
        blocks[:, :, b, 0] += lam.sum(axis=2)
        if not ax.periodic:
            ja = (np.arange(k_max) // chain.block_stride[a]) % ax.n
            for side, at_end, mode, value in ((0, ja == 0, chain.lo_mode[a], chain.lo_value[a]),
                                              (1, ja == ax.n - 1, chain.hi_mode[a], chain.hi_value[a])):
                if mode == MIRROR:
                    continue
                if mode == REFLECT:
                    blocks[at_end, :, b, 1] += lam[at_end, :, side]
                else:
                    blocks[at_end, :, b, 2] += lam[at_end, :, side] * value
                lam[at_end, :, side] = 0.0
        rates[:, :, pad + a, :] = lam
    return rates, blocks


@pytest.mark.parametrize("case", ["discounted two blocks", "mirror half", "product"])
def test_kernel_args_fold_gives_numpys_fold_bit_for_bit(inspection_small, case):
    # chain._fold_ends, the compiled fold of Chain.kernel_args, against numpy's (the reference):
    # absorbing ends with outside values, reflecting ends, two blocks; mirror ends kept; 4-D blocks
    if case == "discounted two blocks":
        chain = _discounted_two_block_chain([-1.0, 0.0, 1.0], seed=7)
    elif case == "mirror half":
        g, chain = _inspection_chain(*inspection_small, True)
    else:
        chain = _small_product_chain("navigation")
    rates, blocks = _fold_ends_naive(chain)
    args = chain.kernel_args
    for a, b in ((args[6], rates), (args[7], blocks)):
        assert a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))
    assert blocks[:, :, :, 1:3].any()                    # ends were folded


def test_time_chain_carries_the_folded_rates_over_exactly():
    # Chain.time_chain reuses its chain's kernel arguments (the folded rates shared): they must be
    # what a fresh fold of the time chain gives, here with absorbing ends of nonzero outside value,
    # reflecting ends, a discount and two blocks
    from dubins_nav.mca.chain import Chain

    chain = _discounted_two_block_chain([-1.0, 1.0], seed=3)
    chain.kernel_args                                    # folded first, as the pipeline does
    carried = chain.time_chain().kernel_args
    fresh = Chain(**{f: getattr(chain.time_chain(), f) for f in Chain.__dataclass_fields__}).kernel_args
    assert chain.kernel_args[7][:, :, :, 2].any()        # outside values the time chain drops
    for a, b in zip(carried, fresh):
        assert np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b
    assert carried[6] is chain.kernel_args[6]            # the folded rates are shared


def _stencil_naive(chain, policy=None):
    """The stencil form's (W, C, INV) by numpy fancy indexing, written out from operator.py's
    formulas: the reference of relax.stencil_fold."""
    d, n_blocks = len(chain.grid.axes), len(chain.block_div)
    rates, blocks, beta, pad = chain.kernel_args[6], chain.kernel_args[7], chain.kernel_args[8], chain.kernel_args[9]
    flat = np.arange(chain.grid.size)
    kb = [((flat // chain.block_div[b]) % chain.block_mod[b])[:, None] for b in range(n_blocks)]
    uc = np.arange(rates.shape[1])[None, :] if policy is None else policy.astype(np.intp).reshape(-1, 1)
    tot = sum(blocks[kb[b], uc, b, :] for b in range(n_blocks))
    q = tot[:, :, 0]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        g = np.exp(-beta / q) if beta > 0 else np.ones_like(q)
        den = q - g * tot[:, :, 1]
        ok = (q > 0) & (den > 1e-15 * q)
        INV = np.where(ok, 1.0 / np.where(ok, den, 1.0), 0.0)
        C = np.where(ok, (tot[:, :, 3] + g * tot[:, :, 2]) * INV, np.inf)
    W = np.zeros(q.shape + (6,))
    for a in range(d):
        for side in (0, 1):
            W[:, :, 2 * (3 - d + a) + side] = g * rates[kb[chain.block_of_axis[a]], uc, pad + a, side] * INV
    return W, C, INV


@pytest.mark.parametrize("case", ["inspection", "discounted two blocks"])
def test_stencil_fold_gives_numpys_fold_bit_for_bit(inspection_small, case):
    # relax.stencil_fold, the compiled fold of Operator.of, against numpy fancy indexing (the
    # reference, _stencil_naive): every control and one policy, with a discount (numpy's exp on
    # both sides), two blocks, absorbing and reflecting ends and terminal cells
    from dubins_nav.mca import relax
    from dubins_nav.mca.operator import Operator

    if case == "inspection":
        cfg, g = inspection_small
        chain = inspection.chain(cfg, g)
    else:
        chain = _discounted_two_block_chain([-1.0, 0.0, 1.0], seed=5)
        g = chain.grid
        assert chain.kernel_args[8] > 0
    W, C, INV = Operator.of(chain).data[:3]
    ref = _stencil_naive(chain)
    for a, b in zip((W, C, INV), ref):
        assert a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))
    assert np.isinf(C).any() == np.isinf(ref[1]).any()
    policy = np.random.default_rng(6).integers(0, len(chain.controls), g.size).astype(np.int8)
    W1, C1, INV1 = np.zeros((g.size, 1, 6)), np.empty((g.size, 1)), np.empty((g.size, 1))
    args = chain.kernel_args
    gp = None if args[8] == 0 else np.exp(-args[8] / _total_rate_naive(chain, policy))
    relax.stencil_fold(args[6], args[7], chain.block_div.astype(np.int64), chain.block_mod.astype(np.int64),
                       np.asarray(chain.block_of_axis, dtype=np.int64), args[9], policy, gp, W1, C1, INV1)
    for a, b in zip((W1, C1, INV1), _stencil_naive(chain, policy)):
        assert np.array_equal(a.view(np.uint64), b.view(np.uint64))


def _total_rate_naive(chain, policy):
    """Each cell's total rate under its control in ``policy``, by numpy: (N, 1)."""
    blocks = chain.kernel_args[7]
    flat = np.arange(chain.grid.size)
    return sum(blocks[(flat // chain.block_div[b]) % chain.block_mod[b], policy.astype(np.intp), b, 0]
               for b in range(len(chain.block_div)))[:, None]


@pytest.mark.parametrize("half", [False, True])
def test_contiguous_line_kernel_gives_the_generic_kernels_sweep_bit_for_bit(inspection_small, half):
    # relax._lines_last, the lines along the last axis one at a time in vectors, against the generic
    # _lines_stencil on the same lines (its reference): both directions, controls chosen and held,
    # line solves and point passes, the mirror ends in play on the half grid
    from dubins_nav.mca import relax
    from dubins_nav.mca.operator import Operator

    g, chain = _inspection_chain(*inspection_small, half)
    op = Operator.of(chain)
    W, C, INV, shape, periodic = op.data
    rng = np.random.default_rng(9)
    V0 = np.where(op.terminal, chain.terminal_value.ravel(), rng.uniform(0, 50, g.size))
    args = (shape, periodic, op.mirror)
    _assert_same_passes(
        rng, V0, len(chain.controls),
        lambda V, p, improve, exact, forward: relax._lines_stencil(
            V, p, improve, op.terminal, W, C, INV, *args, 2, 0, shape[0], 0, shape[1], forward, exact),
        lambda V, p, improve, exact, forward: relax._lines_last(
            V, p, improve, op.terminal, W, C, INV, *args, 0, shape[0], 0, shape[1], forward, exact))


def _assert_same_passes(rng, V0, n_controls, one, other, exacts=(True, False)):
    """``one`` and ``other`` (V, policy, improve, exact, forward) -> max |dV|, passes in place, give
    the same values, controls and nonzero change bit for bit from V0 and a random policy: controls
    chosen and held, line solves and point passes (``exacts``), forward, backward and forward again."""
    for improve in (True, False):
        for exact in exacts:
            V1, V2 = V0.copy(), V0.copy()
            p1 = rng.integers(0, n_controls, V0.size).astype(np.int8)
            p2 = p1.copy()
            for forward in (True, False, True):
                d1 = one(V1, p1, improve, exact, forward)
                d2 = other(V2, p2, improve, exact, forward)
                assert np.array_equal(V1, V2) and np.array_equal(p1, p2) and d1 == d2 > 0


@pytest.mark.parametrize("form", ["stencil", "fixed"])
def test_wavefront_tiles_give_the_lexicographic_sweep_bit_for_bit(inspection_small, form):
    # relax.schedule: the tiles on anti-diagonals, each phase's tiles at once, on 1 and 2 threads,
    # against one tile (the serial lexicographic sweep), with the mirror ends in play
    from dubins_nav.mca import fixed, relax
    from dubins_nav.mca.operator import Operator

    cfg, g = inspection_small
    mirror = inspection.mirror(cfg, g)
    g = mirror.half(g)
    chain = mirror.mark(inspection.chain(cfg, g))
    rng = np.random.default_rng(5)
    policy = rng.integers(0, len(chain.controls), g.size).astype(np.int8)
    op = Operator.of(chain, policy if form == "fixed" else None)
    shape = op.data[-2]
    V0 = np.where(op.terminal, chain.terminal_value.ravel(), rng.uniform(0, 50, g.size))

    def sweeps(order):
        V, pol = V0.copy(), policy.copy()
        changes = []
        for k in range(4):
            for axis in op.line_axes:
                tiles, phases = relax.schedule(shape, axis, order, 2)  # the tiles of 2 threads
                if form == "fixed":
                    changes.append(fixed.sweep(V, *op.data, op.mirror, axis, *op.lines[axis], tiles, phases,
                                               k % 2 == 0))
                else:
                    changes.append(relax.sweep_stencil(V, pol, True, op.terminal, *op.data, op.mirror,
                                                       axis, tiles, phases, k % 2 == 0, True))
        return V, pol, changes

    tiles, phases = relax.schedule(shape, 1, "wavefront", 2)
    assert len(phases) - 1 > 3 and np.diff(phases).max() > 1   # several tiles at once
    serial = sweeps("serial")
    before = numba.get_num_threads()
    try:
        for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(threads)
            wave = sweeps("wavefront")
            assert np.array_equal(wave[0], serial[0]) and np.array_equal(wave[1], serial[1])
            assert wave[2] == serial[2]
    finally:
        numba.set_num_threads(before)


@pytest.mark.parametrize("halved", [False, True])
def test_fused_fixed_sweep_gives_the_two_passes_bit_for_bit(inspection_small, halved):
    # fixed.sweep_both (a slab's alpha lines, then the phi lines of the slab LAG before) against
    # the serial sweeps along alpha and then phi, both directions, on 1 and 2 threads; on the
    # mirror half too (its phi lines end at the mirrors)
    from dubins_nav.mca import fixed, relax
    from dubins_nav.mca.operator import Operator

    cfg, g = inspection_small
    mirror = inspection.mirror(cfg, g)
    g = mirror.half(g) if halved else g
    chain = inspection.chain(cfg, g)
    chain = mirror.mark(chain) if halved else chain
    rng = np.random.default_rng(6)
    policy = rng.integers(0, len(chain.controls), g.size).astype(np.int8)
    op = Operator.of(chain, policy)
    assert op.line_axes == (2, 1)
    shape = op.data[-2]
    V0 = np.where(op.terminal, chain.terminal_value.ravel(), rng.uniform(0, 50, g.size))

    def two_passes():
        V, changes = V0.copy(), []
        for k in range(4):
            for axis in (2, 1):
                tiles, phases = relax.schedule(shape, axis, "serial")
                changes.append(fixed.sweep(V, *op.data, op.mirror, axis, *op.lines[axis], tiles, phases,
                                           k % 2 == 0))
        return V, [max(changes[i], changes[i + 1]) for i in range(0, 8, 2)]

    ref = two_passes()
    before = numba.get_num_threads()
    try:
        for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(threads)
            V = V0.copy()
            changes = [op.relax(V, None, False, k % 2 == 0) for k in range(4)]
            assert np.array_equal(V, ref[0])
            assert changes == ref[1]
    finally:
        numba.set_num_threads(before)


def test_follower_holds_the_fixed_operator_of_each_policy_it_follows(inspection_small):
    from dubins_nav.mca.operator import Operator

    cfg, g = inspection_small
    chain = inspection.chain(cfg, g)
    rng = np.random.default_rng(4)
    one, follow = Operator.of(chain).follower()
    policy = rng.integers(0, len(chain.controls), g.size).astype(np.int8)
    for changed in (g.size, 50):              # first everything, then a few cells
        policy[rng.choice(g.size, changed, replace=False)] = rng.integers(0, len(chain.controls), changed)
        follow(policy)
        ref = Operator.of(chain, policy)
        for a, b in zip(one.data[:2], ref.data[:2]):
            assert np.array_equal(a, b)
        for axis in ref.line_axes:
            for a, b in zip(one.lines[axis], ref.lines[axis]):
                assert np.array_equal(a, b)


@pytest.mark.slow
def test_modified_policy_iteration_reaches_value_iteration_within_tol(inspection_small):
    cfg, g = inspection_small
    chain = inspection.chain(cfg, g)
    M, tol = cfg.model.penalty, 1e-6
    from dubins_nav.mca import optimal_value

    plain = optimal_value(chain, tol * 1e-3, 10**5, V0=M, method="line", stop="error")
    mpi = optimal_value(chain, tol, 10**5, V0=M, method="line", stop="error", policy_sweeps=2)
    assert mpi.stats.converged
    assert np.max(np.abs(mpi.V - plain.V)) <= mpi.stats.error_estimate <= tol


def test_parallel_line_sweeps_do_not_depend_on_the_thread_count(inspection_small):
    from dubins_nav.mca.operator import Operator

    cfg, g = inspection_small
    op = Operator.of(inspection.chain(cfg, g))
    out = []
    before = numba.get_num_threads()
    for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
        numba.set_num_threads(threads)
        V = np.full(g.size, cfg.model.penalty)
        V[op.terminal] = 0.0
        pol = np.zeros(g.size, np.int8)
        for k in range(6):
            op.relax(V, pol, True, k % 2 == 0, zebra=True)
        out.append(V.copy())
    numba.set_num_threads(before)
    assert np.array_equal(out[0], out[-1])


@pytest.mark.slow
def test_accelerated_value_solve_does_not_depend_on_the_thread_count(inspection_small):
    # the value by policy iteration with BiCGSTAB evaluations
    cfg, g = inspection_small
    chain_for = lambda gg: inspection.chain(cfg, gg)  # noqa: E731
    before = numba.get_num_threads()
    out = []
    for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
        numba.set_num_threads(threads)
        out.append(solve(chain_for, g, "line", 1e-6, V0=cfg.model.penalty, stop="error").V)
    numba.set_num_threads(before)
    assert np.array_equal(out[0], out[-1])


def red_time_references(chain_for, g, M):
    """The red role's value iteration table at 1e-6 and its policy's expected time by plain line
    sweeps at 1e-9: the references of the two Krylov tests below, solved once for both."""
    def make():
        value = solve(chain_for, g, "line+vi", 1e-6, V0=M, stop="error")
        return value, solve(chain_for, g, "line+sweeps", 1e-9, improve=False, V0=0.0, policy=value.policy,
                            time=True, stop="error")
    return reference("red role time references", make)


@pytest.mark.slow
def test_krylov_evaluation_cuts_the_sweeps_of_the_slow_mixing_red_role_time_table():
    """The red role's expected time at 30 x 24 x 24 (the chaser is slower: slow mixing): BiCGSTAB
    over line sweep pairs reaches the plain sweeps' table in a fraction of their sweeps, and its
    stored estimate still bounds the actual error."""
    cfg, g, chain_for = small_redrole()
    M = cfg.model.penalty
    # value iteration's policy: under policy iteration's (near-ties chosen otherwise) the plain
    # sweeps' reference reached rounding level (8.5e-14 a sweep on times up to 149 s) without its
    # estimate ever falling below 1e-10 (30,000 sweeps); under value iteration's it reaches 1e-9 in
    # 561 sweeps (1e-10 lies below what the rounding floor, 2.1e-12 a sweep, lets it claim)
    value, ref = red_time_references(chain_for, g, M)
    plain = solve(chain_for, g, "line+sweeps", 1e-6, improve=False, V0=0.0, policy=value.policy, time=True,
                  stop="error")
    fast = solve(chain_for, g, "line", 1e-6, improve=False, V0=0.0, policy=value.policy, time=True,
                 stop="error")
    assert plain.stats.converged and fast.stats.converged and fast.stats.method.endswith("+krylov")
    assert fast.stats.sweeps < 0.5 * plain.stats.sweeps
    assert np.max(np.abs(fast.V - ref.V)) <= fast.stats.error_estimate <= 1e-6


@pytest.mark.slow
def test_plain_sweeps_extrapolate_after_a_krylov_phase_that_stopped_short(monkeypatch):
    """A BiCGSTAB phase ended by its stall rules short of its target leaves the slow modes to the
    plain sweeps, which then extrapolate (chapter 7's red time table at 2-degree steps: 1,829
    sweeps / 89 s with, still 5e-4 a sweep after 7,246 without). Emulated on the red role's time
    at 30 x 24 x 24 by a phase cut off at 1e3 x its target: the sweeps after it extrapolate, take
    fewer sweeps than without, and the stored estimate still bounds the actual error."""
    from dubins_nav.mca import krylov

    cfg, g, chain_for = small_redrole()
    value, ref = red_time_references(chain_for, g, cfg.model.penalty)
    real = krylov.evaluate

    def stopped_short(pair, V, target, max_sweeps, progress=None, part=None):
        sweeps, iterations, moved, _ = real(pair, V, 1e3 * target, max_sweeps, progress, part)
        return sweeps, iterations, moved, False

    monkeypatch.setattr(krylov, "evaluate", stopped_short)
    runs = {}
    for extrapolate in (True, False):
        sv = SolverConfig(method="line", stop="error", tol=1e-6, extrapolate=extrapolate)
        runs[extrapolate] = _solve(chain_for, g, sv, False, 0.0, value.policy, 1e-6, None, time=True)
    on, off = runs[True], runs[False]
    assert on.stats.converged and off.stats.converged
    assert "+krylov+extrapolation(" in on.stats.method and "extrapolation" not in off.stats.method
    assert on.stats.sweeps < off.stats.sweeps
    assert np.max(np.abs(on.V - ref.V)) <= on.stats.error_estimate <= 1e-6


@pytest.mark.slow
def test_policy_iteration_cuts_the_sweeps_of_the_slow_mixing_red_role_value():
    """The red role's value at 30 x 24 x 24 from M: policy iteration with BiCGSTAB evaluations
    reaches value iteration's table in a fraction of its sweeps, and its stored estimate (the
    finishing plain sweeps') still bounds the actual error (measured: 282 sweeps over 14 policies
    against 749, error 1.6e-6 under its estimate 7.5e-6)."""
    cfg, g, chain_for = small_redrole()
    M = cfg.model.penalty
    tol = 1e-5
    ref = solve(chain_for, g, "line+vi", tol * 1e-4, V0=M, stop="error")
    plain = solve(chain_for, g, "line+vi", tol, V0=M, stop="error")
    fast = solve(chain_for, g, "line", tol, V0=M, stop="error")
    assert plain.stats.converged and fast.stats.converged and "+pi+" in fast.stats.method + "+"
    assert fast.stats.cycles >= 2                         # more than one policy was evaluated
    assert fast.stats.sweeps < 0.5 * plain.stats.sweeps
    assert np.max(np.abs(fast.V - ref.V)) <= fast.stats.error_estimate <= tol
    assert np.mean(fast.policy != ref.policy) < 0.005     # near-ties aside


def test_krylov_evaluation_does_not_depend_on_the_thread_count(inspection_small):
    cfg, g = inspection_small
    chain_for = lambda gg: inspection.chain(cfg, gg)  # noqa: E731
    value = solve(chain_for, g, "line", 1e-6, V0=cfg.model.penalty, stop="error")
    before = numba.get_num_threads()
    out = []
    for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
        numba.set_num_threads(threads)
        out.append(solve(chain_for, g, "line", 1e-8, improve=False, V0=0.0, policy=value.policy, time=True,
                         stop="error").V)
    numba.set_num_threads(before)
    assert np.array_equal(out[0], out[-1])


def test_krylov_phase_solves_a_slow_linear_pair_map_and_leaves_one_without_fixed_point_alone():
    """x <- A x + b with one mode at 0.999 a pair: plain pairs need ~14,000 to a change of 1e-9,
    BiCGSTAB a handful of iterations; the map x <- x + 1 has no fixed point (its Krylov space
    is degenerate), and V is returned untouched for the plain sweeps to report."""
    from dubins_nav.mca import krylov

    rates = np.array([0.999, 0.5, 0.2, 0.1, 0.0] * 40)
    b = np.linspace(1.0, 2.0, rates.size)

    def pair(x):
        x *= rates
        x += b
        return 0.0
    V = np.zeros(rates.size)
    sweeps, iterations, moved, met = krylov.evaluate(pair, V, 1e-9, 10_000)
    assert moved and met and iterations <= 10 and sweeps <= 4 * iterations + 2
    assert np.max(np.abs(V - b / (1 - rates))) < 1e-8

    def drift(x):
        x += 1.0
        return 1.0
    V = np.zeros(rates.size)
    _, _, moved, met = krylov.evaluate(drift, V, 1e-9, 10_000)
    assert not moved and not met and np.all(V == 0.0)


def test_tables_store_method_stop_and_estimate(inspection_small):
    cfg, g = inspection_small
    scfg = dataclasses.replace(cfg.solver, method="line", stop="error", tol=1e-6)
    sol = solve_min_time(lambda gg: inspection.chain(cfg, gg), g, scfg, cfg.model.penalty,
                         SweepProgress(quiet=True))
    attrs = sol.value.stats.as_attrs()
    assert attrs["method"].startswith("line") and attrs["stop"] == "error"
    assert 0 < attrs["error_estimate"] < 1e-6 and attrs["sweeps"] > 0
