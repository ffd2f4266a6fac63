"""Min-max inspection assignment and the Markov-inequality switching rule (dissertation ch. 9, = ch. 6).

Blues ``B_j`` (UAVs, rows) inspect reds ``R_i`` (ground vehicles, columns). ``T[j, i]`` is the expected
time in seconds for blue ``j`` to reach the tail sector of red ``i``, read from the one-on-one inspection
table (``V_{j,i}(t)`` in the text); ``np.inf`` marks a pair that cannot happen. All functions here are
pure: arrays in, values out, no simulation and no state besides what the caller passes.

What is implemented
-------------------
* :func:`minmax_assignment` — the min-max assignment (9.20)-(9.22), written as the MILP (9.23)-(9.25)
  in the text, with the constraints exactly as (9.22) states them:

  - every blue is assigned to exactly one red: ``sum_i z_ji = 1`` for all ``j`` (all cases);
  - ``N >= M``: every red is covered by *at least* one blue (``sum_j z_ji >= 1``). So there are no idle
    blues: the ``N - M`` extra blues also get a red (blues may share a red, as in the A_0 assignment of
    Fig. 9.6 / section 9.6.1, "both B1 and B2 inspect the remaining ground vehicle R1"), and their
    expected times count in the maximum (9.20). A blue that should sit out (excluded from N_0, e.g.
    sent back to base, section 9.5) is left out of ``T`` by the caller;
  - ``N < M``: every red gets *at most* one blue (``sum_j z_ji <= 1``); ``M - N`` reds stay unassigned.

* :func:`assignment_cost` — the cost (9.26) of a given assignment: the longest expected time among its
  pairs.
* :func:`should_switch` — the switching rule (9.27) with the threshold of section 9.5.
* :func:`switching_threshold` — that threshold from a table: its smallest non-zero expected time.
* :func:`cost_lower_bound` — a cheap lower bound on every feasible cost, so that :func:`reassign` can
  skip solving (9.20) at the time steps where no assignment could pass (9.27) (an exact shortcut).
* :func:`reassign` — one re-assignment step of Fig. 9.5, ``mode="sequential"`` or ``"dynamic"``.

Reading Fig. 9.5: its flowchart re-solves (9.20) only at the start or while ``|N_0| < |M_0|``, and
otherwise goes straight back to the switching rule. But once a red leaves ``M_0`` the assignment in
force no longer satisfies (9.22) (a blue is left without its red), and the text re-solves after every
inspection in both cases: "after every inspection of a red by a blue we recompute the optimal
assignment" (section 9.5 summary), and in section 9.6.1 (2 blues, 2 reds left, ``N_0 >= M_0``) "at the
beginning of time interval D, a new optimal assignment is computed". :func:`reassign` does that.

How (9.20) is solved, and why not with a MILP solver
----------------------------------------------------
Exactly, by a bottleneck search: the optimum ``C^o`` is one of the distinct finite entries of ``T``; for a
candidate ``c`` the question "is there an assignment using only pairs with ``T <= c``" is a bipartite
matching question (``N < M``: a matching that saturates every blue; ``N >= M``: a matching that
saturates every red, plus at least one allowed red in every row, because the unmatched blues then take
any allowed red). Feasibility is monotone in ``c``, so a binary search over the sorted distinct entries
with :func:`scipy.sparse.csgraph.maximum_bipartite_matching` (Hopcroft-Karp) finds ``C^o`` in
``O(log(NM))`` matchings. It compares table values only, never forms a sum, so the returned bottleneck
is bit-for-bit an entry of ``T``, ``np.inf`` needs no big-M stand-in, and the answer is deterministic.
``scipy.optimize.milp`` (HiGHS) would solve the same problem, but through floating-point feasibility and
MIP-gap tolerances (a "solution" may violate ``V z <= mu`` by ~1e-6 or stop within the relative gap),
it cannot take ``inf`` coefficients, and among equal-cost optima it returns whichever the branch and bound
meets first. It is also slower: on 2x3 to 6x3 tables it took 7-8 ms per solve against 0.2-0.5 ms here
(one loaded 2-core CPU, scipy 1.17; both gave the same C^o).

Ties (secondary objective)
--------------------------
Many assignments usually share the optimal bottleneck (only the slowest pair fixes it). Among them we
return one that minimises the **sum of the assigned expected times** (so the other blues finish as early
as possible too), solved exactly with :func:`scipy.optimize.linear_sum_assignment` restricted to pairs
with ``T <= C^o``:

- ``N < M``: a rectangular assignment of every blue to a distinct red;
- ``N >= M``: write the sum as ``sum_j rowmin_j + sum_{matched} (T_ji - rowmin_j)``, where ``rowmin_j`` is
  blue ``j``'s smallest allowed time; a minimum-cost matching of every red to a distinct blue on the
  reduced costs ``T_ji - rowmin_j``, with every other blue on its own fastest allowed red, is optimal.

Remaining ties are broken by the deterministic order of these algorithms (and, for blues not needed to
cover a red, the lowest red index among equal times): the same ``T`` always gives the same pairs.

If every assignment that satisfies (9.22) uses an impossible (``inf``) pair, the cost is ``inf`` and we
return a feasible assignment with the fewest impossible pairs (then the smallest sum of the others).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import maximum_bipartite_matching

__all__ = [
    "Assignment",
    "assignment_cost",
    "cost_lower_bound",
    "is_feasible",
    "minmax_assignment",
    "reassign",
    "should_switch",
    "switching_threshold",
]

Mode = Literal["sequential", "dynamic"]
ThresholdOn = Literal["tau_s", "reference"]


@dataclass(frozen=True)
class Assignment:
    """An assignment ``A_k`` of blues to reds: the ``z_{j,i} = 1`` entries of (9.20).

    Attributes:
        pairs: ``(blue, red)`` row/column indices into the expected-time table, sorted by blue; one pair per
            blue (9.22, first constraint).
        cost: the assignment's cost (9.26) in seconds, ``max T[j, i]`` over ``pairs``, evaluated on the table
            the assignment was made from, i.e. ``C_k(tau^s)`` in (9.27) (``C^o`` for a fresh solution of
            (9.20)). ``0.0`` when there are no pairs.
        total: the sum of the assigned expected times on that table, seconds (the tie-break objective).
    """

    pairs: tuple[tuple[int, int], ...]
    cost: float
    total: float

    def red_of(self, blue: int) -> int | None:
        """The red assigned to ``blue``, or ``None`` if ``blue`` has no pair."""
        for j, i in self.pairs:
            if j == blue:
                return i
        return None


def _as_table(T: np.ndarray) -> np.ndarray:
    """Validate an expected-time table: 2-D, float, no NaN, no negative times (inf allowed)."""
    a = np.asarray(T, dtype=float)
    if a.ndim != 2:
        raise ValueError(f"expected-time table must be 2-D (blues x reds), got shape {a.shape}")
    if np.isnan(a).any():
        raise ValueError("expected-time table contains NaN; use np.inf for an impossible pair")
    if (a < 0).any():
        raise ValueError("expected-time table contains negative times")
    return a


def is_feasible(pairs: Sequence[tuple[int, int]], n_blues: int, n_reds: int) -> bool:
    """Whether ``pairs`` satisfy the constraints (9.22) for ``n_blues`` blues and ``n_reds`` reds.

    Every blue appears in exactly one pair; if ``n_blues >= n_reds`` every red appears at least once,
    otherwise every red at most once. Indices must lie in range.
    """
    blues = [j for j, _ in pairs]
    reds = [i for _, i in pairs]
    if sorted(blues) != list(range(n_blues)):
        return False
    if any(not 0 <= i < n_reds for i in reds):
        return False
    if n_blues >= n_reds:
        return set(reds) == set(range(n_reds))
    return len(set(reds)) == len(reds)


def assignment_cost(T: np.ndarray, pairs: Sequence[tuple[int, int]]) -> float:
    """The cost (9.26) ``C_k(t) = max_j V_{j,i}(t) z_{j,i}(t)`` of the assignment ``pairs`` on table ``T``.

    Args:
        T: (N, M) expected times at time ``t``, seconds.
        pairs: the assignment's ``(blue, red)`` pairs (indices into ``T``).

    Returns:
        The longest expected time among the pairs, seconds (``inf`` if a pair is impossible, ``0.0`` if
        there are no pairs).
    """
    a = _as_table(T)
    if not pairs:
        return 0.0
    j, i = np.asarray(pairs, dtype=int).T
    return float(a[j, i].max())


def cost_lower_bound(T: np.ndarray) -> float:
    """A lower bound on the cost (9.26) of every assignment satisfying (9.22), cheap to compute.

    Every blue takes one red, so the cost is at least ``max_j min_i T[j, i]``; if ``N >= M`` every red
    is covered, so it is also at least ``max_i min_j T[j, i]``. The bound is exact for ``N = 1``.
    :func:`reassign` uses it to skip solving (9.20) when no assignment could pass (9.27).

    Args:
        T: (N, M) expected times, seconds (``inf`` allowed), ``N, M >= 1``.

    Returns:
        The bound, seconds (``inf`` when some blue has only impossible pairs).
    """
    a = _as_table(T)
    n, m = a.shape
    if n == 0 or m == 0:
        return 0.0
    bound = float(a.min(axis=1).max())
    if n >= m:
        bound = max(bound, float(a.min(axis=0).max()))
    return bound


def _feasible_at(allowed: np.ndarray) -> bool:
    """Is there an assignment satisfying (9.22) that uses only ``allowed`` (N, M) pairs?"""
    n, m = allowed.shape
    if not allowed.any(axis=1).all():  # every blue needs one red
        return False
    graph = csr_matrix(allowed.astype(np.int8))
    if n < m:  # every blue to a distinct red
        match = maximum_bipartite_matching(graph, perm_type="column")
        return bool((match >= 0).all())
    match = maximum_bipartite_matching(graph, perm_type="row")  # for each red, its blue
    return bool((match >= 0).all())


def _min_sum(C: np.ndarray, allowed: np.ndarray) -> list[tuple[int, int]]:
    """Feasible (9.22) pairs on ``allowed`` entries minimising ``sum C``; ``C`` is finite where allowed."""
    n, m = C.shape
    if n < m:
        rows, cols = linear_sum_assignment(np.where(allowed, C, np.inf))
        return sorted(zip(rows.tolist(), cols.tolist()))
    masked = np.where(allowed, C, np.inf)
    best = masked.argmin(axis=1)  # lowest red index among equal times
    rowmin = masked[np.arange(n), best]
    reduced = np.where(allowed, C - rowmin[:, None], np.inf)
    reds, blues = linear_sum_assignment(reduced.T)  # every red to a distinct blue
    red_of = best.copy()
    red_of[blues] = reds
    return [(j, int(red_of[j])) for j in range(n)]


def minmax_assignment(T: np.ndarray) -> Assignment:
    """Solve the min-max inspection assignment (9.20)-(9.22) (the MILP (9.23)-(9.25)) exactly.

    Minimises the longest expected time ``max_j T[j, i] z_ji`` over assignments in which every blue gets
    exactly one red and, if ``N >= M``, every red at least one blue, else every red at most one blue.
    Among optimal assignments, returns one with the smallest sum of assigned times (module docstring).

    Args:
        T: (N blues, M reds) expected times, seconds; ``np.inf`` for an impossible pair.

    Returns:
        An :class:`Assignment` with ``N`` pairs, ``cost = C^o`` (an entry of ``T``, or ``inf`` if every
        feasible assignment uses an impossible pair) and ``total``. With ``N = 0`` the assignment is empty
        with cost ``0.0``.

    Raises:
        ValueError: for a malformed table (not 2-D, NaN, negative), or ``N > 0`` blues and no red
            (the first constraint of (9.22) cannot hold).
    """
    a = _as_table(T)
    n, m = a.shape
    if n == 0:
        return Assignment((), 0.0, 0.0)
    if m == 0:
        raise ValueError(f"{n} blue(s) and no red: (9.22) needs every blue assigned to one red")
    finite = np.isfinite(a)
    values = np.unique(a[finite])  # sorted distinct candidates for C^o
    if values.size and _feasible_at(finite):
        lo, hi = 0, values.size - 1  # invariant: feasible at values[hi]
        while lo < hi:
            mid = (lo + hi) // 2
            if _feasible_at(a <= values[mid]):
                hi = mid
            else:
                lo = mid + 1
        allowed = a <= values[hi]
        pairs = _min_sum(a, allowed)
    else:  # C^o = inf: fewest impossible pairs, then the smallest finite sum
        finite_part = np.where(finite, a, 0.0)
        weight = 1.0 + n * (float(finite_part.max()) if finite.any() else 0.0)
        pairs = _min_sum(finite_part + np.where(finite, 0.0, weight), np.ones_like(finite))
    chosen = np.array([a[j, i] for j, i in pairs])
    return Assignment(tuple((int(j), int(i)) for j, i in pairs), float(chosen.max()), float(chosen.sum()))


def switching_threshold(expected_time: np.ndarray) -> float:
    """The switching threshold ``C_`` of section 9.5: the smallest non-zero expected time of a table.

    "the threshold C_ is the smallest nonzero expected time in the discrete state-space of the numerical
    stochastic optimal control solution, i.e. the neighboring state-space cells surrounding the
    discretized tail sector" (section 9.5; 1.649 s in the example of section 9.6.1).

    Args:
        expected_time: the one-on-one expected-time table (any shape), seconds; zero on the tail sector.

    Returns:
        The smallest finite value ``> 0``, seconds.

    Raises:
        ValueError: if the table has no finite positive value.
    """
    t = np.asarray(expected_time, dtype=float)
    positive = t[np.isfinite(t) & (t > 0)]
    if positive.size == 0:
        raise ValueError("expected-time table has no finite positive value")
    return float(positive.min())


def should_switch(
    current_cost: float,
    cost_at_switch: float,
    new_cost: float,
    p: float,
    threshold: float,
    *,
    threshold_on: ThresholdOn = "tau_s",
) -> bool:
    """The Markov-inequality switching rule (9.27): switch from ``A_k`` to ``A_m`` at time ``t`` iff

        (min{C_k(t), C_k(tau^s)} - C_m(t)) / min{C_k(t), C_k(tau^s)} >= p,   p in (0, 1),

    and switching has not stopped at the threshold: "the switching stops once C(tau^s) <= C_" (section
    9.5). By the Markov inequality a switch then guarantees Pr{tau_F < min{C_k(t), C_k(tau^s)}} >= p (9.28).

    Args:
        current_cost: ``C_k(t)``, the current assignment's cost (9.26) now, seconds.
        cost_at_switch: ``C_k(tau^s)``, its cost when it became the assignment (the last switch or the last
            solution of (9.20)), seconds.
        new_cost: ``C_m(t)``, the candidate assignment's cost now, seconds.
        p: the rule's parameter, a fraction in (0, 1) (``p = 0.05`` in section 9.6.1).
        threshold: ``C_ >= 0``, seconds (see :func:`switching_threshold`).
        threshold_on: what is compared with the threshold. ``"tau_s"`` (default, the text):
            ``C_k(tau^s) <= C_`` stops switching. ``"reference"``: ``min{C_k(t), C_k(tau^s)} <= C_`` stops it,
            i.e. also when the current cost has dropped to the threshold since the last switch.

    Returns:
        True iff the switch takes place. Never for a relative improvement below ``p``, never once the
        compared cost is ``<=`` the threshold, never to an impossible (``inf``) assignment.
    """
    if not 0.0 < p < 1.0:
        raise ValueError(f"p must lie in (0, 1) as (9.27) requires, got {p}")
    if not (math.isfinite(threshold) and threshold >= 0.0):
        raise ValueError(f"threshold must be finite and >= 0, got {threshold}")
    for name, c in (("current_cost", current_cost), ("cost_at_switch", cost_at_switch), ("new_cost", new_cost)):
        if math.isnan(c) or c < 0:
            raise ValueError(f"{name} must be a time >= 0 (inf allowed), got {c}")
    if threshold_on not in ("tau_s", "reference"):
        raise ValueError(f"threshold_on must be 'tau_s' or 'reference', got {threshold_on!r}")
    reference = min(current_cost, cost_at_switch)
    stop_cost = cost_at_switch if threshold_on == "tau_s" else reference
    if stop_cost <= threshold or reference <= 0.0 or math.isinf(new_cost):
        return False
    if math.isinf(reference):  # the limit of (9.27): any finite alternative is a full improvement
        return True
    return (reference - new_cost) / reference >= p


def reassign(
    T: np.ndarray,
    current: Assignment | None,
    mode: Mode,
    p: float,
    threshold: float,
    inspection_happened: bool,
    *,
    threshold_on: ThresholdOn = "tau_s",
) -> tuple[Assignment, bool]:
    """One re-assignment step of Fig. 9.5 at time ``t`` on the current expected-time table.

    * No assignment yet (``current is None``) or a red was just inspected (``inspection_happened``, and the
      caller has already removed it, and any excluded blue, from ``T``): solve (9.20) afresh. This is
      "after every inspection of a red by a blue we recompute the optimal assignment for the current
      positions of all agents" (section 9.5 summary; also section 9.6.1, interval D, and the definition of
      the sequential re-assignment in section 9.6.2).
    * Otherwise, ``mode="sequential"``: keep ``current`` ("the assignment is computed only at the beginning
      of the simulation, and after the inspection of each red", section 9.6.2).
    * Otherwise, ``mode="dynamic"``: the candidate ``A_m`` is the min-max optimum (9.20) on ``T``; switch to it
      iff :func:`should_switch` with ``C_k(t) = assignment_cost(T, current.pairs)``,
      ``C_k(tau^s) = current.cost`` and ``C_m(t)`` says so (9.27). The optimum is the candidate that
      maximises the left side of (9.27), so if any assignment passes the rule, it does. (9.20) is not
      solved when :func:`cost_lower_bound` already fails the rule (then every assignment fails it).

    Args:
        T: (N, M) expected times now, seconds (``inf`` for impossible pairs), rows/columns as ``current``.
        current: the assignment in force, with ``cost = C_k(tau^s)``; ``None`` at the start.
        mode: ``"sequential"`` or ``"dynamic"``.
        p: the (9.27) parameter in (0, 1).
        threshold: the threshold ``C_``, seconds.
        inspection_happened: a red was inspected since the last call.
        threshold_on: passed to :func:`should_switch`.

    Returns:
        ``(assignment, switched)``: the assignment in force after this step (``current`` itself when kept,
        so its ``cost`` stays ``C_k(tau^s)``) and whether a (9.27) switch happened. A fresh solution after
        an inspection or at the start is not a switch (``switched = False``).
    """
    if mode not in ("sequential", "dynamic"):
        raise ValueError(f"mode must be 'sequential' or 'dynamic', got {mode!r}")
    a = _as_table(T)
    if current is None or inspection_happened:
        return minmax_assignment(a), False
    if not is_feasible(current.pairs, *a.shape):
        raise ValueError(f"current assignment {current.pairs} does not fit a {a.shape} table under (9.22); "
                         "pass inspection_happened=True when the sets of blues or reds change")
    if mode == "sequential":
        return current, False
    ck_now = assignment_cost(a, current.pairs)
    # (9.27) is monotone in C_m(t) (also in floating point), and C_m(t) >= cost_lower_bound: when even
    # the bound cannot pass the rule, no assignment can, and solving (9.20) is skipped. Exact shortcut.
    if not should_switch(ck_now, current.cost, cost_lower_bound(a), p, threshold, threshold_on=threshold_on):
        return current, False
    candidate = minmax_assignment(a)
    if candidate.pairs == current.pairs:
        return current, False
    if should_switch(ck_now, current.cost, candidate.cost, p, threshold, threshold_on=threshold_on):
        return candidate, True
    return current, False
