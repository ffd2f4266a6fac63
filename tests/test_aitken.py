"""The Aitken extrapolation of value iteration (mca/aitken.py) against a numpy reference."""

from __future__ import annotations

import math

import numba
import numpy as np

from dubins_nav.mca.aitken import Extrapolator


class _NaiveExtrapolator:
    """The same rule on numpy copies of the free cells' values (the form the engine had)."""

    def __init__(self, free, steady=2e-3, gap=10):
        self.free, self.steady, self.gap = free, steady, gap
        self.count, self.failures, self.enabled = 0, 0, True
        self.prev_V = self.prev_D = self.prev_policy = self.saved = None
        self.prev_rho, self.saved_residual, self.wait, self.rho = math.nan, math.inf, 0, 0.0

    def after_pair(self, V, policy, residual):
        if not self.enabled:
            return
        if self.wait > 0:
            self.wait -= 1
            if self.wait == 0 and residual >= self.saved_residual:
                V[self.free] = self.saved
                self.count -= 1
                self.failures += 1
                self.steady, self.gap = self.steady / 4, self.gap * 2
                self.enabled = self.failures < 3
            return
        x = V[self.free]
        moved = self.prev_policy is None or np.count_nonzero(policy != self.prev_policy) > 1e-4 * policy.size
        self.prev_policy = policy.copy()
        if moved or self.prev_V is None or not np.all(np.isfinite(x)):
            self.prev_V, self.prev_D, self.prev_rho = x.copy(), None, math.nan
            return
        D = x - self.prev_V
        self.prev_V = x.copy()
        if self.prev_D is not None:
            dd = float(np.sum(self.prev_D * self.prev_D))
            rho = float(np.sum(D * self.prev_D)) / dd if dd > 0 else math.nan
            if 0.5 < rho < 0.99999 and abs(rho - self.prev_rho) < self.steady * (1 - rho):
                self.saved, self.saved_residual, self.rho = x, residual, rho
                V[self.free] = x + D * (rho / (1.0 - rho))
                self.count += 1
                self.wait = self.gap
                self.prev_V, self.prev_D, self.prev_rho = None, None, math.nan
                return
            self.prev_rho = rho
        self.prev_D = D


def _pairs(extrapolator, V, policy, fixed, rates, n_pairs, move_at):
    """Apply the linear map V <- fixed + rates (V - fixed) on the free cells n_pairs times, the
    extrapolator after each; the policy moves in many cells at pair ``move_at``. Returns the
    max error after each pair."""
    errors = []
    for k in range(n_pairs):
        before = V.copy()
        V[:] = fixed + rates * (V - fixed)
        if k == move_at:
            policy[: policy.size // 2] += 1
        extrapolator.after_pair(V, policy, float(np.max(np.abs(V - before))))
        errors.append(float(np.max(np.abs(V - fixed))))
    return errors


def test_aitken_jump_removes_the_slow_mode_as_the_numpy_reference_does():
    rng = np.random.default_rng(3)
    n = 10_000
    free = rng.random(n) > 0.1
    fixed = np.where(free, rng.uniform(0.0, 50.0, n), 7.0)
    # a slow mode (0.97 a pair) in every free cell and a fast one (0.4) in half of them
    rates = np.where(free, np.where(rng.random(n) < 0.5, 0.97, 0.4), 1.0)
    start = np.where(free, fixed + rng.uniform(1.0, 2.0, n), 7.0)
    runs = {}
    for name, cls in (("fast", Extrapolator), ("naive", _NaiveExtrapolator)):
        V = start.copy()
        policy = np.zeros(n, dtype=np.int8)
        ex = cls(free)
        # 30 pairs: two jumps; later the errors are at rounding level, where the two sums' orders
        # of addition can decide a jump differently
        errors = _pairs(ex, V, policy, fixed, rates, 30, move_at=5)
        runs[name] = (V, ex.count, errors)
    (V, count, errors), (V_ref, count_ref, errors_ref) = runs["fast"], runs["naive"]
    assert count == count_ref == 2
    assert np.max(np.abs(V - V_ref)) < 1e-9
    assert np.allclose(errors, errors_ref, rtol=1e-9, atol=1e-12)
    plain = 1.0 * 0.97 ** 30            # the slow mode's least error after 30 plain pairs
    assert errors[-1] < 1e-3 * plain    # the jump removed it
    assert np.all(V[~free] == 7.0)      # terminal cells untouched


def test_aitken_undoes_a_jump_that_did_not_help():
    # differences shrinking by 0.8 a pair: a jump on the fourth pair; then pairs whose change
    # stays as large as before it: the jump is undone after ``gap`` pairs, V back to its values
    n = 1_000
    free = np.ones(n, dtype=bool)
    fixed = np.linspace(0.0, 1.0, n)
    policy = np.zeros(n, dtype=np.int8)
    for cls in (Extrapolator, _NaiveExtrapolator):
        ex = cls(free, gap=3)
        for k in range(4):
            V = fixed + 0.8 ** k
            ex.after_pair(V, policy, 0.8 ** k)
        assert ex.count == 1 and ex.wait == 3
        assert np.allclose(V, fixed, atol=1e-12)        # the jump went to the fixed point
        for _ in range(3):
            ex.after_pair(V, policy, 1.0)               # no smaller change than before the jump
        assert (ex.count, ex.failures, ex.steady) == (0, 1, 2e-3 / 4)
        assert np.array_equal(V, fixed + 0.8 ** 3)      # undone: the values before the jump


def test_aitken_bookkeeping_does_not_depend_on_the_thread_count():
    rng = np.random.default_rng(9)
    n = 50_000
    free = rng.random(n) > 0.05
    fixed = rng.uniform(0.0, 10.0, n)
    rates = np.where(rng.random(n) < 0.7, 0.95, 0.3)
    results = []
    for threads in (1, numba.config.NUMBA_NUM_THREADS):
        numba.set_num_threads(threads)
        try:
            V = fixed + 1.0
            ex = Extrapolator(free)
            _pairs(ex, V, np.zeros(n, dtype=np.int8), fixed, rates, 40, move_at=-1)
            results.append((V.copy(), ex.count, ex.rho))
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert results[0][1:] == results[1][1:]
    assert np.array_equal(results[0][0], results[1][0])
