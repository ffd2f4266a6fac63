"""Min-max assignment (9.20)-(9.25), the switching rule (9.27) and the Fig. 9.5 re-assignment step."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from dubins_nav.control.assignment import (
    Assignment,
    assignment_cost,
    cost_lower_bound,
    is_feasible,
    minmax_assignment,
    reassign,
    should_switch,
    switching_threshold,
)


def brute_force(T: np.ndarray) -> tuple[float, float]:
    """(min bottleneck, min sum among bottleneck optima) over every blue -> red map satisfying (9.22)."""
    n, m = T.shape
    best = (math.inf, math.inf)
    found = False
    for reds in itertools.product(range(m), repeat=n):
        pairs = list(enumerate(reds))
        if not is_feasible(pairs, n, m):
            continue
        found = True
        times = [T[j, i] for j, i in pairs]
        best = min(best, (max(times), sum(times)))
    assert found
    return best


def random_tables(seed: int = 20240611, count: int = 240):
    """Small tables, N, M in 1..4, both N >= M and N < M: real times, integer ties, inf entries."""
    rng = np.random.default_rng(seed)
    for k in range(count):
        n, m = int(rng.integers(1, 5)), int(rng.integers(1, 5))
        kind = k % 4
        if kind == 0:
            T = rng.uniform(1.0, 100.0, (n, m))
        elif kind == 1:  # many ties
            T = rng.integers(1, 4, (n, m)).astype(float)
        elif kind == 2:  # ties and impossible pairs
            T = rng.integers(0, 6, (n, m)).astype(float)
            T[rng.random((n, m)) < 0.3] = np.inf
        else:  # real times and impossible pairs, sometimes a whole row or column
            T = rng.uniform(0.5, 50.0, (n, m))
            T[rng.random((n, m)) < 0.25] = np.inf
            if rng.random() < 0.2:
                T[rng.integers(n)] = np.inf
        yield T


def test_minmax_matches_brute_force_and_is_feasible():
    """Optimality (9.20): the bottleneck equals brute force exactly, the pairs satisfy (9.22), the cost is
    the pairs' maximum (9.26) and the sum is minimal among bottleneck optima (the documented tie-break)."""
    cases = {"ge": 0, "lt": 0, "inf_cost": 0}
    for T in random_tables():
        n, m = T.shape
        a = minmax_assignment(T)
        cost, total = brute_force(T)
        assert is_feasible(a.pairs, n, m), (T, a)
        assert a.cost == cost, (T, a, cost)
        assert a.cost == assignment_cost(T, a.pairs)
        if math.isfinite(cost):
            assert a.total == pytest.approx(total, rel=1e-12, abs=0), (T, a, total)
        else:
            cases["inf_cost"] += 1
        cases["ge" if n >= m else "lt"] += 1
    assert cases["ge"] > 50 and cases["lt"] > 50 and cases["inf_cost"] > 3, cases


def test_n_ge_m_all_blues_assigned_reds_covered():
    """(9.22), N >= M: no blue idles; extra blues join a red and count in the maximum."""
    T = np.array([[5.0, 9.0],
                  [8.0, 3.0],
                  [7.0, 6.0]])
    a = minmax_assignment(T)
    assert a.pairs == ((0, 0), (1, 1), (2, 1))  # blue 2's best is red 1 (6 s < 7 s)
    assert a.cost == 6.0 and a.total == 14.0
    # A blue that can only take a slow red raises the bottleneck: it is part of (9.20).
    T2 = np.array([[1.0, 2.0], [2.0, 1.0], [40.0, 50.0]])
    assert minmax_assignment(T2).cost == 40.0


def test_n_lt_m_distinct_reds_some_unassigned():
    """(9.22), N < M: each blue its own red, reds may stay unassigned; the second example of 9.6.1."""
    T = np.array([[31.7, 37.3, 50.0],
                  [11.0, 28.1, 45.0]])
    a = minmax_assignment(T)
    assert a.pairs == ((0, 0), (1, 1)) and a.cost == 31.7  # section 9.6.1: 31.7 s beats 37.3 s
    assert len({i for _, i in a.pairs}) == 2


def test_tie_break_minimises_sum():
    """Among equal bottlenecks the smaller sum of assigned times wins."""
    T = np.array([[10.0, 10.0],
                  [1.0, 9.0]])
    a = minmax_assignment(T)
    assert a.cost == 10.0 and a.pairs == ((0, 1), (1, 0)) and a.total == 11.0


def test_inf_entries_and_edge_cases():
    """Impossible pairs are avoided when possible; cost inf only when unavoidable; empty/invalid tables."""
    inf = np.inf
    assert minmax_assignment(np.array([[inf, 4.0], [2.0, inf]])).pairs == ((0, 1), (1, 0))
    a = minmax_assignment(np.array([[inf, inf], [2.0, 3.0]]))
    assert a.cost == inf and is_feasible(a.pairs, 2, 2)
    empty = minmax_assignment(np.zeros((0, 3)))
    assert empty.pairs == () and empty.cost == 0.0
    with pytest.raises(ValueError, match="no red"):
        minmax_assignment(np.zeros((2, 0)))
    with pytest.raises(ValueError, match="NaN"):
        minmax_assignment(np.array([[np.nan]]))
    with pytest.raises(ValueError, match="negative"):
        minmax_assignment(np.array([[-1.0]]))


def test_deterministic():
    """The same T gives the same pairs, also for tables full of ties."""
    for T in itertools.islice(random_tables(seed=7), 60):
        first = minmax_assignment(T)
        for _ in range(3):
            assert minmax_assignment(T.copy()) == first
    T = np.full((4, 3), 5.0)
    assert minmax_assignment(T).pairs == minmax_assignment(T.copy()).pairs


def test_switch_rule_below_p_never():
    """(9.27): a relative improvement below p never switches, whatever the costs."""
    rng = np.random.default_rng(3)
    for _ in range(500):
        p = float(rng.uniform(0.01, 0.9))
        ck_now, ck_tau = rng.uniform(2.0, 200.0, 2)
        ref = min(ck_now, ck_tau)
        gain = float(rng.uniform(-0.5, p * (1 - 1e-9)))
        cm = ref * (1.0 - gain)
        assert not should_switch(ck_now, ck_tau, cm, p, threshold=1.649)


def test_switch_rule_above_p_switches_and_uses_min_reference():
    """(9.27): a clear improvement above p switches; the reference is min{C_k(t), C_k(tau^s)}."""
    assert should_switch(30.0, 31.7, 25.0, p=0.05, threshold=1.649)  # (30 - 25) / 30 = 0.167
    assert should_switch(30.0, 31.7, 28.5, p=0.05, threshold=1.649)  # exactly 0.05: ">= p"
    # Current cost rose to 40 s since the last switch at 20 s: 19 s is 5 % of 20 s, not of 40 s.
    assert not should_switch(40.0, 20.0, 19.5, p=0.05, threshold=1.649)
    assert should_switch(40.0, 20.0, 18.9, p=0.05, threshold=1.649)
    assert not should_switch(30.0, 31.7, np.inf, p=0.05, threshold=1.649)
    assert should_switch(np.inf, np.inf, 50.0, p=0.05, threshold=1.649)


def test_switch_rule_never_below_threshold():
    """Section 9.5: switching stops once C_k(tau^s) <= C_; with threshold_on="reference" also once
    min{C_k(t), C_k(tau^s)} <= C_."""
    C_ = 1.649
    for cm in (0.0, 0.5, 1.0):
        assert not should_switch(10.0, C_, cm, p=0.05, threshold=C_)
        assert not should_switch(10.0, 1.2, cm, p=0.05, threshold=C_)
        assert not should_switch(1.6, 10.0, cm, p=0.05, threshold=C_, threshold_on="reference")
    assert should_switch(1.6, 10.0, 0.0, p=0.05, threshold=C_)  # text: only C_k(tau^s) is compared
    with pytest.raises(ValueError):
        should_switch(10.0, 10.0, 5.0, p=1.0, threshold=C_)
    with pytest.raises(ValueError):
        should_switch(10.0, 10.0, 5.0, p=0.0, threshold=C_)


def test_switching_threshold_smallest_nonzero():
    """C_ is the smallest non-zero finite expected time of the table (section 9.5)."""
    table = np.array([[0.0, 0.0, 1.649], [2.5, np.inf, 3.0]])
    assert switching_threshold(table) == 1.649
    with pytest.raises(ValueError):
        switching_threshold(np.zeros(3))


def test_reassign_sequential_and_dynamic():
    """Fig. 9.5: solve at the start and after inspections; sequential keeps the assignment between them;
    dynamic switches by (9.27) and keeps C_k(tau^s) as the kept assignment's cost."""
    T0 = np.array([[10.0, 20.0], [20.0, 12.0]])
    a0, switched = reassign(T0, None, "dynamic", 0.05, 1.649, False)
    assert a0.pairs == ((0, 0), (1, 1)) and a0.cost == 12.0 and not switched
    T1 = np.array([[30.0, 8.0], [9.0, 31.0]])  # reds moved: the crossed assignment is now far better
    kept, switched = reassign(T1, a0, "sequential", 0.05, 1.649, False)
    assert kept is a0 and not switched
    new, switched = reassign(T1, a0, "dynamic", 0.05, 1.649, False)
    assert switched and new.pairs == ((0, 1), (1, 0)) and new.cost == 9.0
    # A small improvement (below p of min{C_k(t), C_k(tau^s)} = 12) keeps the assignment and its cost.
    T2 = np.array([[10.0, 11.6], [11.6, 13.0]])
    kept, switched = reassign(T2, a0, "dynamic", 0.05, 1.649, False)
    assert kept is a0 and kept.cost == 12.0 and not switched
    # After an inspection (red 1 removed by the caller) both modes re-solve (9.20); not a switch.
    T3 = np.array([[7.0], [4.0]])
    for mode in ("sequential", "dynamic"):
        a, switched = reassign(T3, new, mode, 0.05, 1.649, True)
        assert a == Assignment(((0, 0), (1, 0)), 7.0, 11.0) and not switched
    with pytest.raises(ValueError, match="inspection_happened"):
        reassign(T3, new, "dynamic", 0.05, 1.649, False)
    with pytest.raises(ValueError, match="mode"):
        reassign(T0, a0, "greedy", 0.05, 1.649, False)  # type: ignore[arg-type]


def test_cost_lower_bound_never_exceeds_the_optimum():
    """cost_lower_bound <= C^o (9.20) on random tables of both cases, with equality for a single blue."""
    for T in random_tables(seed=99, count=160):
        lb, opt = cost_lower_bound(T), brute_force(T)[0]
        assert lb <= opt or (math.isinf(lb) and math.isinf(opt)), (T, lb, opt)
        if T.shape[0] == 1:
            assert lb == opt


def _reassign_without_shortcut(T, current, p, threshold):
    """The dynamic step of Fig. 9.5 written plainly: always solve (9.20), then apply (9.27)."""
    candidate = minmax_assignment(T)
    if candidate.pairs != current.pairs and should_switch(assignment_cost(T, current.pairs), current.cost,
                                                          candidate.cost, p, threshold):
        return candidate, True
    return current, False


def test_reassign_shortcut_changes_no_decision():
    """reassign skips solving (9.20) when the lower bound already fails (9.27); on random walks of
    tables (both cases, ties) it makes exactly the decisions of the plain rule."""
    rng = np.random.default_rng(5)
    switches = 0
    for case in range(60):
        n, m = int(rng.integers(1, 5)), int(rng.integers(1, 5))
        T = rng.uniform(2.0, 60.0, (n, m))
        a = b = minmax_assignment(T)
        for _ in range(40):
            T = np.maximum(T + rng.normal(0.0, 3.0, T.shape) - 0.5, 0.0)
            if case % 3 == 0:
                T = np.round(T)  # ties
            p = 0.05 if case % 2 else 0.2
            a, sa = reassign(T, a, "dynamic", p, 1.649, False)
            b, sb = _reassign_without_shortcut(T, b, p, 1.649)
            assert (a, sa) == (b, sb)
            switches += sa
    assert switches > 20, switches
