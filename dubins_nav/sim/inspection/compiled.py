"""The compiled step loop of the team inspection (numba, ``cache=True``).

A mode of a run is flown by ``loop.simulate_mode``: this module's ``advance`` flies every step at
which nothing but the blues' motion changes (no inspection, no re-assignment), and hands the step
back to the Python step body (``loop._step``, the reference's own code) where the assignment may
change: the first step, a step with an inspection (9.7), a step of dynamic mode at which some
assignment could pass the switching rule (9.27), the last step. There scipy solves the min-max
assignment (9.20) (its tie-breaking, ``control.assignment``, is the study's), a few times a run.

Whether some assignment could pass (9.27) is decided here exactly, without the assignment itself:
the rule depends on the candidate only through its cost C^o = min over feasible assignments of the
longest expected time, the bottleneck value, found by a binary search over the table's entries with
a bipartite matching (``_bottleneck``; comparisons only, so C^o is bit-for-bit the entry scipy's
search finds). A step handed back for a switch that the Python side then does not make costs time,
never a different result: the Python body decides every step it is given.

The reds' tracks (``red_tracks``) and the blues' arcs are the numpy formulas of ``kinematics``
(``arc_step``'s sinc form, ``angles.wrap``) to the same bits; the relative bearing uses libm's
atan2 (numpy's SIMD arctan2 may differ in the last bit: a decision flips only when a state lies
within 1e-16 of a cell edge or the sector's edge, as in the duel and intercept kernels).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...angles import wrap_scalar
from ...control.compiled import beyond_time, kernel_view, one_on_one_control, pack, relative
from ...lookup import value as _lookup_value
from ...grid import EDGE_EPS

# advance's return codes: why it stopped at step k (the Python body runs step k in every case)
EVENT, END, TRACKS = 0, 1, 2


@njit(cache=True)
def red_tracks(start, v, sigma, dt, xi):
    """The reds' poses (steps + 1, M, 3) from ``start`` (M, 3) and standard normals ``xi`` (steps, M):
    ``world.RedTracks`` (straight exact arcs, then the heading's Euler-Maruyama step) to the same bits."""
    steps, m = xi.shape
    out = np.empty((steps + 1, m, 3))
    out[0] = start
    length = v * dt
    s = sigma * math.sqrt(dt)
    for k in range(steps):
        for i in range(m):
            th = out[k, i, 2]
            out[k + 1, i, 0] = out[k, i, 0] + length * math.cos(th + 0.0)
            out[k + 1, i, 1] = out[k, i, 1] + length * math.sin(th + 0.0)
            th1 = wrap_scalar(th + 0.0 * dt)
            out[k + 1, i, 2] = wrap_scalar(th1 + s * xi[k, i])
    return out


@njit(cache=True)
def blue_arc(pose, v, u, dt):
    """``kinematics.arc_step`` for one pose, in place, to the same bits (np.sinc's form)."""
    du = u * dt
    half = 0.5 * du
    if abs(du) < 1e-9:
        length = v * dt
    else:
        x = half / np.pi
        y = np.pi * x
        length = v * dt * (math.sin(y) / y)
    mid = pose[2] + half
    pose[0] = pose[0] + length * math.cos(mid)
    pose[1] = pose[1] + length * math.sin(mid)
    pose[2] = wrap_scalar(pose[2] + du)


@njit(cache=True)
def should_switch(current_cost, cost_at_switch, new_cost, p, threshold, on_reference):
    """``control.assignment.should_switch`` (9.27), without its argument checks."""
    reference = min(current_cost, cost_at_switch)
    stop_cost = reference if on_reference else cost_at_switch
    if stop_cost <= threshold or reference <= 0.0 or math.isinf(new_cost):
        return False
    if math.isinf(reference):
        return True
    return (reference - new_cost) / reference >= p


@njit(cache=True)
def _augment(j, allowed, seen, match_col):
    """Kuhn's augmenting path from row ``j`` (recursion depth at most the number of rows)."""
    for i in range(allowed.shape[1]):
        if allowed[j, i] and not seen[i]:
            seen[i] = True
            if match_col[i] < 0 or _augment(match_col[i], allowed, seen, match_col):
                match_col[i] = j
                return True
    return False


@njit(cache=True)
def _feasible_at(allowed):
    """``assignment._feasible_at``: is there an assignment satisfying (9.22) on ``allowed`` pairs?"""
    n, m = allowed.shape
    for j in range(n):
        if not allowed[j].any():
            return False
    if n < m:  # every blue to a distinct red
        a = allowed
    else:  # every red to a distinct blue
        a = allowed.T.copy()
    rows, cols = a.shape
    match_col = -np.ones(cols, dtype=np.int64)
    for j in range(rows):
        seen = np.zeros(cols, dtype=np.bool_)
        if not _augment(j, a, seen, match_col):
            return False
    return True


@njit(cache=True)
def _bottleneck(T):
    """C^o of ``assignment.minmax_assignment``: the least entry c of T such that an assignment
    satisfying (9.22) uses only pairs with T <= c (inf when none uses only finite pairs)."""
    finite = np.isfinite(T)
    values = np.unique(T.ravel()[finite.ravel()])
    if values.size == 0 or not _feasible_at(finite):
        return np.inf
    lo, hi = 0, values.size - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if _feasible_at(T <= values[mid]):
            hi = mid
        else:
            lo = mid + 1
    return values[hi]


@njit(cache=True)
def _lower_bound(T):
    """``assignment.cost_lower_bound``."""
    n, m = T.shape
    bound = -np.inf
    for j in range(n):
        bound = max(bound, T[j].min())
    if n >= m:
        for i in range(m):
            bound = max(bound, T[:, i].min())
    return bound


@njit(cache=True)
def _advance(tab, B, R, k, steps, alive, target, cost, dynamic, p, threshold, on_reference, by_assigned,
             linear, r_min, r_max, phi_max, alpha_max, v, dt, eps):
    n, m = B.shape[0], alive.shape[0]
    cols = np.flatnonzero(alive)
    pos = -np.ones(m, dtype=np.int64)
    for c in range(cols.shape[0]):
        pos[cols[c]] = c
    rel = np.empty((n, m, 3))
    T = np.empty((n, cols.shape[0]))
    while True:
        if k >= R.shape[0]:
            return k, TRACKS
        if k == steps:
            return k, END
        for j in range(n):
            for i in range(m):
                relative(B[j], R[k, i], rel[j, i])
        for i in range(m):  # (9.7): any alive red with a blue (its own with by_assigned) in its tail sector
            if not alive[i]:
                continue
            for j in range(n):
                if by_assigned and target[j] != i:
                    continue
                x = rel[j, i]
                if (x[0] > r_min + eps and x[0] <= r_max + eps and abs(x[1]) <= phi_max + eps
                        and abs(x[2]) <= alpha_max + eps):
                    return k, EVENT
        if dynamic:
            for j in range(n):
                for c in range(cols.shape[0]):
                    x = rel[j, cols[c]]
                    T[j, c] = _lookup_value(tab.time, x, tab.lo, tab.step, tab.n, tab.periodic, linear) + beyond_time(tab, x[0])
            now = -np.inf
            for j in range(n):
                now = max(now, T[j, pos[target[j]]])
            if n == 0:
                now = 0.0
            if should_switch(now, cost, _lower_bound(T), p, threshold, on_reference):
                if should_switch(now, cost, _bottleneck(T), p, threshold, on_reference):
                    return k, EVENT
        for j in range(n):
            u = one_on_one_control(tab, rel[j, target[j]], linear)
            blue_arc(B[j], v, u, dt)
        k += 1


@njit(cache=True)
def advance(table, B, R, k, steps, alive, target, cost, dynamic, p, threshold, on_reference, by_assigned,
            linear, r_min, r_max, phi_max, alpha_max, v, dt):
    """Fly the blues ``B`` (N, 3, moved in place) from step ``k`` toward their reds ``target`` (N,,
    indices into the reds) while the assignment in force (cost C_k(tau^s) ``cost``) stays: returns
    (k', why) with k' the first step the Python body must run (``EVENT``: an inspection or, with
    ``dynamic``, an assignment that may pass (9.27); ``END``: k' = steps; ``TRACKS``: the reds'
    tracks R (K, M, 3) end before k'). The sector (r_min, r_max, phi_max, alpha_max), the blues'
    speed v and the sample time dt as in the Python loop."""
    return _advance(kernel_view(table), B, R, k, steps, alive, target, cost, dynamic, p, threshold, on_reference,
                    by_assigned, linear, r_min, r_max, phi_max, alpha_max, v, dt, EDGE_EPS)


_PACKS: dict[int, tuple] = {}


def pack_cached(tbl):
    """The kernel table of an inspection table (``control.compiled.pack``), made once per table object
    (``control.roles.cached_role_table`` keeps one per file and group)."""
    hit = _PACKS.get(id(tbl))
    if hit is None or hit[0] is not tbl:
        hit = _PACKS[id(tbl)] = (tbl, pack(tbl))
    return hit[1]
