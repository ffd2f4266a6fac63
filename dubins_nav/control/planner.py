"""The planner a chapter 11 UAV asks for help when its search fails: the shortest path in the plane
from the UAV to the waypoint around every obstacle at once, and its first corner as a sub-goal.

The multi-step search (11.57)-(11.63) descends V_upper, the largest of the single-obstacle values,
and a concave set of obstacles (the semicircular wall of Fig. 11.4) is a local minimum of it: every
single-obstacle value says "pass me at the side", where the neighbour stands. The text's remedy is
to "request help from a planner that has a more holistic view"; this is that planner. It knows
only where the obstacles are (their mean positions now) and plans a path of straight segments that
keeps ``clearance`` from each (by default the collision distance d plus one turn radius, so that
the UAV can turn at full rate anywhere along it). The UAV flies to the path's first corner by the
table's own control for that corner with no obstacle in reach (the table's cell of an obstacle at
R_max straight behind): the Dubins vehicle's quickest way to a point, where a pure pursuit of it
would circle a corner within two turn radii to its side. Help ends when the straight line to the
waypoint keeps the clearance.

The path is the shortest in a visibility graph: the start, the goal and ``K`` corners on a circle
around each obstacle (radius ``clearance / cos(pi / K)``, so the polygon through them keeps
``clearance`` along its edges), an edge wherever the segment keeps ``clearance`` from every
obstacle; corners within ``clearance`` of another obstacle are not nodes. An obstacle already
closer than ``clearance`` to the start (or the goal) is kept at its present distance from the
segments leaving the start (reaching the goal), so a UAV inside the margin can still move away.

``shortest_path_corner`` is compiled (a dense A* search, at worst O((KN)^2 N)); ``naive_corner``
builds the same graph with shapely and solves it with scipy's Dijkstra, the slow reference the
tests use. ``follow`` is one step of the help: it replans and keeps the corner it steers to unless
the new path is shorter (two paths around a symmetric wall are equally long: without this the
corner would flip from side to side).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

CORNERS = 16  # corners per obstacle: the polygon's edges keep within 2 % of the circle


@njit(cache=True, inline="always")
def _segment_distance(ax, ay, bx, by, cx, cy):
    """Distance (m) from the point c to the segment ab."""
    ex, ey = bx - ax, by - ay
    L = ex * ex + ey * ey
    t = 0.0
    if L > 0:
        t = min(1.0, max(0.0, ((cx - ax) * ex + (cy - ay) * ey) / L))
    return math.hypot(ax + t * ex - cx, ay + t * ey - cy)


@njit(cache=True)
def graph_nodes(sx, sy, gx, gy, Ox, Oy, clearance, K):
    """The visibility graph's nodes: (x, y) arrays with the start first, the goal second, then the
    kept corners of every obstacle."""
    N = Ox.shape[0]
    xs, ys = np.empty(2 + K * N), np.empty(2 + K * N)
    xs[0], ys[0], xs[1], ys[1] = sx, sy, gx, gy
    m = 2
    rho = clearance / math.cos(math.pi / K)
    for i in range(N):
        for k in range(K):
            a = 2.0 * math.pi * k / K
            x, y = Ox[i] + rho * math.cos(a), Oy[i] + rho * math.sin(a)
            inside = False
            for j in range(N):
                if j != i and math.hypot(x - Ox[j], y - Oy[j]) < clearance:
                    inside = True
                    break
            if not inside:
                xs[m], ys[m] = x, y
                m += 1
    return xs[:m], ys[:m]


@njit(cache=True)
def _segment_clear(ax, ay, bx, by, Ox, Oy, clearance, relax_a, relax_b):
    """Whether the segment ab keeps ``clearance`` from every obstacle; at an end marked ``relax``
    (the UAV, the goal) an obstacle already nearer than the clearance need only keep its distance
    from that end."""
    for i in range(Ox.shape[0]):
        r = clearance
        if relax_a:
            r = min(r, math.hypot(ax - Ox[i], ay - Oy[i]))
        if relax_b:
            r = min(r, math.hypot(bx - Ox[i], by - Oy[i]))
        if _segment_distance(ax, ay, bx, by, Ox[i], Oy[i]) < r * (1.0 - 1e-12):
            return False
    return True


@njit(cache=True)
def shortest_path_corner(sx, sy, gx, gy, Ox, Oy, clearance, K=CORNERS):
    """The first corner (x, y) after the start on the shortest path from (sx, sy) to (gx, gy) that
    keeps ``clearance`` (m) from the obstacles at (Ox, Oy) (N,), its length (m), and whether one
    exists. The corner is the goal itself when the straight line is clear."""
    xs, ys = graph_nodes(sx, sy, gx, gy, Ox, Oy, clearance, K)
    M = xs.shape[0]
    dist = np.full(M, math.inf)
    prev = np.full(M, -1, dtype=np.int64)
    done = np.zeros(M, dtype=np.bool_)
    h = np.empty(M)  # A*'s heuristic: the straight distance to the goal (consistent: no node is
    for j in range(M):  # taken too early, so the path is Dijkstra's)
        h[j] = math.hypot(gx - xs[j], gy - ys[j])
    dist[0] = 0.0
    for _ in range(M):  # dense: the graph is complete up to the blocked edges
        a, best = -1, math.inf
        for j in range(M):
            if not done[j] and dist[j] + h[j] < best:
                a, best = j, dist[j] + h[j]
        if a < 0 or a == 1:
            break
        done[a] = True
        for b in range(M):
            if done[b]:
                continue
            w = dist[a] + math.hypot(xs[b] - xs[a], ys[b] - ys[a])
            if w < dist[b] and _segment_clear(xs[a], ys[a], xs[b], ys[b], Ox, Oy, clearance, a < 2, b < 2):
                dist[b], prev[b] = w, a
    if not math.isfinite(dist[1]):
        return sx, sy, math.inf, False
    j = 1
    while prev[j] != 0:
        j = prev[j]
    return xs[j], ys[j], dist[1], True


def naive_corner(sx, sy, gx, gy, Ox, Oy, clearance, K=CORNERS):
    """``shortest_path_corner`` written plainly: the same nodes, every edge tested by shapely's
    segment-point distance, scipy's Dijkstra. Returns (x, y, length, found)."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra
    from shapely.geometry import LineString, Point

    Ox, Oy = np.asarray(Ox, dtype=float), np.asarray(Oy, dtype=float)
    xs, ys = graph_nodes(float(sx), float(sy), float(gx), float(gy), Ox, Oy, float(clearance), K)
    pts = [Point(o) for o in zip(Ox, Oy)]
    r_start = [min(clearance, Point(sx, sy).distance(p)) for p in pts]
    r_goal = [min(clearance, Point(gx, gy).distance(p)) for p in pts]
    M = len(xs)
    W = np.zeros((M, M))
    for a in range(M):
        for b in range(a + 1, M):
            seg = LineString([(xs[a], ys[a]), (xs[b], ys[b])])
            ok = True
            for i, p in enumerate(pts):
                r = clearance
                if 0 in (a, b):
                    r = min(r, r_start[i])
                if 1 in (a, b):
                    r = min(r, r_goal[i])
                if seg.distance(p) < r * (1 - 1e-12):
                    ok = False
                    break
            if ok:
                W[a, b] = W[b, a] = max(math.hypot(xs[b] - xs[a], ys[b] - ys[a]), 1e-300)
    dist, pred = dijkstra(csr_matrix(W), indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        return float(sx), float(sy), math.inf, False
    j = 1
    while pred[j] != 0:
        j = pred[j]
    return float(xs[j]), float(ys[j]), float(dist[1]), True


@njit(cache=True)
def follow(sx, sy, cx, cy, gx, gy, Ox, Oy, clearance, K=CORNERS):
    """One step of help from (sx, sy) to the goal (gx, gy), steering to the corner (cx, cy): returns
    the corner to steer to now and whether help goes on. The shortest path is planned again (the
    obstacles move); its first corner replaces the current one only if it is shorter (by 1e-9
    relative) than the path through the current corner. Help ends when the straight line to the
    goal keeps the clearance, or no path exists."""
    nx, ny, L, ok = shortest_path_corner(sx, sy, gx, gy, Ox, Oy, clearance, K)
    if not ok or (nx == gx and ny == gy):
        return gx, gy, False
    if nx == cx and ny == cy:
        return cx, cy, True
    via = math.inf
    if _segment_clear(sx, sy, cx, cy, Ox, Oy, clearance, True, False):
        _, _, rest, ok_c = shortest_path_corner(cx, cy, gx, gy, Ox, Oy, clearance, K)
        if ok_c:
            via = math.hypot(cx - sx, cy - sy) + rest
    if L < via * (1.0 - 1e-9):
        return nx, ny, True
    return cx, cy, True

