"""numba kernels of the chapter 11 controllers: table lookups, the predicted state, and the
multi-step search (11.57)-(11.63) as BFS, DFS and BFSC (Appendix E).

One node of the search tree is the predicted state of the UAV relative to the waypoint
(r_w, phi_w) and to every obstacle (r_o[i], phi_o[i]), i < N; its score is
V_upper = max_i V(r_w, phi_w, r_o[i], phi_o[i]) (11.57) on the one 4-D table. A child is its parent
advanced by one decision step ``ds`` under one action (``predict``). The grid is passed as
``lo, step, n, periodic`` arrays of the 4 axes; lookups are the one compiled lookup (``lookup``:
nearest cell, or multilinear with wrapped angles and clamped distances, corners summed in the
order of ``grid.Grid.lookup``) so the plain-Python reference in ``control.navigation`` agrees to
the last bit.

Search results are (action index, depth, failed, V_upper at the root, best V_upper, nodes).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .. import lookup
from ..angles import wrap_scalar



@njit(cache=True)
def value_at(V, lo, step, n, periodic, linear, x0, x1, x2, x3):
    """V (4-D) at one point by nearest cell or multilinear interpolation (``lookup.value``)."""
    return lookup.value(V.reshape(-1), (x0, x1, x2, x3), lo, step, n, periodic, linear)


@njit(cache=True)
def v_upper(V, lo, step, n, periodic, linear, rw, pw, ro, po):
    """(11.57): the largest value over the obstacles; with none, the value with one obstacle at
    R_max straight behind (the table's least-influence cell)."""
    if ro.shape[0] == 0:
        return value_at(V, lo, step, n, periodic, linear, rw, pw, lo[2] + (n[2] - 1) * step[2], -math.pi)
    return _largest(V, lo, step, n, periodic, linear, rw, pw, ro, po)[1]


@njit(cache=True, inline="always")
def _largest(V, lo, step, n, periodic, linear, rw, pw, ro, po):
    """(index, value) of the obstacle of largest V(rw, pw, ro[i], po[i]), the first of ties
    (-1, -inf for none). The waypoint's brackets are shared by all obstacles (computed once; the
    sums are those of ``value_at``, to the last bit)."""
    best, best_i = -math.inf, -1
    if not linear:
        i0 = lookup.nearest_index(rw, lo[0], step[0], n[0], periodic[0])
        i1 = lookup.nearest_index(pw, lo[1], step[1], n[1], periodic[1])
        for i in range(ro.shape[0]):
            val = V[i0, i1, lookup.nearest_index(ro[i], lo[2], step[2], n[2], periodic[2]),
                    lookup.nearest_index(po[i], lo[3], step[3], n[3], periodic[3])]
            if val > best:
                best, best_i = val, i
        return best_i, best
    # the waypoint corners' weights ((1 w0') w1') and offsets, once per node: the products and
    # the corner order below are those of value_at, so the result is the same to the last bit
    a0, b0, w0 = lookup.bracket(rw, lo[0], step[0], n[0], periodic[0])
    a1, b1, w1 = lookup.bracket(pw, lo[1], step[1], n[1], periodic[1])
    s0, s1, s2 = n[1] * n[2] * n[3], n[2] * n[3], n[3]
    W01 = np.empty(4)
    off01 = np.empty(4, dtype=np.int64)
    for c in range(4):
        u0, u1 = c & 1, (c >> 1) & 1
        W01[c] = (1.0 * (w0 if u0 else 1.0 - w0)) * (w1 if u1 else 1.0 - w1)
        off01[c] = (b0 if u0 else a0) * s0 + (b1 if u1 else a1) * s1
    Vf = V.reshape(-1)
    for i in range(ro.shape[0]):
        a2, b2, w2 = lookup.bracket(ro[i], lo[2], step[2], n[2], periodic[2])
        a3, b3, w3 = lookup.bracket(po[i], lo[3], step[3], n[3], periodic[3])
        val = 0.0
        for c23 in range(4):
            u2, u3 = c23 & 1, (c23 >> 1) & 1
            x2, x3 = (w2 if u2 else 1.0 - w2), (w3 if u3 else 1.0 - w3)
            off23 = (b2 if u2 else a2) * s2 + (b3 if u3 else a3)
            for c in range(4):
                val = val + ((W01[c] * x2) * x3) * Vf[off01[c] + off23]
        if val > best:
            best, best_i = val, i
    return best_i, best


@njit(cache=True)
def predict(rw, pw, ro, po, u, ds, v, sig2, out_ro, out_po):
    """The predicted state after ``ds`` s under turn rate ``u``: the chain's mean motion
    (drift (11.13)-(11.16) times ds; the obstacles' mean position stays put, their distance's
    mean grows by the Ito term sig2 / (2 r_o)). Writes the obstacles into out_ro, out_po;
    returns the waypoint's (r_w, phi_w). Distances are kept positive."""
    nrw = max(rw + ds * (-v * math.cos(pw)), 1e-9)
    npw = wrap_scalar(pw + ds * (v * math.sin(pw) / rw - u))
    for i in range(ro.shape[0]):
        r = ro[i]
        out_ro[i] = max(r + ds * (-v * math.cos(po[i]) + 0.5 * sig2 / r), 1e-9)
        out_po[i] = wrap_scalar(po[i] + ds * (v * math.sin(po[i]) / r - u))
    return nrw, npw


@njit(cache=True)
def bfs(V, lo, step, n, periodic, linear, rw, pw, ro, po, actions, ds, v, sig2, n_max):
    """Breadth-first search (11.58)-(11.63): depth by depth, the sequence of least V_upper among
    all p^n of depth n; the first depth whose least V_upper is below the root's decides, with that
    sequence's first action. Returns (action index, depth, failed, V0, best, nodes); on failure
    the first action of the least V_upper over the whole tree."""
    N, p = ro.shape[0], actions.shape[0]
    v0 = v_upper(V, lo, step, n, periodic, linear, rw, pw, ro, po)
    c_rw, c_pw = np.empty(1), np.empty(1)
    c_ro, c_po = np.empty((1, N)), np.empty((1, N))
    c_first = np.zeros(1, dtype=np.int64)
    c_rw[0], c_pw[0] = rw, pw
    c_ro[0], c_po[0] = ro, po
    best_all, best_all_a, nodes = math.inf, 0, 0
    for depth in range(1, n_max + 1):
        m = c_rw.shape[0] * p
        n_rw, n_pw = np.empty(m), np.empty(m)
        n_ro, n_po = np.empty((m, N)), np.empty((m, N))
        n_first = np.empty(m, dtype=np.int64)
        best, best_k = math.inf, 0
        for j in range(c_rw.shape[0]):
            for a in range(p):
                k = j * p + a
                n_rw[k], n_pw[k] = predict(c_rw[j], c_pw[j], c_ro[j], c_po[j], actions[a], ds, v, sig2,
                                           n_ro[k], n_po[k])
                n_first[k] = a if depth == 1 else c_first[j]
                val = v_upper(V, lo, step, n, periodic, linear, n_rw[k], n_pw[k], n_ro[k], n_po[k])
                nodes += 1
                if val < best:
                    best, best_k = val, k
        if best < best_all:
            best_all, best_all_a = best, n_first[best_k]
        if best < v0:
            return n_first[best_k], depth, False, v0, best, nodes
        c_rw, c_pw, c_ro, c_po, c_first = n_rw, n_pw, n_ro, n_po, n_first
    return best_all_a, n_max, True, v0, best_all, nodes


@njit(cache=True)
def dfs(V, lo, step, n, periodic, linear, rw, pw, ro, po, actions, ds, v, sig2, n_max):
    """Depth-first search: the tree in pre-order (a node, then its children in action order,
    down to n_max), stopping at the first node whose V_upper is below the root's. Returns as
    ``bfs``; on failure the first action of the least V_upper over the whole tree."""
    N, p = ro.shape[0], actions.shape[0]
    v0 = v_upper(V, lo, step, n, periodic, linear, rw, pw, ro, po)
    s_rw, s_pw = np.empty(n_max + 1), np.empty(n_max + 1)
    s_ro, s_po = np.empty((n_max + 1, N)), np.empty((n_max + 1, N))
    s_rw[0], s_pw[0] = rw, pw
    s_ro[0], s_po[0] = ro, po
    a = np.zeros(n_max + 1, dtype=np.int64)
    best_all, best_all_a, nodes = math.inf, 0, 0
    depth = 1
    while depth > 0:
        if a[depth] == p:  # every child of depth-1 done: back up
            depth -= 1
            if depth > 0:
                a[depth] += 1
            continue
        s_rw[depth], s_pw[depth] = predict(s_rw[depth - 1], s_pw[depth - 1], s_ro[depth - 1], s_po[depth - 1],
                                           actions[a[depth]], ds, v, sig2, s_ro[depth], s_po[depth])
        val = v_upper(V, lo, step, n, periodic, linear, s_rw[depth], s_pw[depth], s_ro[depth], s_po[depth])
        nodes += 1
        if val < best_all:
            best_all, best_all_a = val, a[1]
        if val < v0:
            return a[1], depth, False, v0, val, nodes
        if depth < n_max:
            depth += 1
            a[depth] = 0
        else:
            a[depth] += 1
    return best_all_a, n_max, True, v0, best_all, nodes


@njit(cache=True)
def bfsc(V, lo, step, n, periodic, linear, rw, pw, ro, po, actions, ds, v, sig2, n_max):
    """BFS over constant sequences only (BFSC): at depth n, each action held n steps; the first
    depth whose least V_upper is below the root's decides. Returns as ``bfs``."""
    N, p = ro.shape[0], actions.shape[0]
    v0 = v_upper(V, lo, step, n, periodic, linear, rw, pw, ro, po)
    c_rw, c_pw = np.full(p, rw), np.full(p, pw)
    c_ro, c_po = np.empty((p, N)), np.empty((p, N))
    t_ro, t_po = np.empty(N), np.empty(N)
    for a in range(p):
        c_ro[a], c_po[a] = ro, po
    best_all, best_all_a, nodes = math.inf, 0, 0
    for depth in range(1, n_max + 1):
        best, best_a = math.inf, 0
        for a in range(p):
            c_rw[a], c_pw[a] = predict(c_rw[a], c_pw[a], c_ro[a], c_po[a], actions[a], ds, v, sig2, t_ro, t_po)
            c_ro[a], c_po[a] = t_ro, t_po
            val = v_upper(V, lo, step, n, periodic, linear, c_rw[a], c_pw[a], c_ro[a], c_po[a])
            nodes += 1
            if val < best:
                best, best_a = val, a
        if best < best_all:
            best_all, best_all_a = best, best_a
        if best < v0:
            return best_a, depth, False, v0, best, nodes
    return best_all_a, n_max, True, v0, best_all, nodes


@njit(cache=True)
def max_hazard(H, lo, step, n, periodic, linear, rw, pw, ro, po):
    """(11.56): index of the obstacle of the largest hazard and that hazard (-1, -inf for none)."""
    return _largest(H, lo, step, n, periodic, linear, rw, pw, ro, po)


@njit(cache=True)
def control_at(C, lo, step, n, periodic, rw, pw, ro, po, i):
    """The table's control (nearest cell) for the waypoint at (rw, pw) and obstacle ``i`` of
    (ro, po); with none (i < 0) one at R_max straight behind."""
    if i >= 0:
        r_o, p_o = ro[i], po[i]
    else:
        r_o, p_o = lo[2] + (n[2] - 1) * step[2], -math.pi
    return C[lookup.nearest_index(rw, lo[0], step[0], n[0], periodic[0]),
             lookup.nearest_index(pw, lo[1], step[1], n[1], periodic[1]),
             lookup.nearest_index(r_o, lo[2], step[2], n[2], periodic[2]),
             lookup.nearest_index(p_o, lo[3], step[3], n[3], periodic[3])]
