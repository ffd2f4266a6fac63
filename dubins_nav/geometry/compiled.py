"""The shadow geometry of ``shadows`` compiled (numba, ``cache=True``): for one target position the
buildings' shadows (10.14)-(10.15), the in-shadow test and the shadow-describing obstacles (Fig.
10.3c), the kernels of the urban scenario's compiled step loop (``sim.urban.compiled``).

Each kernel is the numpy / GEOS computation of ``shadows`` to the same bits (tests/test_shadows.py
holds them equal on the study's target positions, ties and collinear images included):

- the hull of a shadow is GEOS's ring as ``compute_shadows`` reads it: GEOS's convex hull is the
  clockwise ring from the lowest (then leftmost) image with exactly collinear vertices dropped (here
  Andrew's monotone chain, then that ring); ``simplify`` is Douglas-Peucker at ``HULL_TOL`` on that
  closed ring, its closing vertex dropped too when within the tolerance of the chord of its
  neighbours (GEOS >= 3.12); ``orient_polygons`` reverses the ring, keeping its first vertex;
- the edge normals, offsets, obstacle steps and disc clipping are ``shadows``' numpy formulas
  operation by operation (the C hypot both sides).

One difference is left: ``Shadows.signed`` evaluates n . p with numpy's matmul (OpenBLAS, fused
multiply-adds), here n_x p_x + n_y p_y + c, so a half-plane value may differ in the last bit; a
point's in-shadow or interior flag differs only when that value lies within an ulp (about 1e-13 m)
of +-EPS.

Shapes: ``points`` (B, K, 3) building sample points [x_k, y_k, h_k] (m); a target position (tx,
ty) (m); per shadow b of a ``Rings`` its vertex count nv[b] <= K, vertices hx[b, :nv[b]], hy[b,
:nv[b]] counter-clockwise with hx[b, nv[b]] = hx[b, 0] (edge i from vertex i to i + 1), and its
half-planes nx, ny, c [b, i] of edge i (n . p + c <= 0 inside, n the unit outward normal).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .shadows import EPS, HULL_TOL, Shadows


class Rings(NamedTuple):
    """The shadows of B buildings of K points each for one target position (see the module's
    shapes): ``nv`` (B,) int64, ``hx``, ``hy`` (B, K + 1) and ``nx``, ``ny``, ``c`` (B, K) float64;
    the kernels fill them in place. Made by ``rings``."""

    nv: np.ndarray
    hx: np.ndarray
    hy: np.ndarray
    nx: np.ndarray
    ny: np.ndarray
    c: np.ndarray


class HullWork(NamedTuple):
    """Scratch of ``shadow_rings`` for K points a building: the images (vx, vy) (K,), the sort
    order (K,), the chain (cx, cy) (2K + 1,), GEOS's ring (rx, ry) and its kept flags (2K + 2,),
    and the Douglas-Peucker stack (2K + 4, 2). Made by ``hull_work``."""

    vx: np.ndarray
    vy: np.ndarray
    order: np.ndarray
    cx: np.ndarray
    cy: np.ndarray
    rx: np.ndarray
    ry: np.ndarray
    use: np.ndarray
    stack: np.ndarray


@njit(cache=True)
def rings(b, k):
    """Empty ``Rings`` for ``b`` buildings of ``k`` points each."""
    return Rings(np.zeros(b, dtype=np.int64), np.empty((b, k + 1)), np.empty((b, k + 1)), np.empty((b, k)),
                 np.empty((b, k)), np.empty((b, k)))


@njit(cache=True)
def hull_work(k):
    """A ``HullWork`` for buildings of ``k`` points."""
    return HullWork(np.empty(k), np.empty(k), np.empty(k, dtype=np.int64), np.empty(2 * k + 1), np.empty(2 * k + 1),
                    np.empty(2 * k + 2), np.empty(2 * k + 2), np.empty(2 * k + 2, dtype=np.bool_),
                    np.empty((2 * k + 4, 2), dtype=np.int64))


@njit(cache=True)
def _cross(ox, oy, ax, ay, bx, by):
    """(a - o) x (b - o): > 0 when o, a, b turn counter-clockwise (exactly 0 for images on a
    common axis-parallel line, as a target on a footprint's edge line gives them)."""
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


@njit(cache=True)
def _to_segment(px, py, ax, ay, bx, by):
    """Distance (m) of p from the segment a-b: GEOS's ``Distance::pointToSegment``, the distance
    its Douglas-Peucker simplification compares with the tolerance."""
    if ax == bx and ay == by:
        return math.sqrt((px - ax) * (px - ax) + (py - ay) * (py - ay))
    len2 = (bx - ax) * (bx - ax) + (by - ay) * (by - ay)
    r = ((px - ax) * (bx - ax) + (py - ay) * (by - ay)) / len2
    if r <= 0.0:
        return math.sqrt((px - ax) * (px - ax) + (py - ay) * (py - ay))
    if r >= 1.0:
        return math.sqrt((px - bx) * (px - bx) + (py - by) * (py - by))
    s = ((ay - py) * (bx - ax) - (ax - px) * (by - ay)) / len2
    return abs(s) * math.sqrt(len2)


@njit(cache=True)
def _chain(vx, vy, k, order, cx, cy):
    """Andrew's monotone chain: the convex hull of (vx, vy)[:k] without exactly collinear or
    repeated vertices, counter-clockwise into cx, cy; returns its vertex count."""
    for i in range(k):
        order[i] = i
    for i in range(1, k):  # insertion sort by (x, y): k is 8 for a box
        j, p = order[i], i
        while p > 0 and (vx[order[p - 1]] > vx[j] or (vx[order[p - 1]] == vx[j] and vy[order[p - 1]] > vy[j])):
            order[p] = order[p - 1]
            p -= 1
        order[p] = j
    m = 0
    for i in range(k):
        j = order[i]
        while m >= 2 and _cross(cx[m - 2], cy[m - 2], cx[m - 1], cy[m - 1], vx[j], vy[j]) <= 0.0:
            m -= 1
        cx[m], cy[m] = vx[j], vy[j]
        m += 1
    lower = m + 1
    for i in range(k - 2, -1, -1):
        j = order[i]
        while m >= lower and _cross(cx[m - 2], cy[m - 2], cx[m - 1], cy[m - 1], vx[j], vy[j]) <= 0.0:
            m -= 1
        cx[m], cy[m] = vx[j], vy[j]
        m += 1
    return max(m - 1, 1)  # the chain ends on its first point


@njit(cache=True)
def hull_ring(vx, vy, k, w, hx, hy, tol):
    """The convex hull of the images (vx, vy)[:k] as ``shadows.compute_shadows`` gets it from GEOS
    (see the module): vertices counter-clockwise into hx, hy (closed: hx[m] = hx[0]); returns m."""
    m = _chain(vx, vy, k, w.order, w.cx, w.cy)
    cx, cy, rx, ry, use, stack = w.cx, w.cy, w.rx, w.ry, w.use, w.stack
    j0 = 0
    for i in range(1, m):
        if cy[i] < cy[j0] or (cy[i] == cy[j0] and cx[i] < cx[j0]):
            j0 = i
    # GEOS's hull: clockwise from the lowest, then leftmost, vertex, closed
    for i in range(m):
        rx[i], ry[i] = cx[(j0 - i) % m], cy[(j0 - i) % m]
    rx[m], ry[m] = rx[0], ry[0]
    # Douglas-Peucker on the closed ring (DouglasPeuckerLineSimplifier::simplifySection; the
    # order the sections are taken in does not change which points go)
    for i in range(m + 1):
        use[i] = True
    stack[0, 0], stack[0, 1] = 0, m
    top = 1
    while top > 0:
        top -= 1
        i, j = stack[top, 0], stack[top, 1]
        if i + 1 == j:
            continue
        far, kfar = -1.0, i
        for q in range(i + 1, j):
            d = _to_segment(rx[q], ry[q], rx[i], ry[i], rx[j], ry[j])
            if d > far:
                far, kfar = d, q
        if far <= tol:
            for q in range(i + 1, j):
                use[q] = False
        else:
            stack[top, 0], stack[top, 1] = i, kfar
            stack[top + 1, 0], stack[top + 1, 1] = kfar, j
            top += 2
    s = 0
    for i in range(m + 1):
        if use[i]:
            rx[s], ry[s] = rx[i], ry[i]
            s += 1
    # the closing vertex goes too when it is within tol of the chord of its neighbours (a ring
    # of more than 4 points): the ring then runs from its second point
    first, n = 0, s - 1
    if s > 4 and _to_segment(rx[0], ry[0], rx[s - 2], ry[s - 2], rx[1], ry[1]) <= tol:
        first, n = 1, s - 2
    # orient_polygons: the clockwise ring reversed, its first vertex kept
    hx[0], hy[0] = rx[first], ry[first]
    for i in range(1, n):
        hx[i], hy[i] = rx[first + n - i], ry[first + n - i]
    hx[n], hy[n] = hx[0], hy[0]
    return n


@njit(cache=True)
def shadow_rings(points, tx, ty, h, w, out, tol=HULL_TOL):
    """(10.14)-(10.15): the shadow of every building of ``points`` (B, K, 3) on the plane at
    altitude ``h`` (m) for the ground target (tx, ty), into the ``Rings`` ``out``: each the hull
    of its points' images v_k = T + (h / h_k) (s_k - T), with its edges' half-planes."""
    nb, k = points.shape[0], points.shape[1]
    for b in range(nb):
        for i in range(k):
            f = h / points[b, i, 2]
            w.vx[i] = tx + f * (points[b, i, 0] - tx)
            w.vy[i] = ty + f * (points[b, i, 1] - ty)
        m = hull_ring(w.vx, w.vy, k, w, out.hx[b], out.hy[b], tol)
        out.nv[b] = m
        for i in range(m):
            ax, ay = out.hx[b, i], out.hy[b, i]
            ex, ey = out.hx[b, i + 1] - ax, out.hy[b, i + 1] - ay
            length = math.hypot(ex, ey)
            nx, ny = ey / length, -ex / length  # outward: the ring is counter-clockwise
            out.nx[b, i], out.ny[b, i] = nx, ny
            out.c[b, i] = -(nx * ax + ny * ay)


@njit(cache=True, inline="always")
def _in_some(px, py, sh, eps, edges):
    """Whether (px, py) lies in some shadow: every half-plane value of one of them <= eps
    (``edges``: the edges count as inside) or < -eps (the interior alone)."""
    for b in range(sh.nv.shape[0]):
        inside = True
        for i in range(sh.nv[b]):
            value = px * sh.nx[b, i] + py * sh.ny[b, i] + sh.c[b, i]
            if (value > eps) if edges else (value >= -eps):
                inside = False
                break
        if inside:
            return True
    return False


@njit(cache=True)
def in_any(px, py, sh, eps=EPS):
    """``shadows.in_any_shadow`` of one point: in some shadow, its edges included (every
    half-plane value <= eps)."""
    return _in_some(px, py, sh, eps, True)


@njit(cache=True)
def contains(sh, points, eps=EPS):
    """``Shadows.contains``: per point of ``points`` (N, 2) whether it lies in some shadow, (N,)."""
    out = np.empty(points.shape[0], dtype=np.bool_)
    for i in range(points.shape[0]):
        out[i] = in_any(points[i, 0], points[i, 1], sh, eps)
    return out


@njit(cache=True)
def interior(px, py, sh, eps=EPS):
    """In the interior of some shadow (every half-plane value < -eps): the obstacles
    ``shadows.shadow_obstacles`` drops."""
    return _in_some(px, py, sh, eps, False)


@njit(cache=True)
def _edge_steps(ax, ay, bx, by, tx, ty, spacing, reach):
    """(n, i0, i1) of one edge in ``shadows.shadow_obstacles``: its n steps from a, of which
    i0 .. i1 lie in the disc of radius ``reach`` around the target (``shadows._clip_to_disc``)."""
    dx, dy = bx - ax, by - ay
    n = max(int(math.ceil(math.hypot(dx, dy) / spacing - 1e-9)), 1)
    fx, fy = ax - tx, ay - ty
    A = dx * dx + dy * dy
    B = 2.0 * (fx * dx + fy * dy)
    C = (fx * fx + fy * fy) - reach * reach
    disc = B * B - 4.0 * A * C
    if disc < 0:
        t0, t1 = 1.0, 0.0
    else:
        root = math.sqrt(max(disc, 0.0))
        lo = (-B - root) / (2.0 * A) if A > 0 else -np.inf
        hi = (-B + root) / (2.0 * A) if A > 0 else np.inf
        t0, t1 = max(lo, 0.0), min(hi, 1.0)
    i0 = int(math.ceil(t0 * n - 1e-9))
    i1 = min(int(math.floor(t1 * n + 1e-9)), n - 1)
    return n, i0, i1


@njit(cache=True)
def obstacle_bound(sh, spacing, radius):
    """``sim.urban.loop.obstacle_bound``: per shadow the points along its whole edges
    (ceil(length / spacing) + 1 each) or ``schema.shadow_obstacle_bound`` of the disc of
    ``radius`` (m), the fewer, summed."""
    cap = math.ceil(2.0 * math.pi * radius / spacing) + 8
    total = 0.0
    for b in range(sh.nv.shape[0]):
        along = 0.0
        for i in range(sh.nv[b]):
            ex, ey = sh.hx[b, i + 1] - sh.hx[b, i], sh.hy[b, i + 1] - sh.hy[b, i]
            along += math.ceil(math.hypot(ex, ey) / spacing) + 1.0
        total += min(along, cap)
    return total


@njit(cache=True)
def obstacles(sh, tx, ty, spacing, reach, out, near_x=0.0, near_y=0.0, near=np.inf, eps=EPS):
    """``shadows.shadow_obstacles`` into ``out`` (N, 2), grown when too small: the obstacle centres
    at the edges' steps within ``reach`` (m) of the target (tx, ty), those in a shadow's interior
    dropped, edge after edge. With a finite ``near`` only those within ``near`` of (near_x, near_y)
    along both axes (a cheap cut for a caller that looks at none farther: the others in the same
    order). Returns (out, count)."""
    total = 0
    for b in range(sh.nv.shape[0]):
        for i in range(sh.nv[b]):
            n, i0, i1 = _edge_steps(sh.hx[b, i], sh.hy[b, i], sh.hx[b, i + 1], sh.hy[b, i + 1], tx, ty, spacing, reach)
            total += max(i1 - i0 + 1, 0)
    if total > out.shape[0]:
        out = np.empty((max(total, 2 * out.shape[0]), 2))
    count = 0
    for b in range(sh.nv.shape[0]):
        for i in range(sh.nv[b]):
            ax, ay, bx, by = sh.hx[b, i], sh.hy[b, i], sh.hx[b, i + 1], sh.hy[b, i + 1]
            n, i0, i1 = _edge_steps(ax, ay, bx, by, tx, ty, spacing, reach)
            for step in range(i0, i1 + 1):
                t = step / n
                px, py = ax + t * (bx - ax), ay + t * (by - ay)
                if abs(px - near_x) > near or abs(py - near_y) > near:
                    continue
                if interior(px, py, sh, eps):
                    continue
                out[count, 0], out[count, 1] = px, py
                count += 1
    return out, count


def compute(points: np.ndarray, target, h: float) -> tuple[Rings, Shadows]:
    """The compiled shadows of ``points`` (B, K, 3) for ``target`` (2,) at altitude ``h`` (m), as
    ``Rings`` and as the ``shadows.Shadows`` that ``shadows.compute_shadows`` returns (the same
    arrays, equations padded with (0, 0, -1))."""
    pts = np.ascontiguousarray(points, dtype=float)
    t = np.asarray(target, dtype=float)
    b, k = pts.shape[:2]
    out = rings(b, k)
    shadow_rings(pts, float(t[0]), float(t[1]), float(h), hull_work(k), out)
    nv = out.nv
    eq = np.zeros((b, max(int(nv.max()), 1) if b else 1, 3))
    eq[:, :, 2] = -1.0
    for i in range(b):
        eq[i, :nv[i]] = np.column_stack([out.nx[i, :nv[i]], out.ny[i, :nv[i]], out.c[i, :nv[i]]])
    a = np.concatenate([np.column_stack([out.hx[i, :nv[i]], out.hy[i, :nv[i]]]) for i in range(b)]) if b else np.zeros((0, 2))
    e = np.concatenate([np.column_stack([out.hx[i, 1:nv[i] + 1], out.hy[i, 1:nv[i] + 1]]) for i in range(b)]) if b else np.zeros((0, 2))
    return out, Shadows(eq, a, e, np.repeat(np.arange(b), nv), t)
